//! The field ([`TownField`]) and its lookups: a direction's sky from its rows, the horizon band
//! town by town, and one town's light from its kernel.

use super::band::BandWindow;
use super::convolve::{FieldRow, rows_value, window_weight};
use super::heights::HeightAxis;
use super::kernel::{Kernel, RowStencil, Rows, TownRings};
use super::kinds::{kernel_key, unit_emission};
use super::tuning::{BAND_SPREAD_FACTOR, FIELD_FLOOR_CD_KM2, HORIZON_BAND_RAD};
use crate::fast::cache::CacheUse;
use crate::sky::{Direction, PreparedCity};
use skyglow_model::methods::Method;
use std::f64::consts::FRAC_PI_2;
use std::sync::atomic::AtomicU64;

/// How a field sums its horizon band (below [`HORIZON_BAND_RAD`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandRule {
    /// Each town from the interpolated kernel with an error bound, those with the largest bounds
    /// evaluated directly: the cost is a lookup per town and band pixel.
    PerTown,
    /// From the field's rows, as above the band, held to the tolerance by the field's checks (which
    /// then sample the band too): for towns far enough that the kernel follows their light there
    /// (see [`BAND_ROWS_FROM_KM`](super::tuning::BAND_ROWS_FROM_KM)).
    Rows,
}

/// The sky of many point cities that share a kernel.
pub struct TownField {
    /// The scene indices of its cities.
    pub members: Vec<usize>,
    /// How its horizon band is summed.
    pub band: BandRule,
    pub(super) kernel: Kernel,
    /// For towns at several heights above their ground: a kernel a node of height (`kernel` is
    /// node 0's).
    pub(super) heights: Option<HeightAxis>,
    /// Each member's output scale, azimuth and distance.
    pub(super) sources: Vec<(f64, f64, f64)>,
    /// Each member's rings in the kernel (the horizon band's lookups).
    pub(super) town_rings: Vec<TownRings>,
    /// The first member with a unit output at azimuth 0: the kernel's city.
    pub(super) template: PreparedCity,
    /// In the horizon band, a town's error bound is [`BAND_SPREAD_FACTOR`] times its kernel
    /// spread plus this fraction of its light (the kernel's error beyond the spreads, relative to the
    /// sky, the worst the check found in the band).
    pub(super) band_noise: f64,
    /// The horizon band's allowance: the towns' bounds left unevaluated are at most this fraction
    /// of the band's sky.
    pub(super) band_share: f64,
    /// Rows on the kernel's, `row_factor` to a kernel row (row 0 a ghost below the horizon).
    pub(super) rows: Vec<FieldRow>,
    /// Field rows to a kernel row.
    pub(super) row_factor: usize,
    /// A per-town band's split in azimuth (see
    /// [`BAND_WINDOW_RAD`](super::tuning::BAND_WINDOW_RAD)); None: every town one by one.
    pub(super) window: Option<BandWindow>,
    pub(super) floor: f64,
    /// The worst error the self-checks found: the kernel's plus the field's (relative).
    pub estimated_error: f64,
    /// Integrand evaluations spent on the kernel and the checks.
    pub build_evaluations: u64,
    /// The kernel's rings (of every refinement) computed and found in the cache.
    pub kernel_rings: CacheUse,
}

