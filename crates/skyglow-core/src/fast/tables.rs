//! The `fast` method's tables: each city's sky, b(β, elevation), tabulated once per scene and
//! interpolated for every pixel.
//!
//! Why it works: a city's sky is smooth everywhere but towards the city itself, where the point model
//! has its 1/θ peak (θ = angle from the city's direction). In the warped coordinates
//! w(a) = asinh(a/θ0) + a/θ1 of the relative azimuth β and the elevation e, that peak becomes a gentle
//! slope of ln b, the horizon is resolved to θ0 and the open sky to θ1; a Catmull–Rom bicubic of ln b
//! on an even grid in (w(β), w(e)) is then accurate to the tolerance with a few hundred to a few
//! thousand nodes per city, against hundreds of integrand evaluations per pixel otherwise.
//! Within a few θ0 of a point city's direction the table is bypassed and the line integral is
//! evaluated directly (the sinh rule of `methods::fast`). Each table checks itself at a quarter
//! point of half its cells (and its first rows, and the strip above the direct band) against the
//! direct rule and is refined until the check meets the tolerance; the worst check is the table's
//! error estimate (docs/tolerance.md).
//!
//! A disk city's node is a disk integral, hundreds of elements' line integrals. Each row of its
//! table shares one element kernel (`crate::fast::kernel`: every element's integral at that zenith angle,
//! tabulated over distance and relative azimuth), so a node costs lookups instead; its self-check
//! compares with the direct disk rule, so the kernel's error is part of the estimate. Measured on the
//! hard scene at 1 %: 3.9 s to build all five tables instead of about 40 s for the town around the
//! observer alone.

use crate::fast::horizon::{edge_elevation, horizon_edge_tan_chi, table_edge};
use crate::fast::interp::{Warp, catmull_rom};
use crate::fast::kernel::ElementKernel;
use crate::sky::{Direction, PreparedCity, wrap_angle};
use rayon::prelude::*;
use skyglow_model::methods::Method;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::atomic::{AtomicU64, Ordering};

/// The floor under ln b, as a fraction of the city's open-sky peak: values far below it (the faint
/// onset beyond a far city's horizon plane, where b falls to 0 like exp(−c/Δe)) saturate smoothly.
const FLOOR_OF_PEAK: f64 = 1e-6;

/// Below this fraction of its open-sky peak a city's table value is in its faint band: there the
/// table is only accurate in absolute terms (to about this fraction of the peak), and a pixel whose
/// total could feel that is evaluated directly for that city.
pub const FAINT_OF_PEAK: f64 = 1e-3;

/// A table is rebuilt finer when its self-check exceeds this fraction of the tolerance (the check
/// samples cells; the unchecked ones are rarely worse than the checked, see the tests).
const REFINE_ABOVE: f64 = 0.7;
/// Each rebuild divides the step by this.
const REFINE_FACTOR: f64 = 1.3;
/// How fast the worst miss of a colour render's tables (several wavelength nodes on one grid)
/// falls with the step, taken a little slower than measured (docs/tolerance.md, "Tuning
/// constants of the tables").
const MISS_ORDER: f64 = 1.5;

/// The factor a colour render's tables refine by when their worst miss is `excess` times what
/// passes: what [`MISS_ORDER`] predicts, with 5 % to spare, at least [`REFINE_FACTOR`] and at most
/// 2. The tables of one wavelength refine by [`REFINE_FACTOR`]; the nodes' tables, whose walks
/// cost nearly as much as all of one node's evaluations, are rebuilt less often this way (one
/// rebuild instead of two on the default scene), each node still checked.
fn predicted_refinement(excess: f64) -> f64 {
    (excess.powf(1.0 / MISS_ORDER) / 0.95).clamp(REFINE_FACTOR, 2.0)
}

/// A table's direct band above the horizon may be widened to this (radians) where its check misses.
const MAX_DIRECT_BAND_RAD: f64 = 0.05236;
/// The grid step of a disk's element kernels, as a fraction of its table's step.
const KERNEL_STEP_OF_TABLE: f64 = 1.0;
/// The share of its cells a point city's table checks against the direct rule (besides its first
/// rows): a fixed share, so that a coarse table is checked as densely as a fine one.
const CHECK_SHARE_POINT: f64 = 0.5;
/// The cells a disk's table checks: each costs a disk integral (hundreds of line integrals), and a
/// disk's sky is smooth away from the horizon and its outline.
const CHECK_CELLS_DISK: f64 = 120.0;
/// A table's faint-band bound ([`CityTable::faint_bound`]) is twice the largest miss its
/// self-check found in the band (as a field's band noise), from at least
/// [`FAINT_BOUND_MIN_CHECKS`] points there, no less than this fraction of its open-sky peak and no
/// more than 2 [`FAINT_OF_PEAK`] of it (where its checks are fewer). Why: the band's values come
/// from ln(b + floor) with the floor at [`FLOOR_OF_PEAK`], relatively as accurate as above it
/// (docs/tolerance.md, "Tuning constants of the tables").
const FAINT_BOUND_FLOOR_OF_PEAK: f64 = 1e-5;

