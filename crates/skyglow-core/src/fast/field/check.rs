//! A field's self-check: at check points between its rows and azimuth samples, the field against
//! its towns' sum of the interpolated kernel, and the kernel against the direct rule for towns
//! drawn by their light.

use super::convolve::{azimuth_samples, window_weight};
use super::kernel::Kernel;
use super::lookup::{BandRule, TownField};
use super::tuning::{
    BAND_SPREAD_FACTOR, FIELD_CHECKS, FIELD_FLOOR_CD_KM2, HORIZON_BAND_RAD, KERNEL_SAMPLES,
};
use crate::sky::{Direction, PreparedCity};
use rayon::prelude::*;
use skyglow_model::methods::Method;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::sync::atomic::AtomicU64;

impl TownField {
    /// Member `c`'s unit city (output 1, azimuth 0), at its own height above its ground.
    fn member_unit(&self, c: usize) -> PreparedCity {
        match &self.heights {
            Some(axis) => (self.template).with_observer_height(axis.member_heights[c]),
            None => self.template.clone(),
        }
    }

    /// The check points: quarter points between the rows and azimuth samples, spread by fixed
    /// low-discrepancy sequences (fewer for very large fields: each costs a lookup per city).
    fn check_points(&self) -> Vec<Direction> {
        let checks = (FIELD_CHECKS * 20_000 / self.sources.len().max(20_000)).max(24);
        // Real rows 1 to len − 2 (the zenith); cells start at rows 1 to len − 3.
        let rows = self.rows.len() - 3;
        (0..checks)
            .map(|m| {
                let row =
                    1 + ((m as f64 + 0.5) * 0.618_033_988_749_895 * rows as f64) as usize % rows;
                let fy = [0.25, 0.75, 0.5][m % 3];
                let elevation = self
                    .kernel
                    .elevation_warp
                    .inverse(
                        (row as f64 - 1.0 + fy) / self.row_factor as f64
                            * self.kernel.step_elevation,
                    )
                    .min(FRAC_PI_2);
                // A row below the band's stencil has no samples: its towns' own spacing.
                let n = match self.rows[row].samples.len() {
                    0 => azimuth_samples(elevation, 1),
                    n => n,
                } as f64;
                let column = ((m as f64 + 0.5) * 0.754_877_666_246_693 * n).floor();
                let fx = if m % 2 == 0 { 0.25 } else { 0.75 };
                Direction {
                    zenith_rad: FRAC_PI_2 - elevation,
                    azimuth_rad: (column + fx) * TAU / n,
                }
            })
            .collect()
    }