impl TownField {
    /// The luminance integral of the field in direction `dir`, cd km⁻², and the integrand
    /// evaluations it took: from the field above the horizon band; in the band from each town's
    /// interpolated kernel with an error bound (a multiple of its spread plus the field's band noise
    /// times its light), the towns with the largest bounds evaluated directly until the rest fit
    /// the band's share of the sum.
    pub fn luminance_integral(&self, dir: Direction, method: &Method) -> (f64, u64) {
        if !dir.is_above_horizon() {
            return (0.0, 0);
        }
        let elevation = FRAC_PI_2 - dir.zenith_rad;
        if elevation >= HORIZON_BAND_RAD || self.band == BandRule::Rows {
            return (self.value(dir), 0);
        }
        let rows = self.kernel.rows_for_many(elevation);
        // (light, bound, town, its weight): each town's share of the pixel summed one by one.
        let town = |c: usize, weight: f64| {
            let (scale, azimuth, _) = self.sources[c];
            let beta = dir.azimuth_rad - azimuth;
            let (t, spread) = (self.kernel).value_and_spread_on(&rows, beta, &self.town_rings[c]);
            let bound = scale * (BAND_SPREAD_FACTOR * spread + self.band_noise * t);
            (weight * scale * t, weight * bound, c, weight)
        };
        // The towns beyond the window come from its rows, bounded by their estimated error.
        let (mut towns, beyond): (Vec<_>, f64) = match &self.window {
            Some(window) => {
                let beyond = window.value(&rows.shared, dir.azimuth_rad, self.floor);
                let towns = (window.members_near(dir.azimuth_rad))
                    .map(|c| {
                        let beta = dir.azimuth_rad - self.sources[c].1;
                        town(c, window_weight(beta, window.width_rad))
                    })
                    .collect();
                (towns, beyond)
            }
            None => ((0..self.sources.len()).map(|c| town(c, 1.0)).collect(), 0.0),
        };
        towns.sort_by(|a, b| b.1.total_cmp(&a.1));
        let mut total: f64 = beyond + towns.iter().map(|t| t.0).sum::<f64>();
        let beyond_bound = self.window.as_ref().map_or(0.0, |w| w.error * total);
        let mut unchecked: f64 = beyond_bound + towns.iter().map(|t| t.1).sum::<f64>();
        let evaluated = AtomicU64::new(0);
        for &(light, bound, c, weight) in &towns {
            if unchecked <= self.band_share * total.max(FIELD_FLOOR_CD_KM2) {
                break;
            }
            let (scale, azimuth, distance) = self.sources[c];
            let exact = Kernel::direct(
                &self.template,
                distance,
                elevation,
                dir.azimuth_rad - azimuth,
                method,
                &evaluated,
            );
            total += weight * scale * exact - light;
            unchecked -= bound;
        }
        (total.max(0.0), evaluated.into_inner())
    }

    /// The luminance integral of the field in direction `dir` from its rows, cd km⁻²; in the
    /// horizon band of a [`BandRule::PerTown`] field (which has no rows there) the sum of its
    /// towns' interpolated kernel.
    /// [`TownField::luminance_integral`] is the render's: in the band it adds the direct rule.
    pub fn value(&self, dir: Direction) -> f64 {
        if !dir.is_above_horizon() {
            return 0.0;
        }
        let elevation = FRAC_PI_2 - dir.zenith_rad;
        if elevation < HORIZON_BAND_RAD && self.band == BandRule::PerTown {
            let rows = self.rows_for_members(elevation);
            return (self.sources.iter().enumerate())
                .map(|(c, &(scale, azimuth, _))| {
                    scale * self.member_value_at(&rows, c, dir.azimuth_rad - azimuth)
                })
                .sum();
        }
        let stencil = self.field_row_stencil(elevation);
        rows_value(&self.rows, &stencil, dir.azimuth_rad, self.floor)
    }

    /// The elevation of field row `row` (row 1 the horizon; past π/2 beyond the zenith).
    pub(super) fn field_row_elevation(&self, row: usize) -> f64 {
        let k = &self.kernel;
        let position = (row as f64 - 1.0) / self.row_factor as f64;
        k.elevation_warp.inverse(position * k.step_elevation)
    }

    /// The field's rows around an elevation and their Catmull-Rom weights.
    pub(super) fn field_row_stencil(&self, elevation: f64) -> RowStencil {
        let f = (self.kernel.row_position(elevation) - 1.0) * self.row_factor as f64 + 1.0;
        RowStencil::at(elevation, f, self.field_row_count())
    }

    /// The field's rows, ghosts included, on its kernel and row factor (those it is assembling).
    pub(super) fn field_row_count(&self) -> usize {
        (self.kernel.rows - 2) * self.row_factor + 2
    }