/// The largest faint-band bound, 2 [`FAINT_OF_PEAK`] of a table's open-sky peak: the bound of a
/// table whose checks there are too few to measure it.
fn faint_ceiling(open_peak: f64) -> f64 {
    2.0 * FAINT_OF_PEAK * open_peak
}
/// The faint-band check points a table needs to bound its band by them.
const FAINT_BOUND_MIN_CHECKS: usize = 16;
/// The share of the tolerance left to the cities in their faint band (known to an absolute bound,
/// see [`FastSky::luminance`]): their bounds together stay within it, however many there are.
pub(crate) const FAINT_SHARE: f64 = 0.2;
/// The direct rule's own error, as a share of the tolerance: measured, not proved
/// (docs/tolerance.md, "Tuning constants of the tables"). It is the estimate of a table that is
/// bypassed (its city evaluated directly everywhere).
pub(crate) const DIRECT_RULE_SHARE: f64 = 0.05;
/// A disk's check of its first rows (where its sky changes fastest) takes every this-many columns
/// per row; a point city checks every column there.
const FIRST_ROW_CHECKS_DISK: usize = 12;

/// The resolution of the tables and of the direct rule for a tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TableSettings {
    /// The warp of the relative azimuth β.
    pub warp: Warp,
    /// The warp of the elevation above the city's horizon edge (finer: the sky changes fastest just
    /// above the horizon, and on a curved Earth the light of a city falls to zero there).
    pub elevation_warp: Warp,
    /// Grid step in warped units.
    pub step: f64,
    /// Pixels closer than this many θ0 to a point city's direction are evaluated directly.
    pub direct_radius_in_fine: f64,
    /// The target relative error of the interpolation.
    pub tolerance: f64,
    /// Most refinements of a table that fails its check.
    pub max_refinements: u32,
    /// Lines of sight less than this above the horizon (or a curved-Earth city's edge) are evaluated
    /// directly: within a tenth of a degree of the horizon the sky can change by a factor of a few
    /// (the line of sight grazes the aerosol layer for hundreds of km), too fast for any table.
    pub horizon_band_rad: f64,
}

impl TableSettings {
    /// The settings for a target relative error.
    pub(crate) fn for_tolerance(tolerance: f64) -> Self {
        let t = tolerance.clamp(1e-6, 0.5);
        // Catmull-Rom's error falls as step⁴: the step for 1 % is 0.4 warped units (measured on the
        // default scene, flat and curved: max error 0.4 %), scaled by (t / 0.01)^(1/4).
        let step = (0.4 * (t / 0.01).powf(0.25)).clamp(0.04, 0.8);
        TableSettings {
            warp: Warp {
                fine_rad: 0.5f64.to_radians(),
                coarse_rad: 30f64.to_radians(),
            },
            elevation_warp: Warp {
                fine_rad: 0.1f64.to_radians(),
                coarse_rad: 30f64.to_radians(),
            },
            step,
            direct_radius_in_fine: 3.0,
            tolerance: t,
            max_refinements: 3,
            horizon_band_rad: 0.2f64.to_radians(),
        }
    }

    /// The elevation warp of `city`'s table and the band above its horizon evaluated directly.
    /// From inside a disk the grazing lines of sight run over lit ground all the way: the sky is
    /// smooth in ln(elevation) down to the horizon (measured on the hard scene's home town: 3.2e5,
    /// 2.9e5, 2.8e5, 2.6e5, 2.5e5, 2.2e5 cd km⁻² at 0, 0.002°, 0.005°, 0.01°, 0.02°, 0.05°), so
    /// its rows are spaced for that and start next to the horizon. Evaluated directly instead,
    /// the band's disk integrals (about 50,000 evaluations each) were 70 % of a frame.
    fn elevation_axis(&self, city: &PreparedCity) -> (Warp, f64) {
        if city.holds_observer() {
            let warp = Warp {
                fine_rad: INSIDE_DISK_FINE_ELEVATION_RAD,
                ..self.elevation_warp
            };
            (warp, 0.0)
        } else {
            (self.elevation_warp, self.horizon_band_rad)
        }
    }
}

/// The fine scale of the elevation warp of a disk's table seen from inside it, rad (0.002°: the
/// scale on which its sky bends over at the horizon).
const INSIDE_DISK_FINE_ELEVATION_RAD: f64 = 3.5e-5;