    /// The field's errors relative to its sky, the worst over the check points: the aggregation's
    /// (the field against the members' sum of the interpolated kernel, exactly), and the kernel's
    /// (the interpolated kernel against the direct rule, estimated from [`KERNEL_SAMPLES`] members
    /// drawn in proportion to their light there: the mean of their relative errors so weighted is
    /// an unbiased estimate of the kernel's share of the error of the sum).
    pub(super) fn self_check(&self, method: &Method, evaluations: &AtomicU64) -> FieldCheck {
        self.check_points()
            .par_iter()
            .enumerate()
            .map(|(m, &dir)| {
                let elevation = FRAC_PI_2 - dir.zenith_rad;
                let member_rows = self.rows_for_members(elevation);
                let light: Vec<f64> = (self.sources.iter().enumerate())
                    .map(|(c, &(scale, azimuth, _))| {
                        scale * self.member_value_at(&member_rows, c, dir.azimuth_rad - azimuth)
                    })
                    .collect();
                let sum: f64 = light.iter().sum();
                if sum <= 0.0 {
                    return FieldCheck::default();
                }
                let in_band = elevation < HORIZON_BAND_RAD && self.band == BandRule::PerTown;
                // Errors relative to the sky, or to the floor where the sky is darker.
                let reference = sum.max(FIELD_FLOOR_CD_KM2);
                let window = self.window.as_ref().filter(|_| in_band);
                // The light of the towns beyond the band's window, the window's rows' share.
                let beyond: Vec<f64> = window.map_or_else(Vec::new, |w| {
                    (light.iter().zip(&self.sources))
                        .map(|(l, s)| l * (1.0 - window_weight(dir.azimuth_rad - s.1, w.width_rad)))
                        .collect()
                });
                let beyond_sum: f64 = beyond.iter().sum();
                let aggregation = match window {
                    _ if !in_band => (self.value(dir) - sum).abs() / reference,
                    Some(w) => {
                        let rows = self.kernel.row_stencil(elevation);
                        (w.value(&rows, dir.azimuth_rad, self.floor) - beyond_sum).abs() / reference
                    }
                    None => 0.0,
                };
                // (relative error, its part beyond the band's bound) of the interpolated kernel.
                let town_error = |c: usize| {
                    let (_, azimuth, distance) = self.sources[c];
                    let beta = dir.azimuth_rad - azimuth;
                    let unit = self.member_unit(c);
                    let exact =
                        Kernel::direct(&unit, distance, elevation, beta, method, evaluations);
                    let (interpolated, spread) = match self.heights {
                        // Its band is by rows: no spread is used.
                        Some(_) => (self.member_value(c, elevation, beta), 0.0),
                        None => self.kernel.value_and_spread(distance, elevation, beta),
                    };
                    // Relative to the larger of the two: a town whose interpolated light is next
                    // to nothing counts as wholly missed, not as a factor of 1e300.
                    let error = (interpolated - exact).abs();
                    let larger = interpolated.max(exact).max(1e-300);
                    // The band bounds a town's error by a multiple of its spread.
                    let beyond_bound = (error - BAND_SPREAD_FACTOR * spread).max(0.0);
                    (error / larger, beyond_bound / larger)
                };
                let offset = (m as f64 * 0.618_033_988_749_895).fract();
                let (mut kernel, mut band_noise) = (0.0, 0.0);
                for c in stratified_draws(&light, offset) {
                    let (error, beyond_bound) = town_error(c);
                    kernel += error;
                    band_noise += beyond_bound;
                }
                // The weighted mean relative error times the sum estimates the sum's error.
                let kernel = kernel / KERNEL_SAMPLES as f64 * sum / reference;
                // The same for the towns beyond the window (the window's rows), relative to the sky.
                let window_error = if beyond_sum > 0.0 && sum >= FIELD_FLOOR_CD_KM2 {
                    let drawn = stratified_draws(&beyond, offset);
                    let relative: f64 = drawn.into_iter().map(|c| town_error(c).0).sum();
                    relative / KERNEL_SAMPLES as f64 * beyond_sum / reference
                } else {
                    0.0
                };
                match (in_band, sum < FIELD_FLOOR_CD_KM2) {
                    // The band's per-town bound is made where the sky is above the floor; below
                    // it the towns' error is held to the floor's share in absolute terms.
                    (true, false) => FieldCheck {
                        band_noise: band_noise / KERNEL_SAMPLES as f64,
                        aggregation,
                        window: window_error,
                        ..FieldCheck::default()
                    },
                    (true, true) => FieldCheck {
                        faint_band: kernel,
                        aggregation,
                        ..FieldCheck::default()
                    },
                    (false, _) => FieldCheck {
                        kernel,
                        aggregation,
                        ..FieldCheck::default()
                    },
                }
            })
            .reduce(FieldCheck::default, |a, b| FieldCheck {
                kernel: a.kernel.max(b.kernel),
                aggregation: a.aggregation.max(b.aggregation),
                band_noise: a.band_noise.max(b.band_noise),
                faint_band: a.faint_band.max(b.faint_band),
                window: a.window.max(b.window),
            })
    }
}

/// The worst errors a field's check found (relative to its sky).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct FieldCheck {
    pub(super) kernel: f64,
    pub(super) aggregation: f64,
    /// In the horizon band, the towns' kernel error beyond their spread bounds (relative to the
    /// sky, estimated as the kernel's: the light-weighted mean over the drawn towns).
    pub(super) band_noise: f64,
    /// In the horizon band where the sky is below [`FIELD_FLOOR_CD_KM2`], the towns' summed error
    /// from the interpolated kernel relative to the floor.
    pub(super) faint_band: f64,
    /// In the horizon band, the kernel's error for the towns beyond the band's window, relative to
    /// the sky (estimated as the kernel's, from towns drawn by their light beyond the window).
    pub(super) window: f64,
}

/// `KERNEL_SAMPLES` towns drawn in proportion to `light`, stratified on its cumulative sum from
/// `offset` (in [0, 1)): the mean of their relative errors is an unbiased estimate of the sum's.
fn stratified_draws(light: &[f64], offset: f64) -> Vec<usize> {
    let sum: f64 = light.iter().sum();
    let mut drawn = Vec::with_capacity(KERNEL_SAMPLES);
    let mut cumulative = 0.0;
    for (c, &l) in light.iter().enumerate() {
        cumulative += l;
        while drawn.len() < KERNEL_SAMPLES
            && (drawn.len() as f64 + offset) / KERNEL_SAMPLES as f64 * sum <= cumulative
        {
            drawn.push(c);
        }
    }
    drawn
}