    /// The interpolated kernel's T of member `c` at (e, β), cd km⁻² per unit of its output.
    pub(super) fn member_value(&self, c: usize, elevation: f64, beta: f64) -> f64 {
        let distance = self.sources[c].2;
        match &self.heights {
            Some(axis) => axis.value(c, distance, elevation, beta),
            None => self.kernel.value(distance, elevation, beta),
        }
    }

    /// The rows of an elevation for every member's lookup there: one [`Rows`] a node of height.
    pub(super) fn rows_for_members(&self, elevation: f64) -> Vec<Rows> {
        match &self.heights {
            Some(axis) => (axis.kernels.iter())
                .map(|k| k.rows_for_many(elevation))
                .collect(),
            None => vec![self.kernel.rows_for_many(elevation)],
        }
    }

    /// [`TownField::member_value`] at the elevation of `rows` ([`TownField::rows_for_members`]).
    pub(super) fn member_value_at(&self, rows: &[Rows], c: usize, beta: f64) -> f64 {
        let distance = self.sources[c].2;
        match &self.heights {
            Some(axis) => axis.value_at(rows, c, distance, beta),
            None => self.kernel.value_at(&rows[0], distance, beta),
        }
    }

    /// The nodes of height of its kernel: 1 for towns of one height, more for a field over
    /// heights ([`TownField::build_over_heights`]).
    pub fn height_nodes(&self) -> usize {
        self.heights.as_ref().map_or(1, |axis| axis.kernels.len())
    }

    /// The width of the horizon band's window (see
    /// [`BAND_WINDOW_RAD`](super::tuning::BAND_WINDOW_RAD)) and its rows' error bound (relative to
    /// the sky); None where every town of the band is summed one by one.
    pub fn band_window(&self) -> Option<(f64, f64)> {
        self.window.as_ref().map(|w| (w.width_rad, w.error))
    }

    /// Whether `city` (a point town, not necessarily a member) can be looked up in this field's
    /// kernel: of the field's kind and within the kernel's distances.
    pub(crate) fn can_look_up(&self, city: &PreparedCity) -> bool {
        self.heights.is_none()
            && kernel_key(city).is_some_and(|k| Some(k) == kernel_key(&self.template))
            && self.kernel.covers(city.distance_km)
    }

    /// `city`'s light in `dir` from this field's kernel (see [`TownField::can_look_up`]), cd km⁻²,
    /// above the horizon band; None in the band, where the kernel alone is not held to the
    /// tolerance for near towns (the band's bounds do that for the field's own towns).
    pub(crate) fn town_value(&self, city: &PreparedCity, dir: Direction) -> Option<f64> {
        let elevation = FRAC_PI_2 - dir.zenith_rad;
        if elevation < HORIZON_BAND_RAD {
            return None;
        }
        let (scale, _) = unit_emission(city)?;
        let beta = dir.azimuth_rad - city.azimuth_rad;
        Some(scale * self.kernel.value(city.distance_km, elevation, beta))
    }

    /// The interpolated kernel's T of member `c` and its spread (the band's error estimate, before
    /// the field's factor), cd km⁻² per unit of its output.
    /// (A field over heights has its band by rows: its spread is 0.)
    pub fn member_kernel_spread(&self, c: usize, dir: Direction) -> (f64, f64) {
        if self.heights.is_some() {
            return (self.member_kernel_value(c, dir), 0.0);
        }
        let (_, azimuth, distance) = self.sources[c];
        self.kernel.value_and_spread(
            distance,
            FRAC_PI_2 - dir.zenith_rad,
            dir.azimuth_rad - azimuth,
        )
    }

    /// The interpolated kernel's T of member `c` (index into the field's members) in `dir`, cd km⁻²
    /// per unit of its output: the horizon band's value of one town before any is evaluated
    /// directly.
    pub(crate) fn member_kernel_value(&self, c: usize, dir: Direction) -> f64 {
        let azimuth = self.sources[c].1;
        self.member_value(c, FRAC_PI_2 - dir.zenith_rad, dir.azimuth_rad - azimuth)
    }
}