/// One city's tabulated sky.
#[derive(Debug, Clone)]
pub struct CityTable {
    azimuth_rad: f64,
    /// Columns (β) and rows (elevation), ghost nodes included.
    columns: usize,
    rows: usize,
    /// Warped step along β and along the elevation.
    step_beta: f64,
    step_elevation: f64,
    warp: Warp,
    elevation_warp: Warp,
    /// tan χ of a point city on a curved Earth whose horizon plane passes above the observer: looking
    /// away from the city, its light ends at the elevation e_b(β) = atan(−cos β tan χ), where the line
    /// of sight stops rising above that plane. The elevation axis is measured from that edge.
    edge_tan_chi: Option<f64>,
    /// Elevation above the edge of the first row of nodes above it, rad.
    first_elevation: f64,
    /// Where the self-check missed low in the sky: (elevation above the edge, |β|) up to which
    /// lookups are evaluated directly, rad.
    low_band: Option<(f64, f64)>,
    /// ln(b + floor) at the nodes, row-major, b in cd km⁻²; ghost row 0 and column 0 lie before the
    /// first real node.
    values: Vec<f32>,
    floor: f64,
    /// The largest value at 5° of elevation and above, cd km⁻².
    open_peak: f64,
    /// The direction of the city's centre (unit vector in a frame where the city is at azimuth 0).
    city_direction: [f64; 3],
    /// cos of the radius of the zone evaluated directly; > 1 when there is none.
    cos_direct_radius: f64,
    /// The worst relative error the self-check found.
    pub estimated_error: f64,
    /// The self-check failed even after refinement: every lookup is evaluated directly.
    pub bypass: bool,
    /// The tolerance the table was built for.
    tolerance: f64,
    /// The absolute error bound of a lookup in the faint band, cd km⁻² (see
    /// [`FAINT_BOUND_FLOOR_OF_PEAK`]).
    faint_bound: f64,
}

/// One self-check point: the elevation and |β| of its cell's far corner, its error (relative; in
/// the faint band as a share of the bound, see [`CityTable::check_error`]) and, in the faint
/// band, its absolute miss (cd km⁻²).
type Checked = (f64, f64, f64, Option<f64>);

/// Where a direction falls in a table's grid.
#[derive(Debug, Clone, Copy)]
enum Located {
    /// In the zone around the city evaluated directly.
    Direct,
    /// Below the city's horizon plane: no light.
    Dark,
    /// In the sky: |β|, the elevation above the edge and the stencil (none in the band just
    /// above the horizon, evaluated directly).
    Sky {
        beta: f64,
        above_edge: f64,
        stencil: Option<Stencil>,
    },
}

/// A Catmull–Rom stencil: the index of its first node and the weights along β and elevation.
#[derive(Debug, Clone, Copy)]
struct Stencil {
    first: usize,
    wx: [f64; 4],
    wy: [f64; 4],
}

/// The direction at relative azimuth β and elevation e (radians) from a city at `azimuth_rad`; an
/// elevation past 90° (the table's top rows, above a horizon edge) is the other side of the zenith.
fn direction_at(azimuth_rad: f64, beta: f64, elevation: f64) -> Direction {
    let (zenith, beta) = if elevation > FRAC_PI_2 {
        (elevation - FRAC_PI_2, beta + PI)
    } else {
        (FRAC_PI_2 - elevation, beta)
    };
    Direction {
        zenith_rad: zenith.max(0.0),
        azimuth_rad: azimuth_rad + beta,
    }
}

/// A point city's value (cd km⁻²) in `dir` in each of `lanes` (the city at several wavelengths:
/// one walk along the line of sight for all when there are several), counted in `evaluations`.
fn point_values(
    lanes: &[PreparedCity],
    dir: Direction,
    method: &Method,
    evaluations: &AtomicU64,
) -> Vec<f64> {
    if let [city] = lanes {
        let r = city.integral(dir, method);
        evaluations.fetch_add(r.evaluations, Ordering::Relaxed);
        return vec![r.value];
    }
    let coefficients: Vec<_> = lanes.iter().map(|c| c.optics.coefficients).collect();
    let mut out = vec![0.0; lanes.len()];
    let n = lanes[0].integral_lanes(dir, method, &coefficients, &mut out);
    evaluations.fetch_add(n, Ordering::Relaxed);
    out
}

/// Unit vector of elevation e and relative azimuth β.
#[inline]
fn unit(elevation: f64, beta: f64) -> [f64; 3] {
    let (se, ce) = elevation.sin_cos();
    let (sb, cb) = beta.sin_cos();
    [ce * cb, ce * sb, se]
}

impl CityTable {
    /// Tabulate `city` with `settings` and the direct rule of `method`; `evaluations` counts the
    /// integrand evaluations.
    pub(crate) fn build(
        city: &PreparedCity,
        settings: &TableSettings,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> Self {
        let mut tables =
            Self::build_lanes(std::slice::from_ref(city), settings, method, evaluations);
        tables.remove(0)
    }

    /// Tabulate one city at several wavelengths on one grid: `lanes[n]` is the city prepared at
    /// a colour render's node n. Each node of the grid and each check is one walk along the line
    /// of sight for all of them (a point city's; a disk is tabulated lane by lane), and the grid
    /// is refined until every lane's check passes; each lane keeps its own direct band and
    /// bypass. One table per lane.
    pub(crate) fn build_lanes(
        lanes: &[PreparedCity],
        settings: &TableSettings,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> Vec<Self> {
        if lanes.len() > 1 && lanes[0].disk().is_some() {
            return lanes
                .iter()
                .map(|city| Self::build(city, settings, method, evaluations))
                .collect();
        }
        let mut step = settings.step;
        let mut refinements = 0;
        loop {
            let mut tables = Self::build_at(lanes, settings, step, method, evaluations);
            let checks = Self::self_check(&tables, lanes, method, evaluations);
            for (table, checked) in tables.iter_mut().zip(&checks) {
                table.judge(checked, settings);
                table.bound_faint_band(checked);
            }
            let good = REFINE_ABOVE * settings.tolerance;
            let done = tables.iter().all(|t| t.estimated_error <= good);
            if done || refinements == settings.max_refinements {
                for table in &mut tables {
                    if table.estimated_error > settings.tolerance {
                        // The table cannot keep the promise: this city is evaluated directly
                        // everywhere.
                        table.bypass = true;
                    }
                }
                return tables;
            }
            step /= if lanes.len() > 1 {
                let worst = tables.iter().map(|t| t.estimated_error).fold(0.0, f64::max);
                predicted_refinement(worst / good)
            } else {
                REFINE_FACTOR
            };
            refinements += 1;
        }
    }

    /// The table's estimated error from its self-check: misses confined to the first degrees
    /// above the horizon (a disk's soft edge there, for a city above the observer) are evaluated
    /// directly over the (elevation, |β|) box they span, instead of refining the whole table.
    fn judge(&mut self, checked: &[Checked], settings: &TableSettings) {
        self.estimated_error = checked.iter().map(|c| c.2).fold(0.0, f64::max);
        let good = REFINE_ABOVE * settings.tolerance;
        let missed = checked.iter().filter(|c| c.2 > good);
        let (band_top, missed_beta) =
            missed.fold((0.0f64, 0.0f64), |(e, b), c| (e.max(c.0), b.max(c.1)));
        if self.estimated_error > good && band_top <= MAX_DIRECT_BAND_RAD {
            // The check strides over columns: the cells between the last miss and the next
            // checked cell that passed are not known to pass, so the box reaches over that cell
            // too (from inside a disk the first rows miss at every β; a box that stopped at the
            // last checked miss left 5 % errors beyond it).
            let band_beta = checked
                .iter()
                .filter(|c| c.0 <= band_top && c.1 > missed_beta)
                .map(|c| c.1)
                .fold(PI, f64::min);
            // And over the row of cells above it, whose stencils lean on the missed rows' nodes
            // (measured from inside a disk: 0.6 % there where the checked cells passed at 0.05 %).
            let row_above = self.elevation_warp.forward(band_top) + self.step_elevation;
            let band_top = self.elevation_warp.inverse(row_above);
            self.low_band = Some((band_top, band_beta));
            self.estimated_error = checked
                .iter()
                .filter(|c| c.0 > band_top || c.1 > band_beta)
                .map(|c| c.2)
                .fold(0.0, f64::max);
        }
    }

    /// The faint band's bound from the self-check's misses there (see
    /// [`FAINT_BOUND_FLOOR_OF_PEAK`]).
    fn bound_faint_band(&mut self, checked: &[Checked]) {
        let misses: Vec<f64> = checked.iter().filter_map(|c| c.3).collect();
        let most = faint_ceiling(self.open_peak);
        self.faint_bound = if misses.len() >= FAINT_BOUND_MIN_CHECKS {
            let worst = misses.into_iter().fold(0.0, f64::max);
            // max then min, not clamp: no panic whatever the peak.
            (2.0 * worst)
                .max(FAINT_BOUND_FLOOR_OF_PEAK * self.open_peak)
                .min(most)
        } else {
            most
        };
    }

    /// The tables of `lanes` (one city at several wavelengths, a disk at one) at grid step
    /// `step`, unchecked.
    fn build_at(
        lanes: &[PreparedCity],
        settings: &TableSettings,
        step: f64,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> Vec<Self> {
        let city = &lanes[0];
        let count = lanes.len();
        let warp = settings.warp;
        let (elevation_warp, horizon_band_rad) = settings.elevation_axis(city);
        let edge_tan_chi = Self::edge(city);
        let span_beta = warp.forward(PI);
        let span_elevation = elevation_warp.forward(FRAC_PI_2);
        let real_columns = (span_beta / step).ceil() as usize + 1;
        let real_rows = (span_elevation / step).ceil() as usize + 1;
        let step_beta = span_beta / (real_columns - 1) as f64;
        let step_elevation = span_elevation / (real_rows - 1) as f64;
        // One ghost node before and after each axis.
        let columns = real_columns + 2;
        let rows = real_rows + 2;
        let node = |index: usize, step: f64| warp.inverse((index as f64 - 1.0) * step);
        let elevation_node =
            |index: usize| elevation_warp.inverse((index as f64 - 1.0) * step_elevation);
        let direction = |row: usize, column: usize| {
            let beta = node(column, step_beta);
            let elevation = elevation_node(row) + table_edge(edge_tan_chi, beta);
            direction_at(city.azimuth_rad, beta, elevation)
        };
        // Row 0 lies below the horizon: it is extrapolated below.
        let raw: Vec<f64> = match city.disk() {
            // A disk's nodes share one element kernel a row (a row has one zenith angle: disks
            // have no horizon edge).
            Some(disk) => (0..rows)
                .into_par_iter()
                .flat_map_iter(|row| {
                    if row == 0 {
                        return vec![f64::NAN; columns];
                    }
                    let zenith = direction(row, 0).zenith_rad;
                    let (kernel, n) = ElementKernel::build(
                        city,
                        &disk,
                        zenith,
                        KERNEL_STEP_OF_TABLE * step,
                        method,
                    );
                    evaluations.fetch_add(n, Ordering::Relaxed);
                    (0..columns)
                        .map(|column| {
                            let dir = direction(row, column);
                            let beta = wrap_angle(dir.azimuth_rad - city.azimuth_rad);
                            let r = kernel.disk_integral(&disk, beta);
                            evaluations.fetch_add(r.evaluations, Ordering::Relaxed);
                            r.value.max(0.0)
                        })
                        .collect()
                })
                .collect(),
            // A point's nodes, every lane's value of a node after the other.
            None => (0..rows * columns)
                .into_par_iter()
                .flat_map_iter(|k| {
                    let (row, column) = (k / columns, k % columns);
                    if row == 0 {
                        return vec![f64::NAN; count];
                    }
                    let mut v = point_values(lanes, direction(row, column), method, evaluations);
                    v.iter_mut().for_each(|b| *b = b.max(0.0));
                    v
                })
                .collect(),
        };
        let (city_direction, cos_direct_radius) = Self::direct_zone(city, settings, step_elevation);
        (0..count)
            .map(|lane| {
                let raw: Vec<f64> = raw.iter().skip(lane).step_by(count).copied().collect();
                let (values, floor, open_peak) =
                    Self::log_values(&raw, rows, columns, elevation_node);
                CityTable {
                    azimuth_rad: city.azimuth_rad,
                    columns,
                    rows,
                    step_beta,
                    step_elevation,
                    warp,
                    elevation_warp,
                    edge_tan_chi,
                    first_elevation: elevation_warp.inverse(step_elevation).max(horizon_band_rad),
                    low_band: None,
                    tolerance: settings.tolerance,
                    values,
                    floor,
                    open_peak,
                    city_direction,
                    cos_direct_radius,
                    estimated_error: 0.0,
                    bypass: false,
                    faint_bound: faint_ceiling(open_peak),
                }
            })
            .collect()
    }

    /// ln(b + floor) of a table's raw values b (cd km⁻², row-major, ghost row 0 NaN), the row
    /// below the horizon extrapolated, with the floor and the open-sky peak it was taken from;
    /// `elevation_of_row` gives each row's elevation above the edge.
    fn log_values(
        raw: &[f64],
        rows: usize,
        columns: usize,
        elevation_node: impl Fn(usize) -> f64,
    ) -> (Vec<f32>, f64, f64) {
        // The floor under ln b: far below anything visible, measured against the city's sky away from
        // its singular direction (the node at the city's own direction can be near-infinite).
        let open_sky_row = (1..rows)
            .find(|&r| elevation_node(r) >= 5f64.to_radians())
            .unwrap_or(rows - 1);
        let open_peak = raw[open_sky_row * columns..]
            .iter()
            .copied()
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max);
        let floor = (open_peak * FLOOR_OF_PEAK).max(1e-300);
        let mut values: Vec<f32> = raw.iter().map(|&b| (b + floor).ln() as f32).collect();
        for column in 0..columns {
            // Linear extrapolation below the horizon.
            values[column] = 2.0 * values[columns + column] - values[2 * columns + column];
        }
        (values, floor, open_peak)
    }

    /// Where the point model is singular: the city's direction, and the zone around it that is
    /// evaluated directly (for a disk seen from outside, its outline; none from inside).
    fn direct_zone(city: &PreparedCity, settings: &TableSettings, step: f64) -> ([f64; 3], f64) {
        let c = city.centre();
        let (horizontal, down) = match city.optics.earth {
            skyglow_model::geometry::Earth::Flat => (c.distance_km, c.observer_height_km),
            skyglow_model::geometry::Earth::Curved {
                sphere_radius_km: r,
            } => {
                let chi = c.distance_km / r;
                let sag = 2.0 * r * (0.5 * chi).sin().powi(2);
                (r * chi.sin(), c.observer_height_km + sag)
            }
        };
        let elevation = (-down).atan2(horizontal);
        let direction = unit(elevation, 0.0);
        // A disk's sky is smooth except across its own outline when it is seen from outside: low
        // in the sky (and above all for a city higher than the observer) the light switches on
        // where lines of sight start to pass above its ground, a step no table resolves (measured:
        // up to 200 % at 0.3° of elevation for a town 0.4 km up at 41 km). Around it: direct.
        if city.holds_observer() {
            return (direction, 2.0);
        }
        let disk_radius = city
            .disk_radius_km
            .map_or(0.0, |r| 1.2 * (r / c.distance_km).min(1.0).asin());
        // Wide enough that no interpolation stencil outside it reaches the singular point.
        let radius = disk_radius
            + settings.direct_radius_in_fine * settings.warp.fine_rad
            + 3.0 * step * elevation.abs();
        (direction, radius.min(PI).cos())
    }

    /// Where a point city on a curved Earth has a horizon edge (see `edge_tan_chi`).
    fn edge(city: &PreparedCity) -> Option<f64> {
        let skyglow_model::geometry::Earth::Curved {
            sphere_radius_km: r,
        } = city.optics.earth
        else {
            return None;
        };
        if city.disk_radius_km.is_some() {
            return None;
        }
        horizon_edge_tan_chi(r, city.distance_km, city.observer_height_km)
    }

    /// Where (β ≥ 0, elevation above the edge), radians, falls in the grid: the Catmull–Rom
    /// stencil's first node and weights.
    #[inline]
    fn stencil(&self, beta: f64, elevation: f64) -> Stencil {
        let fx = self.warp.forward(beta) / self.step_beta + 1.0;
        let fy = self.elevation_warp.forward(elevation) / self.step_elevation + 1.0;
        let ix = (fx.floor() as isize).clamp(1, self.columns as isize - 3) as usize;
        let iy = (fy.floor() as isize).clamp(1, self.rows as isize - 3) as usize;
        Stencil {
            first: (iy - 1) * self.columns + ix - 1,
            wx: catmull_rom((fx - ix as f64).clamp(0.0, 1.0)),
            wy: catmull_rom((fy - iy as f64).clamp(0.0, 1.0)),
        }
    }

    /// ln(b + floor) interpolated with `stencil`.
    #[inline]
    fn interpolate(&self, stencil: &Stencil) -> f64 {
        let mut sum = 0.0;
        for (b, wyb) in stencil.wy.iter().enumerate() {
            let row = &self.values[stencil.first + b * self.columns..][..4];
            let mut line = 0.0;
            for (w, v) in stencil.wx.iter().zip(row) {
                line += w * *v as f64;
            }
            sum += wyb * line;
        }
        sum
    }

    /// Where direction (zenith, azimuth) falls for this table's grid (the same for every table
    /// built on it by [`CityTable::build_lanes`]).
    #[inline]
    fn locate(&self, zenith: f64, azimuth: f64) -> Located {
        let beta = wrap_angle(azimuth - self.azimuth_rad).abs();
        let elevation = (FRAC_PI_2 - zenith).clamp(0.0, FRAC_PI_2);
        if self.cos_direct_radius <= 1.0 {
            let v = unit(elevation, beta);
            let d = &self.city_direction;
            if v[0] * d[0] + v[1] * d[1] + v[2] * d[2] > self.cos_direct_radius {
                return Located::Direct;
            }
        }
        let above_edge = elevation - edge_elevation(self.edge_tan_chi, beta);
        let above_table_edge = elevation - table_edge(self.edge_tan_chi, beta);
        if above_edge < 0.0 {
            // Below the city's horizon plane all the way: no light at all (docs/model.md 4, u0 rules).
            return Located::Dark;
        }
        // The first hundredths of a degree above the horizon (or the edge), where the sky can
        // change by a factor of a few within one cell: evaluated directly.
        let stencil =
            (above_edge >= self.first_elevation).then(|| self.stencil(beta, above_table_edge));
        Located::Sky {
            beta,
            above_edge,
            stencil,
        }
    }

    /// The value at `located` (from this table's grid), `None` where it is evaluated directly.
    #[inline]
    fn value_at(&self, located: &Located) -> Option<f64> {
        if self.bypass {
            return None;
        }
        match *located {
            Located::Direct => None,
            Located::Dark => Some(0.0),
            Located::Sky {
                beta,
                above_edge,
                ref stencil,
            } => {
                if let Some((top, beta_max)) = self.low_band
                    && above_edge < top
                    && beta < beta_max
                {
                    return None;
                }
                let stencil = stencil.as_ref()?;
                Some((self.interpolate(stencil).exp() - self.floor).max(0.0))
            }
        }
    }

    /// The line (or disk) integral in cd km⁻² for direction (zenith, azimuth), and whether the direct
    /// zone was hit (then the caller evaluates directly).
    #[inline]
    pub(crate) fn lookup(&self, zenith: f64, azimuth: f64) -> Option<f64> {
        if self.bypass {
            return None;
        }
        self.value_at(&self.locate(zenith, azimuth))
    }

    /// [`CityTable::value`] of each of `tables` (one city's at several wavelengths, built on one
    /// grid by [`CityTable::build_lanes`]) into `out`, the place in the grid found once.
    pub(crate) fn values_on_one_grid(
        tables: &[CityTable],
        dir: Direction,
        out: &mut [Option<f64>],
    ) {
        let Some(first) = tables.first() else {
            return;
        };
        let located = first.locate(dir.zenith_rad, dir.azimuth_rad);
        for (o, t) in out.iter_mut().zip(tables) {
            *o = t.value_at(&located);
        }
    }

    /// The relative error of the interpolation at a quarter point of a spread of cells (and in the
    /// strip above the direct band), against the direct rule (in the faint band, relative to the band's top), after the elevation above the
    /// edge and the |β| of each cell's far corner: (elevation, β, error).
    ///
    /// `tables` are one city's at the wavelengths of `lanes` on one grid: each point is checked
    /// with one walk for all of them, and each table gets its own list.
    fn self_check(
        tables: &[CityTable],
        lanes: &[PreparedCity],
        method: &Method,
        evaluations: &AtomicU64,
    ) -> Vec<Vec<Checked>> {
        let (this, city) = (&tables[0], &lanes[0]);
        let checked: Vec<Vec<Checked>> = this
            .check_points(city)
            .par_iter()
            .map(|&(beta, above_edge, top, beta_top)| {
                // A point past the zenith (the top rows above a horizon edge) is checked where it
                // is, on the other side: its zenith angle taken as negative, the lookup clamped it
                // to the zenith while the direct rule mirrored it, and the check found misses of a
                // few % that no refinement could mend.
                let dir = direction_at(
                    this.azimuth_rad,
                    beta,
                    above_edge + table_edge(this.edge_tan_chi, beta),
                );
                // Where a lookup is direct (the geometry decides it, the same in every lane),
                // there is nothing to check.
                let looked: Vec<Option<f64>> = tables
                    .iter()
                    .map(|t| t.lookup(dir.zenith_rad, dir.azimuth_rad))
                    .collect();
                if looked.iter().all(Option::is_none) {
                    return vec![(top, beta_top, 0.0, None); tables.len()];
                }
                let direct = point_values(lanes, dir, method, evaluations);
                tables
                    .iter()
                    .zip(looked.iter().zip(&direct))
                    .map(|(t, (table, &direct))| match table {
                        Some(table) => {
                            let faint_miss = t.is_faint(*table).then(|| (table - direct).abs());
                            (top, beta_top, t.check_error(*table, direct), faint_miss)
                        }
                        None => (top, beta_top, 0.0, None),
                    })
                    .collect()
            })
            .collect();
        (0..tables.len())
            .map(|lane| checked.iter().map(|c| c[lane]).collect())
            .collect()
    }

    /// The error of a lookup `table` against the direct rule's `direct` (cd km⁻²): relative; in
    /// the faint band (where the lookup promises only an absolute bound, 2 FAINT_OF_PEAK of the
    /// peak, see FastSky::luminance) the share of that bound used, scaled so that meeting the
    /// bound counts as meeting the tolerance.
    fn check_error(&self, table: f64, direct: f64) -> f64 {
        if self.is_faint(table) {
            (table - direct).abs() / faint_ceiling(self.open_peak) * 0.5 * self.tolerance
        } else {
            (table - direct).abs() / direct.max(1e-300)
        }
    }

    /// The points the self-check tests: (β, elevation above the edge, the elevation and |β| of
    /// the far corner of its cell).
    fn check_points(&self, city: &PreparedCity) -> Vec<(f64, f64, f64, f64)> {
        let real_columns = self.columns - 2;
        let real_rows = self.rows - 2;
        let disk = city.disk_radius_km.is_some();
        let target = if disk {
            CHECK_CELLS_DISK
        } else {
            CHECK_SHARE_POINT * (real_columns * real_rows) as f64
        };
        let stride = ((real_columns * real_rows) as f64 / target)
            .sqrt()
            .floor()
            .max(1.0) as usize;
        let mut cells = Vec::new();
        for row in (1..real_rows - 1).step_by(stride).filter(|&r| {
            self.elevation_warp
                .inverse((r as f64 + 0.5) * self.step_elevation)
                >= self.first_elevation
        }) {
            for column in (0..real_columns - 1).step_by(stride) {
                cells.push((row, column));
            }
        }
        // Always the rows next to the horizon, where the sky changes fastest (the cell below the
        // first row is evaluated directly).
        let first_row = (1..real_rows - 1)
            .find(|&r| {
                self.elevation_warp.inverse(r as f64 * self.step_elevation) >= self.first_elevation
            })
            .unwrap_or(1)
            .max(1)
            - 1;
        let first_row_stride = if disk {
            ((real_columns - 1) / FIRST_ROW_CHECKS_DISK).max(1)
        } else {
            1
        };
        for row in first_row..(first_row + 2).min(real_rows - 1) {
            for column in (0..real_columns - 1).step_by(first_row_stride) {
                cells.push((row, column));
            }
        }
        // Each cell is checked at one of its four quarter points (by a hash of its place), not at
        // its centre: there Catmull-Rom is exact for the cubic term of the data and blind to its
        // leading error (the slope error's Hermite weight t (2t − 1)(t − 1) vanishes at t = ½).
        let mut points: Vec<(f64, f64, f64, f64)> = cells
            .iter()
            .map(|&(row, column)| {
                let hash = (row * 7919 + column * 104_729) % 4;
                let fx = if hash & 1 == 0 { 0.25 } else { 0.75 };
                let fy = if hash & 2 == 0 { 0.25 } else { 0.75 };
                let beta = self.warp.inverse((column as f64 + fx) * self.step_beta);
                let elevation = self
                    .elevation_warp
                    .inverse((row as f64 + fy) * self.step_elevation);
                let top = self
                    .elevation_warp
                    .inverse((row as f64 + 1.0) * self.step_elevation);
                let beta_top = self.warp.inverse((column as f64 + 1.0) * self.step_beta);
                (beta, elevation, top, beta_top)
            })
            .collect();
        // And the strip between the direct band and the first row of nodes, just above the band,
        // where the lookup's stencil reaches the extrapolated row below the horizon.
        let strip = self.first_elevation * (1.0 + 1e-6) + 1e-9;
        for column in (0..real_columns - 1).step_by(first_row_stride) {
            let beta = self.warp.inverse((column as f64 + 0.5) * self.step_beta);
            let beta_top = self.warp.inverse((column as f64 + 1.0) * self.step_beta);
            let above_table_edge = strip + edge_elevation(self.edge_tan_chi, beta)
                - table_edge(self.edge_tan_chi, beta);
            points.push((beta, above_table_edge, strip, beta_top));
        }
        points
    }

    /// Number of nodes (ghosts included).
    pub fn nodes(&self) -> usize {
        self.columns * self.rows
    }

    /// The table as plain data, for another implementation of [`CityTable::lookup`] (the GPU's).
    pub fn export(&self) -> CityTableData<'_> {
        CityTableData {
            azimuth_rad: self.azimuth_rad,
            columns: self.columns,
            rows: self.rows,
            step_beta: self.step_beta,
            step_elevation: self.step_elevation,
            warp: self.warp,
            elevation_warp: self.elevation_warp,
            edge_tan_chi: self.edge_tan_chi,
            first_elevation: self.first_elevation,
            low_band: self.low_band,
            values: &self.values,
            floor: self.floor,
            open_peak: self.open_peak,
            city_direction: self.city_direction,
            cos_direct_radius: self.cos_direct_radius,
            bypass: self.bypass,
            faint_bound: self.faint_bound,
        }
    }

    /// [`CityTable::lookup`]: the table's value in cd km⁻² in direction (zenith, azimuth), `None`
    /// where the city is evaluated directly there.
    pub fn value(&self, dir: Direction) -> Option<f64> {
        self.lookup(dir.zenith_rad, dir.azimuth_rad)
    }

    /// Whether `value` (from [`CityTable::value`]) is in the table's faint band, where it is known
    /// only to [`CityTable::faint_bound`].
    pub fn is_faint(&self, value: f64) -> bool {
        value < FAINT_OF_PEAK * self.open_peak
    }

    /// The absolute error bound of a value in the faint band, cd km⁻² (see
    /// [`FAINT_BOUND_FLOOR_OF_PEAK`]).
    pub fn faint_bound(&self) -> f64 {
        self.faint_bound
    }
}

/// A [`CityTable`] as plain data: the members [`CityTable::lookup`] reads, named as there.
#[derive(Debug, Clone, Copy)]
pub struct CityTableData<'a> {
    /// The city's azimuth, rad.
    pub azimuth_rad: f64,
    /// Columns (β) and rows (elevation), ghost nodes included.
    pub columns: usize,
    /// Rows of nodes.
    pub rows: usize,
    /// Warped step along β.
    pub step_beta: f64,
    /// Warped step along the elevation.
    pub step_elevation: f64,
    /// The warp of β.
    pub warp: Warp,
    /// The warp of the elevation above the edge.
    pub elevation_warp: Warp,
    /// tan χ of the horizon edge, if the city has one.
    pub edge_tan_chi: Option<f64>,
    /// Elevation above the edge of the first row of nodes, rad.
    pub first_elevation: f64,
    /// The (elevation, |β|) box evaluated directly low in the sky, rad.
    pub low_band: Option<(f64, f64)>,
    /// ln(b + floor) at the nodes, row-major.
    pub values: &'a [f32],
    /// The floor under ln b, cd km⁻².
    pub floor: f64,
    /// The largest value at 5° of elevation and above, cd km⁻².
    pub open_peak: f64,
    /// The direction of the city's centre (unit vector, the city at azimuth 0).
    pub city_direction: [f64; 3],
    /// cos of the radius of the zone evaluated directly; > 1 when there is none.
    pub cos_direct_radius: f64,
    /// Every lookup is evaluated directly.
    pub bypass: bool,
    /// The absolute error bound of a lookup in the faint band, cd km⁻².
    pub faint_bound: f64,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_warp_inverts_and_is_odd() {
        let w = TableSettings::for_tolerance(0.01).warp;
        for a in [0.0, 1e-5, 0.003, 0.2, 1.0, 3.1] {
            assert!((w.inverse(w.forward(a)) - a).abs() < 1e-12);
            assert!((w.forward(-a) + w.forward(a)).abs() < 1e-15);
        }
    }
}
