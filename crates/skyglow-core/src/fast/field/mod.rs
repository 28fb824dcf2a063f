//! Many point cities as one field: the `fast` method's aggregation, so that a render's cost barely
//! grows with the number of towns.
//!
//! Why it works: point cities that share an atmosphere, an emission law, a height and the effects
//! differ only by their output, their distance d and their azimuth φ. Their sky is
//! S(e, φ) = Σ_c F_c T(d_c, e, φ − φ_c), with T one *response kernel*: the sky of a unit city at
//! distance d, elevation e and relative azimuth β. So:
//! 1. T is tabulated once, on rings of distance even in ln d (each ring a grid in warped (e, β), the
//!    warps of the city tables), from the direct rule;
//! 2. each city's output is split between the four rings around its distance by cubic (Lagrange)
//!    weights on T d², which is nearly constant in d;
//! 3. each ring's outputs are binned in azimuth (cubic weights again) on a periodic grid per
//!    elevation row, and the sum over a ring's cities is a circular convolution of the bins with the
//!    ring's kernel row: one FFT product per ring and row, one inverse FFT per row;
//! 4. a pixel interpolates ln S (Catmull-Rom in warped elevation and in azimuth).
//!
//! The cost is the kernel (a few thousand line integrals a ring, a few dozen rings) and the FFTs,
//! neither of which grows with the number of cities; binning is O(n). The azimuth grid of a row is
//! fine enough for the towns' peaks at that elevation (a point city's sky peaks towards it with a
//! width of about the elevation above its direction).
//!
//! The error: the kernel checks itself against the direct rule at points between its rings and
//! nodes (the interpolation in d, e and β), and the field checks itself against the sum over its
//! cities of the interpolated kernel (the binning, the convolution and the field's own
//! interpolation); both are refined until each is within half the tolerance. The towns-scale
//! benchmark (`skyglow bench --scale`) measures the whole against the reference.

use crate::fast::cache::{self, CacheUse, RingValues};
use crate::fast::interp::{Warp, catmull_rom};
use crate::fast::kernel::probes_by_angle;
use crate::sky::{Direction, PreparedCity, wrap_angle};
use rayon::prelude::*;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use skyglow_model::integrand::ObserverLeg;
use skyglow_model::methods::Method;
use std::f64::consts::{FRAC_PI_2, PI, TAU};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// Point cities of one kind are aggregated into a field from this many on; fewer are tabulated
/// one by one. A field's kernel at 1 % costs about 5e6 to 9e6 integrand evaluations once (80 to
/// 3,000 random towns; up to 4x that when refined; then the kernel cache has it), a city's table
/// about 7e4 plus its direct zones and its horizon band, where each of its pixels is a direct
/// integral. Measured at 512x512 on the loaded 2-core machine: 100 towns took 14 s with tables, 8 s
/// as a field with a cold kernel cache and 1.2 s with a warm one.
pub const AGGREGATE_MIN_CITIES: usize = 20;

/// Values below this fraction of the largest open-sky value are floored.
const FLOOR_OF_PEAK: f64 = 1e-7;

/// A check is passed when its error is within this fraction of its share of the tolerance.
const REFINE_ABOVE: f64 = 0.7;

/// Refinements of a field's kernel allowed whatever its cost ...
const MAX_REFINEMENTS: u32 = 2;
/// ... and more while the next kernel's line integrals are at most this share of what its towns'
/// own tables would cost (each refinement multiplies them by about 2.2, or 2.9 over heights).
/// Why: a field that misses gives every town a table. Measured on 10,000 towns in five clusters of
/// 10 km, 20 to 131 km away, at 1 %: every field missed by a little after two refinements, and the
/// 8,630 simulated towns' tables took 795 s.
const KERNEL_SHARE_OF_TABLES: f64 = 0.25;
/// ... or this share while the field misses its tolerance (else every town gets a table).
/// Measured on a compact cluster (towns within 15 km of a point 40 km away, this 2-core machine,
/// kernel cache off): 1,000 towns at 1 % missed with a quarter (1.8e-2 after three refinements)
/// and got tables; with half, one field in 31 s (estimate 3.0e-3). 2,000 towns at 0.3 %: 693 s of
/// tables, now one field in 66 s (estimate 2.3e-3, worst 2.1e-3 against the towns' direct sum).
/// A field that keeps its tolerance stays at a quarter: half took the 2,000 towns at 1 % from 34 s
/// to 65 s for an estimate of 1.7e-3 instead of 5.2e-3.
const MISSING_KERNEL_SHARE_OF_TABLES: f64 = 0.5;
/// A city's table, in kernel line integrals (about 1.5e5 evaluations, a line integral of the
/// kernel about 80).
const TABLE_LINE_INTEGRALS: f64 = 1_800.0;
/// Most rounds of checks of a field: the aggregation's and the band window's refinements cost no
/// kernel, so they go on past [`MAX_REFINEMENTS`].
const MAX_CHECK_ROUNDS: u32 = 8;

/// The azimuth step of a field row, as a fraction of its elevation (the width of a town's peak at
/// that elevation), with the elevation taken at least [`PEAK_FLOOR_RAD`].
const AZIMUTH_STEP_OF_ELEVATION: f64 = 0.125;
/// Below this elevation a row's azimuth step no longer shrinks: there the peak of a town is as
/// narrow as its own direction's depression below the horizon, which no grid follows.
const PEAK_FLOOR_RAD: f64 = 0.000_872_664_6; // 0.05°
/// Azimuth samples of a row, at least and at most (powers of two, for the FFT).
const MIN_AZIMUTH_SAMPLES: usize = 256;
const MAX_AZIMUTH_SAMPLES: usize = 1 << 16;
/// The most rows a field has to one of its kernel's.
const MAX_ROW_FACTOR: usize = 8;

/// Below this elevation a field's rows are not used: there the kernel's interpolation misses by
/// several % for the nearest towns (the sky changes by a factor of a few within a cell, as for the
/// city tables' horizon band), so each town is taken from the interpolated kernel with an error
/// bound, and the brightest are evaluated directly.
pub const HORIZON_BAND_RAD: f64 = 0.003_490_658_5; // 0.2°

/// The kernel's elevation warp is linear below this: its rows are about 0.006° apart at the
/// horizon. Measured on towns-10000 at 1 %: with 0.1° (rows 0.03° apart) the kernel's sum missed
/// by up to 2.4 % between the first two rows (at 0.01°), where the nearest towns' light changes
/// by a factor of a few; with 0.02° by at most 0.6 %, for five more rows a ring.
const KERNEL_HORIZON_FINE_RAD: f64 = 0.000_349_065_85; // 0.02°

/// In the horizon band a town's error bound is this factor times its kernel spread (see
/// [`Kernel::value_and_spread`]), plus the field's band noise times its light. Measured on
/// towns-10000: the error was at most 2.9 times the spread for towns with more than 1e-4 of a
/// pixel's light, but for the kernel's own noise (about 1e-3 of a town's light, where the spread is
/// far smaller); the noise is estimated by the check (see [`FieldCheck::band_noise`]).
const BAND_SPREAD_FACTOR: f64 = 3.0;
/// The horizon band's share of the tolerance: the kernel's half of the field's, the band having
/// no aggregation error (its towns are summed one by one).
const BAND_SHARE: f64 = 0.5;

/// In the horizon band of a [`BandRule::PerTown`] field of at least [`BAND_WINDOW_MIN_TOWNS`],
/// only the towns within this relative azimuth of a pixel are summed one by one (with a weight
/// falling smoothly from 1 at half of it to 0 at it, [`window_weight`]); the light of the rest
/// comes from the field's band rows (a convolution, as above the band). Why: a near town's light
/// changes by a factor of a few within a kernel cell only next to its own direction; away from it
/// the kernel follows it as above the band. Measured on 100,000 random towns (43,232 in the
/// field) at 1 %: 474 towns a band pixel in the window, against every town before. Doubled while
/// the rows' share of the band's error misses (see [`BAND_WINDOW_SHARE`]).
const BAND_WINDOW_RAD: f64 = 0.069_813_17; // 4°
/// Fields with fewer towns sum the whole band town by town (the window's rows and checks would
/// cost more than the lookups they save).
const BAND_WINDOW_MIN_TOWNS: usize = 1_000;
/// The band rows' estimated error (relative to their light) may take at most this share of the
/// band's allowance; else the window widens.
const BAND_WINDOW_SHARE: f64 = 0.75;
/// Azimuth samples of a band row per window width (the window's rows only hold towns beyond half
/// of it, whose light changes on the scale of their relative azimuth).
const BAND_WINDOW_SAMPLES_PER_WIDTH: f64 = 16.0;

/// A group's towns from this distance on make a field of their own whose horizon band comes from
/// its rows ([`BandRule::Rows`]); the nearer ones keep [`BandRule::PerTown`]. The split moves out
/// (doubling) while the far field misses its tolerance. Why a distance: a point town's light near
/// the horizon changes on the scale of its direction's depression below it, d / 2R (0.05° at
/// 10 km), which the kernel's rows (0.006° apart there) follow for far towns and not for the
/// nearest. Measured on 3,000 random towns (3 to 500 km) at 1 %, 120 band directions (half towards
/// a town) against the towns' direct sum: from 10 km on the far field's band missed by at most
/// 9e-4 and kept its kernel; from 5 km its checks refined the kernel (72 s cold, against 3 s).
const BAND_ROWS_FROM_KM: f64 = 10.0;
/// A group is split only where at least this many towns are beyond the split (and no fewer than
/// before it): the split saves a lookup per far town and band pixel (about 0.25 ms a town at
/// 512x512) and costs a second field's checks (about 0.5 s at 1 %). Measured with the split from
/// 20 towns on: 100 random towns took 1.40 s a frame against 0.74 s as one field.
const BAND_ROWS_MIN_TOWNS: usize = 2_000;
/// A per-town field that misses its tolerance is built again without its towns nearer than
/// this (km), then twice this, up to [`NEAREST_LEFT_OUT_UP_TO_KM`]; those towns get tables. Why:
/// the kernel's nearest rings are the hardest (a town a few tens of metres away lights the whole
/// sky), and one such town fails the field of all the others. Measured on 10,000 towns
/// area-uniform within 30 km of the observer at 1 %: the 1,190 towns within 10 km missed as a
/// field (1.7e-2) and all got tables (95 s to plan and tabulate); without the 4 nearer than
/// 0.3 km the field kept it (7.6e-3).
const NEAREST_LEFT_OUT_FROM_KM: f64 = 0.25;
/// The farthest cut of [`NEAREST_LEFT_OUT_FROM_KM`], km.
const NEAREST_LEFT_OUT_UP_TO_KM: f64 = 2.0;
/// Members drawn at each check point to estimate the kernel's error there.
const KERNEL_SAMPLES: usize = 16;
/// Each refinement divides the kernel's steps by this.
const REFINE_FACTOR: f64 = 1.3;
/// A field's sky is held to a relative error where it is brighter than this, and to an absolute
/// error of the tolerance times this where it is darker, cd km⁻²: the comparisons' floor
/// ([`skyglow_model::units::ERROR_FLOOR_CD_M2`], 1/1000 of the darkest natural sky). A lone cluster of
/// towns seen away from it, low in the sky, is lit only through the Earth's shadow (1e-12 cd/m²
/// and less, falling a decade a fraction of a degree), which no kernel on rings follows in
/// relative terms and no observer could see.
const FIELD_FLOOR_CD_KM2: f64 =
    skyglow_model::units::ERROR_FLOOR_CD_M2 / skyglow_model::units::CD_M2_PER_CD_KM2;

/// Points the field checks (fewer for very large fields: each costs a lookup per city and ring).
const FIELD_CHECKS: usize = 240;

/// Towns of one kind but for their ground's altitude (every real site) share a field whose kernel
/// has the observer's height above their ground as a fourth axis ([`HeightAxis`]), from this
/// distance on: the field's horizon band comes from its rows, as for [`BAND_ROWS_FROM_KM`]. The
/// split moves out (doubling, up to [`HEIGHT_AXIS_UP_TO_KM`]) while the field misses.
const HEIGHT_AXIS_FROM_KM: f64 = BAND_ROWS_FROM_KM;
/// The farthest split of [`HEIGHT_AXIS_FROM_KM`], km.
const HEIGHT_AXIS_UP_TO_KM: f64 = 80.0;
/// ... and where the observer is at least this far above their ground, km. Why: near the
/// observer's own height, and above it, a near town's peak moves with its height (towards a town
/// above the observer the sky peaks at its elevation), which no interpolation in height follows.
/// Measured at stop 29 with the observer at 0.3 km, linear weights between two heights: 1.4e-3 at
/// 100 km for towns 0.40 to 0.45 km high, but a factor of 7.6e3 at 3 km for towns 0.32 to 0.36 km.
const HEIGHT_AXIS_MIN_KM: f64 = 0.25;

/// The grid resolution for a tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Resolution {
    /// Step of the rings in ln d.
    ring_step: f64,
    /// Step of the kernel grid in warped elevation and azimuth.
    grid_step: f64,
    /// Multiplies every row's azimuth samples (a power of two).
    azimuth_factor: usize,
    /// Step of the nodes of a [`HeightAxis`], km.
    height_step_km: f64,
}

impl Resolution {
    fn for_tolerance(tolerance: f64) -> Self {
        let scale = (tolerance / 0.01).powf(0.25);
        // Measured on towns-1000 at 1 %: the kernel's sampled error is about 2 % at these steps and
        // falls like the square of the ring step (its largest errors are next to the towns' own
        // directions, where the point model's peak is sharpest).
        Resolution {
            ring_step: (0.1 * scale).clamp(0.03, 0.4),
            grid_step: (0.3 * scale).clamp(0.04, 0.7),
            azimuth_factor: 1,
            height_step_km: (0.15 * scale).clamp(0.02, 0.3),
        }
    }

    /// The first resolution of a field over heights ([`HeightAxis`]): its towns are from
    /// [`HEIGHT_AXIS_FROM_KM`] on, where the kernel is smoother than next to the observer, and
    /// each node of height costs a kernel, so its rings and grid start 1.5 times coarser (refined
    /// by its checks as any field's). Measured on 300 random towns 0 to 1 km high, the observer
    /// at 1.5 km (97 in the field), 1 %, as (ring and grid steps, height step): estimated error,
    /// worst against the reference at 24 directions, integrand evaluations:
    /// (plain, 0.1 km) 7.4e-4, 1.4e-4, 7.3e7; (plain, 0.2 km) 2.5e-3, 1.6e-4, 4.7e7; (rings 1.5x,
    /// 0.15 km) 9.9e-4, 1.4e-4, 4.1e7; (both 1.5x, 0.15 km) 2.2e-3, 3.1e-4, 1.9e7, the choice;
    /// (plain, 0.3 km) missed, refined: 3.1e8. The check refines from 3.5e-3. The towns' own
    /// tables cost about 1.5e5 a town.
    fn over_heights(tolerance: f64) -> Self {
        let plain = Self::for_tolerance(tolerance);
        Resolution {
            ring_step: plain.ring_step * 1.5,
            grid_step: plain.grid_step * 1.5,
            ..plain
        }
    }
}

/// Whether two prepared point cities can share a kernel: everything but their position and their
/// output the same.
pub fn kernel_key(city: &PreparedCity) -> Option<String> {
    if city.disk_radius_km.is_some() {
        return None;
    }
    let (_, unit) = unit_emission(city)?;
    let optics = without_emission(&city.optics);
    let psi4_share = psi4_share(&unit);
    Some(format!(
        "{optics:?}|{psi4_share}|{:?}",
        city.observer_height_km.to_bits()
    ))
}

/// Whether two prepared point cities can share a field over heights ([`HeightAxis`]): everything
/// but their position, their output and their ground's altitude the same (the coefficients and
/// the sphere of their ground moved to the observer's height, to 9 digits: they come from
/// different altitudes).
pub fn height_kind_key(city: &PreparedCity) -> Option<String> {
    if city.disk_radius_km.is_some() {
        return None;
    }
    let (_, unit) = unit_emission(city)?;
    let level = city.with_observer_height(0.0);
    let c = level.optics.coefficients;
    let sphere = match level.optics.earth {
        skyglow_model::geometry::Earth::Flat => "flat".to_string(),
        skyglow_model::geometry::Earth::Curved { sphere_radius_km } => {
            format!("{sphere_radius_km:.9e}")
        }
    };
    let optics = skyglow_model::integrand::Optics {
        coefficients: skyglow_model::atmosphere::Coefficients {
            molecular_per_km: 0.0,
            aerosol_scattering_per_km: 0.0,
            aerosol_extinction_per_km: 0.0,
            ..c
        },
        earth: skyglow_model::geometry::Earth::Flat,
        ..without_emission(&level.optics)
    };
    Some(format!(
        "{optics:?}|{:.9e}|{:.9e}|{:.9e}|{sphere}|{}",
        c.molecular_per_km,
        c.aerosol_scattering_per_km,
        c.aerosol_extinction_per_km,
        psi4_share(&unit)
    ))
}

/// `optics` without its emission: what towns of one kind share (their outputs differ).
fn without_emission(optics: &skyglow_model::integrand::Optics) -> skyglow_model::integrand::Optics {
    skyglow_model::integrand::Optics {
        emission: skyglow_model::emission::Emission {
            lambertian_cd: 0.0,
            psi4_cd: 0.0,
        },
        ..*optics
    }
}

/// The share of the ψ⁴ term of a unit emission to 12 digits: cities of one emission law differ in
/// its last bits.
fn psi4_share(unit: &skyglow_model::emission::Emission) -> String {
    format!("{:.12e}", unit.psi4_cd)
}

/// The cities (indices into `cities`, those `include` takes) that share a kernel, in groups of
/// at least [`AGGREGATE_MIN_CITIES`]: the fields of `fast` and the plan's shared probes.
pub fn kernel_groups(
    cities: &[PreparedCity],
    include: impl Fn(usize) -> bool + Sync,
) -> Vec<Vec<usize>> {
    // Each city is first compared with the previous one's group (towns of a scene mostly come in
    // runs of one kind); only a city of another kind than that gets its key, a formatted string
    // (a million towns' keys were about 8 % of a million-town plan, three times over).
    let mut groups: std::collections::BTreeMap<String, Vec<usize>> = Default::default();
    let mut last: Option<(usize, String)> = None;
    for (i, city) in cities.iter().enumerate() {
        if !include(i) {
            continue;
        }
        let key = match &last {
            Some((j, key)) if same_kind(&cities[*j], city) => key.clone(),
            _ => match kernel_key(city) {
                Some(key) => key,
                None => continue,
            },
        };
        groups.entry(key.clone()).or_default().push(i);
        last = Some((i, key));
    }
    groups
        .into_values()
        .filter(|g| g.len() >= AGGREGATE_MIN_CITIES)
        .collect()
}

/// Whether two point cities have the same [`kernel_key`] for certain, without formatting it: all
/// but their output the same, bit for bit (false does not mean that the keys differ).
fn same_kind(a: &PreparedCity, b: &PreparedCity) -> bool {
    let (Some((_, unit_a)), Some((_, unit_b))) = (unit_emission(a), unit_emission(b)) else {
        return false;
    };
    a.disk_radius_km.is_none()
        && b.disk_radius_km.is_none()
        && a.observer_height_km.to_bits() == b.observer_height_km.to_bits()
        && without_emission(&a.optics) == without_emission(&b.optics)
        && (unit_a.psi4_cd.to_bits() == unit_b.psi4_cd.to_bits()
            || psi4_share(&unit_a) == psi4_share(&unit_b))
}

/// `city` with a unit output at azimuth 0: the kernel's city, whose distance each ring sets.
fn unit_city(city: &PreparedCity) -> PreparedCity {
    let mut unit = city.clone();
    unit.azimuth_rad = 0.0;
    if let Some((_, emission)) = unit_emission(city) {
        unit.optics.emission = emission;
    }
    unit
}

/// A city's output scale and its emission per unit of it (None when it emits nothing).
fn unit_emission(city: &PreparedCity) -> Option<(f64, skyglow_model::emission::Emission)> {
    let e = city.optics.emission;
    let scale = e.lambertian_cd + e.psi4_cd;
    (scale > 0.0 && scale.is_finite()).then(|| {
        (
            scale,
            skyglow_model::emission::Emission {
                lambertian_cd: e.lambertian_cd / scale,
                psi4_cd: e.psi4_cd / scale,
            },
        )
    })
}

/// The sky of a unit city on rings of distance: T(d_k, e, β) on a grid in warped (e, β).
#[derive(Clone)]
struct Kernel {
    /// ln d of ring 0 (a ghost below the nearest city); rings are `ring_step` apart.
    ln_distance0: f64,
    ring_step: f64,
    rings: Vec<KernelRing>,
    elevation_warp: Warp,
    azimuth_warp: Warp,
    /// Elevation rows: row 0 is a ghost below the horizon, row 1 the horizon, the one before the
    /// last the zenith, the last a ghost past it (the other side of the sky).
    rows: usize,
    step_elevation: f64,
    /// β columns from 0 to π.
    columns: usize,
    step_azimuth: f64,
    /// The sphere's radius on a curved Earth (where the towns have horizon edges), km.
    sphere_radius_km: Option<f64>,
    /// The observer's height above the towns' ground, km.
    observer_height_km: f64,
}

/// The rows around an elevation on a kernel's grid and their Catmull-Rom weights, with the
/// elevation (a ring's column whose rows start at a horizon edge has a stencil of its own, see
/// [`KernelRing::edges`]).
#[derive(Debug, Clone, Copy)]
struct RowStencil {
    elevation: f64,
    rows: [usize; 4],
    weights: [f64; 4],
}

/// Columns around a relative azimuth on a kernel's grid and their Catmull-Rom weights.
type ColumnStencil = ([usize; 4], [f64; 4]);

/// The rows of one elevation on a kernel's grid: the stencil of the columns from the horizon, and
/// for many lookups at this elevation (every town of a field) each ring's columns' own, made once
/// (each is an asinh: 16 a lookup where made anew).
struct Rows {
    shared: RowStencil,
    /// Ring by ring, column by column (rings × columns), or made on demand where `None`.
    own: Option<Vec<RowStencil>>,
}

impl RowStencil {
    /// The stencil of `elevation` at fractional row `position` on a grid of `rows` rows (ghosts
    /// included: the stencil stays within them).
    fn at(elevation: f64, position: f64, rows: usize) -> RowStencil {
        let i = (position.floor() as isize).clamp(1, rows as isize - 3) as usize;
        RowStencil {
            elevation,
            rows: [i - 1, i, i + 1, i + 2],
            weights: catmull_rom((position - i as f64).clamp(0.0, 1.0)),
        }
    }
}

impl Rows {
    /// The rows for a few lookups (each column's own made on demand).
    fn few(shared: RowStencil) -> Rows {
        Rows { shared, own: None }
    }
}

/// A town's rings and weights (T d² interpolated in ln d): the four of the cubic and the two of the
/// linear interpolation (for the spread). They depend on its distance only.
#[derive(Debug, Clone, Copy)]
struct TownRings {
    cubic: [(usize, f64); 4],
    linear: ((usize, f64), (usize, f64)),
}

/// Each ring's sources of a field: (output × ring weight, azimuth), ring by ring.
type RingSources = Vec<Vec<(f64, f64)>>;

/// One ring of the kernel: its distance and its grid (shared with the cache).
#[derive(Clone)]
struct KernelRing {
    distance_km: f64,
    values: Arc<RingValues>,
    /// Each column's rows start this far above the horizon, rad: at the ring's horizon edge
    /// ([`crate::fast::horizon::table_edge`], 0 where there is none), as a city table's do. Away from its
    /// towns, low in the sky, a town's light rises from nothing at that edge by decades within a
    /// tenth of a degree; rows from the horizon put the edge between rows that are 0.1° apart
    /// there, where no interpolation can follow it (a lone cluster 40 km away missed by 17 %).
    edges: Vec<f64>,
}

impl Kernel {
    /// The elevation of row `row` (row 1 is the horizon).
    fn row_elevation(&self, row: usize) -> f64 {
        self.elevation_warp
            .inverse((row as f64 - 1.0) * self.step_elevation)
    }

    fn build(
        template: &PreparedCity,
        distance_range_km: (f64, f64),
        resolution: &Resolution,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> (Kernel, CacheUse) {
        let elevation_warp = Warp {
            fine_rad: KERNEL_HORIZON_FINE_RAD,
            coarse_rad: 30f64.to_radians(),
        };
        let azimuth_warp = Warp {
            fine_rad: 0.1f64.to_radians(),
            coarse_rad: 30f64.to_radians(),
        };
        let span_elevation = elevation_warp.forward(FRAC_PI_2);
        let span_azimuth = azimuth_warp.forward(PI);
        let real_rows = (span_elevation / resolution.grid_step).ceil() as usize + 1;
        let columns = (span_azimuth / resolution.grid_step).ceil() as usize + 1;
        let (near, far) = distance_range_km;
        // Rings sit at whole multiples of the ring step in ln d, whatever the towns' range, so that
        // kernels of other ranges share them (the cache): one ghost ring below the nearest city
        // and two past the farthest, so that every city has two rings on each side.
        let step = resolution.ring_step;
        let first = (near.max(1e-3).ln() / step).floor() as i64 - 1;
        let last = (far.max(near).max(1e-3).ln() / step).floor() as i64 + 2;
        let mut kernel = Kernel {
            ln_distance0: first as f64 * step,
            ring_step: step,
            rings: Vec::new(),
            elevation_warp,
            azimuth_warp,
            rows: real_rows + 2,
            step_elevation: span_elevation / (real_rows - 1) as f64,
            columns,
            step_azimuth: span_azimuth / (columns - 1) as f64,
            sphere_radius_km: match template.optics.earth {
                skyglow_model::geometry::Earth::Curved { sphere_radius_km } => {
                    Some(sphere_radius_km)
                }
                skyglow_model::geometry::Earth::Flat => None,
            },
            observer_height_km: template.observer_height_km,
        };
        let description = format!(
            "town kernel|rows from the edge|{}|ring step {:?}|grid {}x{} step {:?}|warps {:?}|{method:?}",
            kernel_key(template).unwrap_or_default(),
            step.to_bits(),
            kernel.rows,
            kernel.columns,
            resolution.grid_step.to_bits(),
            (elevation_warp, azimuth_warp),
        );
        // Each row's observer leg serves every ring built (made only if a ring is to be built).
        let legs = std::sync::OnceLock::new();
        let (rings, usage) = cache::rings(&description, first..=last, |j| {
            let legs = legs.get_or_init(|| kernel.row_legs(template));
            kernel.build_ring(template, (j as f64 * step).exp(), method, legs, evaluations)
        });
        kernel.rings = rings
            .into_iter()
            .enumerate()
            .map(|(k, values)| {
                let distance_km = (kernel.ln_distance0 + k as f64 * step).exp();
                KernelRing {
                    distance_km,
                    values,
                    edges: kernel.column_edges(distance_km),
                }
            })
            .collect();
        (kernel, usage)
    }

    /// The unit city `unit` (see [`unit_city`]) moved to `distance_km`, in the direction of relative
    /// azimuth β and elevation e: its line integral by the direct rule, cd km⁻².
    fn direct(
        unit: &PreparedCity,
        distance_km: f64,
        elevation: f64,
        beta: f64,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> f64 {
        Self::direct_along(
            unit,
            distance_km,
            elevation,
            beta,
            method,
            None,
            evaluations,
        )
    }

    /// [`Kernel::direct`] with the observer's columns from `leg` (the unit city's at this
    /// elevation's zenith angle, see [`kernel_direction`]).
    fn direct_along(
        unit: &PreparedCity,
        distance_km: f64,
        elevation: f64,
        beta: f64,
        method: &Method,
        leg: Option<&ObserverLeg>,
        evaluations: &AtomicU64,
    ) -> f64 {
        let dir = kernel_direction(elevation, beta);
        // A point city's integral is its centre element's (PreparedCity::integral), here at the
        // ring's distance rather than the unit city's own.
        let r = unit.element_integral_along(
            dir.zenith_rad,
            wrap_angle(dir.azimuth_rad),
            distance_km,
            method,
            leg,
        );
        evaluations.fetch_add(r.evaluations, Ordering::Relaxed);
        r.value.max(0.0)
    }

    /// tan χ of the horizon edge of a town `distance_km` away, if it has one.
    fn edge_tan_chi(&self, distance_km: f64) -> Option<f64> {
        (self.sphere_radius_km).and_then(|r| {
            crate::fast::horizon::horizon_edge_tan_chi(r, distance_km, self.observer_height_km)
        })
    }

    /// Where each column's rows start on the ring at `distance_km` (see [`KernelRing::edges`]).
    fn column_edges(&self, distance_km: f64) -> Vec<f64> {
        let tan_chi = self.edge_tan_chi(distance_km);
        (0..self.columns)
            .map(|column| {
                let beta = self.azimuth_warp.inverse(column as f64 * self.step_azimuth);
                crate::fast::horizon::table_edge(tan_chi, beta)
            })
            .collect()
    }

    /// The unit city's observer leg at each row's zenith angle (`None` on a flat Earth).
    fn row_legs(&self, template: &PreparedCity) -> Vec<Option<ObserverLeg>> {
        (0..self.rows)
            .into_par_iter()
            .map(|row| {
                let zenith = kernel_direction(self.row_elevation(row), 0.0).zenith_rad;
                template.observer_leg(zenith)
            })
            .collect()
    }

    fn build_ring(
        &self,
        template: &PreparedCity,
        distance_km: f64,
        method: &Method,
        legs: &[Option<ObserverLeg>],
        evaluations: &AtomicU64,
    ) -> RingValues {
        let (rows, columns) = (self.rows, self.columns);
        let edges = self.column_edges(distance_km);
        let raw: Vec<f64> = (columns..rows * columns)
            .into_par_iter()
            .map(|k| {
                let (row, column) = (k / columns, k % columns);
                let elevation = self.row_elevation(row) + edges[column];
                let beta = self.azimuth_warp.inverse(column as f64 * self.step_azimuth);
                // A row's leg is made for its elevation from the horizon.
                let leg = legs[row].as_ref().filter(|_| edges[column] == 0.0);
                Self::direct_along(
                    template,
                    distance_km,
                    elevation,
                    beta,
                    method,
                    leg,
                    evaluations,
                )
            })
            .collect();
        let open_row = (1..rows)
            .find(|&r| self.row_elevation(r) >= 5f64.to_radians())
            .unwrap_or(rows - 1);
        let open_peak = raw[(open_row - 1) * columns..]
            .iter()
            .copied()
            .fold(0.0f64, f64::max);
        let floor = (open_peak * FLOOR_OF_PEAK).max(1e-300);
        let mut values = vec![0.0; columns];
        values.extend(raw.iter().map(|&t| (t + floor).ln()));
        for column in 0..columns {
            // Linear extrapolation below the horizon (only the stencil of the first rows uses it).
            values[column] = 2.0 * values[columns + column] - values[2 * columns + column];
        }
        RingValues { floor, values }
    }

    /// The fractional row of elevation `e` (clamped to the sky).
    fn row_position(&self, elevation: f64) -> f64 {
        self.elevation_warp.forward(elevation.clamp(0.0, FRAC_PI_2)) / self.step_elevation + 1.0
    }

    /// The four columns around relative azimuth β and their Catmull-Rom weights (T is even in
    /// β with period 2π: the stencil is mirrored at 0 and at π).
    fn column_stencil(&self, beta: f64) -> ([usize; 4], [f64; 4]) {
        let b = wrap_angle(beta).abs();
        let f = self.azimuth_warp.forward(b) / self.step_azimuth;
        let i = (f.floor() as isize).clamp(0, self.columns as isize - 2);
        let w = catmull_rom((f - i as f64).clamp(0.0, 1.0));
        let last = self.columns as isize - 1;
        let columns = [0, 1, 2, 3].map(|a| {
            let j = (i - 1 + a as isize).abs();
            (if j > last { 2 * last - j } else { j }) as usize
        });
        (columns, w)
    }

    /// The four rows around elevation e and their Catmull-Rom weights.
    fn row_stencil(&self, elevation: f64) -> RowStencil {
        RowStencil::at(elevation, self.row_position(elevation), self.rows)
    }

    /// The stencil of kernel row `row` itself (for a column from the horizon: its own value).
    fn exact_row(&self, row: usize) -> RowStencil {
        let last = self.rows - 1;
        RowStencil {
            elevation: self.row_elevation(row),
            rows: [
                row.saturating_sub(1),
                row,
                (row + 1).min(last),
                (row + 2).min(last),
            ],
            weights: [0.0, 1.0, 0.0, 0.0],
        }
    }

    /// The rows of one elevation for many lookups there (see [`Rows`]).
    fn rows_for_many(&self, elevation: f64) -> Rows {
        let shared = self.row_stencil(elevation);
        let own = (self.rings.iter())
            .flat_map(|ring| {
                ring.edges.iter().map(move |&edge| match edge {
                    0.0 => shared,
                    edge => self.row_stencil(elevation - edge),
                })
            })
            .collect();
        Rows {
            shared,
            own: Some(own),
        }
    }

    /// The rows of `rows`' elevation in column `column` of ring `k`: its own where the column's
    /// rows start at an edge.
    fn column_rows(&self, k: usize, column: usize, rows: &Rows) -> RowStencil {
        match (self.rings[k].edges[column], &rows.own) {
            (0.0, _) => rows.shared,
            (_, Some(own)) => own[k * self.columns + column],
            (edge, None) => self.row_stencil(rows.shared.elevation - edge),
        }
    }

    /// ln(T + floor) of ring `k` in column `column` at the elevation of `rows`. Every lookup
    /// interpolates the rings at one elevation, as the field's rows sum them.
    fn ring_ln(&self, k: usize, column: usize, rows: &Rows) -> f64 {
        let own = self.column_rows(k, column, rows);
        let values = &self.rings[k].values.values;
        (0..4)
            .map(|r| own.weights[r] * values[own.rows[r] * self.columns + column])
            .sum()
    }

    /// T of ring `k` at the elevation of `rows` and on the column stencil of a β, cd km⁻².
    fn ring_at(&self, k: usize, rows: &Rows, (columns, column_w): &ColumnStencil) -> f64 {
        let ln: f64 = (0..4)
            .map(|c| column_w[c] * self.ring_ln(k, columns[c], rows))
            .sum();
        (ln.exp() - self.rings[k].values.floor).max(0.0)
    }

    /// The rings around `distance_km` and the weights that turn their T d² into this distance's.
    fn ring_weights(&self, distance_km: f64) -> [(usize, f64); 4] {
        let x = (distance_km.ln() - self.ln_distance0) / self.ring_step;
        let k = (x.floor() as isize).clamp(1, self.rings.len() as isize - 3) as usize;
        let l = lagrange_cubic(x - k as f64);
        let mut out = [(0, 0.0); 4];
        for (a, la) in l.iter().enumerate() {
            let ring = k - 1 + a;
            let d = self.rings[ring].distance_km;
            out[a] = (ring, la * (d / distance_km).powi(2));
        }
        out
    }

    /// T of ring `k` by bilinear interpolation on the inner two rows (each column's own) and the
    /// inner two columns of the stencils, cd km⁻².
    fn ring_at_linear(&self, k: usize, rows: &Rows, (columns, column_w): &ColumnStencil) -> f64 {
        let ring = &self.rings[k];
        // Catmull-Rom reproduces linear functions: the weights' first moment is the fraction t.
        let fraction = |w: &[f64; 4]| -w[0] + w[2] + 2.0 * w[3];
        let along_rows = |c: usize| {
            let own = self.column_rows(k, columns[c], rows);
            let ty = fraction(&own.weights);
            let ln = |r: usize| ring.values.values[own.rows[r] * self.columns + columns[c]];
            (1.0 - ty) * ln(1) + ty * ln(2)
        };
        let tx = fraction(column_w);
        let ln = (1.0 - tx) * along_rows(1) + tx * along_rows(2);
        (ln.exp() - ring.values.floor).max(0.0)
    }

    /// T and its *spread*, an estimate of its interpolation error, cd km⁻²: the difference from
    /// the linear interpolation on the same cells in d, e and β (which is first-order where the
    /// cubic is third: where the kernel is resolved the spread is the larger, where it is not the
    /// two are alike; the band's bound is a measured multiple of it).
    fn value_and_spread(&self, distance_km: f64, elevation: f64, beta: f64) -> (f64, f64) {
        let rings = self.town_rings(distance_km);
        self.value_and_spread_on(&Rows::few(self.row_stencil(elevation)), beta, &rings)
    }

    /// [`Kernel::value_and_spread`] at the elevation of `rows`, from a town's rings.
    fn value_and_spread_on(&self, rows: &Rows, beta: f64, rings: &TownRings) -> (f64, f64) {
        let columns = self.column_stencil(beta);
        let cubic = self.value_on(rows, &columns, &rings.cubic);
        let ((k, wk), (j, wj)) = rings.linear;
        let linear = wk * self.ring_at_linear(k, rows, &columns)
            + wj * self.ring_at_linear(j, rows, &columns);
        (cubic, (cubic - linear).abs())
    }

    /// The rings of a town at `distance_km` with their weights: cubic and linear.
    fn town_rings(&self, distance_km: f64) -> TownRings {
        let cubic = self.ring_weights(distance_km);
        let x = (distance_km.ln() - self.ln_distance0) / self.ring_step;
        let k = cubic[1].0;
        let t = (x - k as f64).clamp(0.0, 1.0);
        let d2 = |j: usize| (self.rings[j].distance_km / distance_km).powi(2);
        TownRings {
            cubic,
            linear: ((k, (1.0 - t) * d2(k)), (k + 1, t * d2(k + 1))),
        }
    }

    /// T of a unit city at `distance_km`, (e, β), from the four rings around it at elevation e.
    fn value(&self, distance_km: f64, elevation: f64, beta: f64) -> f64 {
        self.value_at(&Rows::few(self.row_stencil(elevation)), distance_km, beta)
    }

    /// [`Kernel::value`] at the elevation of `rows`.
    fn value_at(&self, rows: &Rows, distance_km: f64, beta: f64) -> f64 {
        let columns = self.column_stencil(beta);
        self.value_on(rows, &columns, &self.ring_weights(distance_km))
    }

    /// Whether `distance_km` lies between the kernel's first and last real rings.
    fn covers(&self, distance_km: f64) -> bool {
        let n = self.rings.len();
        n >= 4 && (self.rings[1].distance_km..=self.rings[n - 2].distance_km).contains(&distance_km)
    }

    /// T on an (e, β) stencil from rings with their weights.
    fn value_on(&self, rows: &Rows, columns: &ColumnStencil, weights: &[(usize, f64); 4]) -> f64 {
        weights
            .iter()
            .map(|&(k, w)| w * self.ring_at(k, rows, columns))
            .sum::<f64>()
            .max(0.0)
    }
}

/// Cubic Lagrange weights on nodes −1, 0, 1, 2 at `t` (between nodes 0 and 1 in use).
fn lagrange_cubic(t: f64) -> [f64; 4] {
    [
        -t * (t - 1.0) * (t - 2.0) / 6.0,
        (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
        -(t + 1.0) * t * (t - 2.0) / 2.0,
        (t + 1.0) * t * (t - 1.0) / 6.0,
    ]
}

/// The observer's height above the towns' ground as a fourth axis of a field's kernel: one
/// kernel a node of height (at whole multiples of the step, so that the cache shares them), each
/// town's output split between the four nodes around its height by cubic Lagrange weights, as
/// between rings. Every node's kernel has the same grid and rings (the field's `kernel` is node
/// 0's, for the grid).
struct HeightAxis {
    /// The observer's height above node 0's ground, km; nodes are `step_km` apart.
    height0_km: f64,
    step_km: f64,
    kernels: Vec<Kernel>,
    /// Each member's observer height, km.
    member_heights: Vec<f64>,
}

impl HeightAxis {
    /// The kernels for towns whose observer heights are `heights` (km, each at least two steps),
    /// `template` a unit town of the kind at any height.
    fn build(
        template: &PreparedCity,
        heights: Vec<f64>,
        distance_range_km: (f64, f64),
        resolution: &Resolution,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> (HeightAxis, CacheUse) {
        let step = resolution.height_step_km;
        let (low, high) = (heights.iter()).fold((f64::INFINITY, 0.0f64), |(lo, hi), &h| {
            (lo.min(h), hi.max(h))
        });
        // One node below the lowest town and two past the highest, as for the rings.
        let first = ((low / step).floor() as i64 - 1).max(0);
        let last = (high / step).floor() as i64 + 2;
        let level = level_town(template);
        let mut usage = CacheUse::default();
        let kernels = (first..=last)
            .map(|j| {
                let node = level.with_observer_height(j as f64 * step);
                let (kernel, used) =
                    Kernel::build(&node, distance_range_km, resolution, method, evaluations);
                usage += used;
                kernel
            })
            .collect();
        let axis = HeightAxis {
            height0_km: first as f64 * step,
            step_km: step,
            kernels,
            member_heights: heights,
        };
        (axis, usage)
    }

    /// The four nodes around `height_km` and their weights.
    fn node_weights(&self, height_km: f64) -> [(usize, f64); 4] {
        let x = (height_km - self.height0_km) / self.step_km;
        let k = (x.floor() as isize).clamp(1, self.kernels.len() as isize - 3) as usize;
        let l = lagrange_cubic(x - k as f64);
        [0, 1, 2, 3].map(|a| (k - 1 + a, l[a]))
    }

    /// T of member `c` at `distance_km`, (e, β), cd km⁻² per unit of its output.
    fn value(&self, c: usize, distance_km: f64, elevation: f64, beta: f64) -> f64 {
        (self.node_weights(self.member_heights[c]).iter())
            .map(|&(k, w)| w * self.kernels[k].value(distance_km, elevation, beta))
            .sum::<f64>()
            .max(0.0)
    }

    /// [`HeightAxis::value`] at the elevation of `rows`, each node's (see [`Kernel::rows_for_many`]).
    fn value_at(&self, rows: &[Rows], c: usize, distance_km: f64, beta: f64) -> f64 {
        (self.node_weights(self.member_heights[c]).iter())
            .map(|&(k, w)| w * self.kernels[k].value_at(&rows[k], distance_km, beta))
            .sum::<f64>()
            .max(0.0)
    }
}

/// The unit town `template` with its ground at the observer's height, its coefficients and sphere
/// to 12 digits: the same for every town of its [`height_kind_key`], whichever is the template
/// (they differ in their last bits, coming from different altitudes), so that a field's nodes,
/// and their cache keys, do not change when a town is moved or raised.
fn level_town(template: &PreparedCity) -> PreparedCity {
    let round = |v: f64| format!("{v:.12e}").parse::<f64>().unwrap_or(v);
    let mut level = template.with_observer_height(0.0);
    let c = &mut level.optics.coefficients;
    c.molecular_per_km = round(c.molecular_per_km);
    c.aerosol_scattering_per_km = round(c.aerosol_scattering_per_km);
    c.aerosol_extinction_per_km = round(c.aerosol_extinction_per_km);
    if let skyglow_model::geometry::Earth::Curved { sphere_radius_km } = &mut level.optics.earth {
        *sphere_radius_km = round(*sphere_radius_km);
    }
    level
}

/// How a field sums its horizon band (below [`HORIZON_BAND_RAD`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum BandRule {
    /// Each town from the interpolated kernel with an error bound, those with the largest bounds
    /// evaluated directly: the cost is a lookup per town and band pixel.
    PerTown,
    /// From the field's rows, as above the band, held to the tolerance by the field's checks (which
    /// then sample the band too): for towns far enough that the kernel follows their light there
    /// (see [`BAND_ROWS_FROM_KM`]).
    Rows,
}

/// The fields of one kernel group (`members`, scene indices into `cities`, all with one
/// [`kernel_key`]) at `tolerance` with the direct rule `method`: the towns from
/// [`BAND_ROWS_FROM_KM`] on as a [`BandRule::Rows`] field, the nearer ones as a
/// [`BandRule::PerTown`] field. Where the far field misses its tolerance the split moves out;
/// where fewer towns than the near ones, or fewer than [`BAND_ROWS_MIN_TOWNS`], are left beyond
/// it, the whole group is one per-town field. Where a per-town field misses its tolerance its
/// nearest towns are left to tables of their own ([`per_town_field`]).
pub fn town_fields(
    cities: &[PreparedCity],
    mut members: Vec<usize>,
    tolerance: f64,
    method: &Method,
) -> Vec<TownField> {
    let distance = |i: usize| cities[i].distance_km;
    members.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)));
    let mut split_km = BAND_ROWS_FROM_KM;
    let mut tried = None;
    loop {
        let near = members.partition_point(|&i| distance(i) < split_km);
        let far = members.len() - near;
        if far < BAND_ROWS_MIN_TOWNS || far < near {
            return vec![per_town_field(cities, members, tolerance, method)];
        }
        if tried == Some(near) {
            // The same towns as the split before, which missed (a field is built deterministically).
            split_km *= 2.0;
            continue;
        }
        tried = Some(near);
        let beyond = members[near..].to_vec();
        let rows = TownField::build_with_band(cities, beyond, tolerance, method, BandRule::Rows);
        if rows.estimated_error <= tolerance {
            let mut fields = vec![rows];
            if near > 0 {
                members.truncate(near);
                fields.push(per_town_field(cities, members, tolerance, method));
            }
            return fields;
        }
        split_km *= 2.0;
    }
}

/// The fields over heights ([`TownField::build_over_heights`]) of the point towns `include`
/// takes, grouped by [`height_kind_key`], at `tolerance` with the direct rule `method`: of each
/// group, the towns from [`HEIGHT_AXIS_FROM_KM`] on with the observer at least
/// [`HEIGHT_AXIS_MIN_KM`] (and two height steps) above their ground. Where a field misses its
/// tolerance it is built again from twice as far, up to [`HEIGHT_AXIS_UP_TO_KM`]; the last is
/// returned if none keeps it (then its towns get tables: the caller checks).
pub fn height_fields(
    cities: &[PreparedCity],
    include: impl Fn(usize) -> bool,
    tolerance: f64,
    method: &Method,
) -> Vec<TownField> {
    let lowest_km =
        HEIGHT_AXIS_MIN_KM.max(2.0 * Resolution::over_heights(tolerance).height_step_km);
    let mut groups: std::collections::BTreeMap<String, Vec<usize>> = Default::default();
    for (i, city) in cities.iter().enumerate() {
        if !include(i)
            || city.distance_km < HEIGHT_AXIS_FROM_KM
            || city.observer_height_km < lowest_km
        {
            continue;
        }
        if let Some(key) = height_kind_key(city) {
            groups.entry(key).or_default().push(i);
        }
    }
    let distance = |i: usize| cities[i].distance_km;
    let mut fields = Vec::new();
    for mut members in groups.into_values() {
        members.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)));
        let mut split_km = HEIGHT_AXIS_FROM_KM;
        let mut missed: Option<(usize, TownField)> = None;
        loop {
            let first = members.partition_point(|&i| distance(i) < split_km);
            if members.len() - first < AGGREGATE_MIN_CITIES {
                break;
            }
            split_km *= 2.0;
            let field = match missed.take() {
                // The same towns as the split before: the same field (built deterministically).
                Some((tried, field)) if tried == first => field,
                _ => TownField::build_over_heights(
                    cities,
                    members[first..].to_vec(),
                    tolerance,
                    method,
                ),
            };
            if field.estimated_error <= tolerance || split_km > HEIGHT_AXIS_UP_TO_KM {
                fields.push(field);
                break;
            }
            missed = Some((first, field));
        }
    }
    fields
}

/// A [`BandRule::PerTown`] field of `members` (sorted by distance); where it misses its tolerance,
/// again without the towns nearer than [`NEAREST_LEFT_OUT_FROM_KM`], then twice that, up to
/// [`NEAREST_LEFT_OUT_UP_TO_KM`], until it keeps it (the towns left out are not members: they get
/// tables). The last field is returned if none keeps it (then every member gets a table).
fn per_town_field(
    cities: &[PreparedCity],
    members: Vec<usize>,
    tolerance: f64,
    method: &Method,
) -> TownField {
    let mut field = TownField::build(cities, members.clone(), tolerance, method);
    let mut cut_km = NEAREST_LEFT_OUT_FROM_KM;
    let mut left_out = 0;
    while field.estimated_error > tolerance && cut_km <= NEAREST_LEFT_OUT_UP_TO_KM {
        let first = members.partition_point(|&i| cities[i].distance_km < cut_km);
        if members.len() - first < AGGREGATE_MIN_CITIES {
            break;
        }
        if first > left_out {
            field = TownField::build(cities, members[first..].to_vec(), tolerance, method);
            left_out = first;
        }
        cut_km *= 2.0;
    }
    field
}

/// One row of the field: ln(S + floor) on a periodic grid of azimuths from north.
struct FieldRow {
    samples: Vec<f64>,
}

/// The sky of many point cities that share a kernel.
pub struct TownField {
    /// The scene indices of its cities.
    pub members: Vec<usize>,
    /// How its horizon band is summed.
    pub band: BandRule,
    kernel: Kernel,
    /// For towns at several heights above their ground: a kernel a node of height (`kernel` is
    /// node 0's).
    heights: Option<HeightAxis>,
    /// Each member's output scale, azimuth and distance.
    sources: Vec<(f64, f64, f64)>,
    /// Each member's rings in the kernel (the horizon band's lookups).
    town_rings: Vec<TownRings>,
    /// The first member with a unit output at azimuth 0: the kernel's city.
    template: PreparedCity,
    /// In the horizon band, a town's error bound is [`BAND_SPREAD_FACTOR`] times its kernel
    /// spread plus this fraction of its light (the kernel's error beyond the spreads, relative to the
    /// sky, the worst the check found in the band).
    band_noise: f64,
    /// The horizon band's allowance: the towns' bounds left unevaluated are at most this fraction
    /// of the band's sky.
    band_share: f64,
    /// Rows on the kernel's, `row_factor` to a kernel row (row 0 a ghost below the horizon).
    rows: Vec<FieldRow>,
    /// Field rows to a kernel row.
    row_factor: usize,
    /// A per-town band's split in azimuth (see [`BAND_WINDOW_RAD`]); None: every town one by one.
    window: Option<BandWindow>,
    floor: f64,
    /// The worst error the self-checks found: the kernel's plus the field's (relative).
    pub estimated_error: f64,
    /// Integrand evaluations spent on the kernel and the checks.
    pub build_evaluations: u64,
    /// The kernel's rings (of every refinement) computed and found in the cache.
    pub kernel_rings: CacheUse,
}

impl TownField {
    /// The field of `members` (scene indices into `cities`, all with one [`kernel_key`]) for
    /// `tolerance`, with the direct rule `method`, its horizon band summed per town.
    pub fn build(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
    ) -> TownField {
        Self::build_with_band(cities, members, tolerance, method, BandRule::PerTown)
    }

    /// [`TownField::build`] with the horizon band summed by `band`.
    pub fn build_with_band(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
        band: BandRule,
    ) -> TownField {
        Self::build_over(cities, members, tolerance, method, band, false)
    }

    /// The field of `members` (scene indices into `cities`, all with one [`height_kind_key`], the
    /// observer at least two height steps above each one's ground) over their heights
    /// ([`HeightAxis`]), its horizon band from its rows.
    pub fn build_over_heights(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
    ) -> TownField {
        Self::build_over(cities, members, tolerance, method, BandRule::Rows, true)
    }

    fn build_over(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
        band: BandRule,
        over_heights: bool,
    ) -> TownField {
        let evaluations = AtomicU64::new(0);
        let template = &unit_city(&cities[members[0]]);
        let sources: Vec<(f64, f64, f64)> = members
            .iter()
            .map(|&i| {
                let c = &cities[i];
                let scale = unit_emission(c).map_or(0.0, |(s, _)| s);
                (scale, c.azimuth_rad, c.distance_km.max(1e-3))
            })
            .collect();
        let near = sources.iter().map(|s| s.2).fold(f64::INFINITY, f64::min);
        let far = sources.iter().map(|s| s.2).fold(0.0, f64::max);
        let share = 0.5 * tolerance;
        let mut resolution = match over_heights {
            true => Resolution::over_heights(tolerance),
            false => Resolution::for_tolerance(tolerance),
        };
        let heights: Vec<f64> = (members.iter())
            .map(|&i| cities[i].observer_height_km)
            .collect();
        let kernels = |resolution: &Resolution| -> (Kernel, Option<HeightAxis>, CacheUse) {
            let range = (near, far);
            if over_heights {
                let (axis, usage) = HeightAxis::build(
                    template,
                    heights.clone(),
                    range,
                    resolution,
                    method,
                    &evaluations,
                );
                (axis.kernels[0].clone(), Some(axis), usage)
            } else {
                let (kernel, usage) =
                    Kernel::build(template, range, resolution, method, &evaluations);
                (kernel, None, usage)
            }
        };
        let record_key = Self::record_key(template, &sources, &heights, tolerance, method, band);
        let finished = cache::field_record(&record_key).and_then(|r| FinishedRound::decode(&r));
        if let Some(finished) = finished {
            resolution = finished.resolution;
        }
        let (kernel, heights, mut kernel_rings) = kernels(&resolution);
        let mut field = TownField {
            members,
            band,
            kernel,
            heights,
            sources,
            town_rings: Vec::new(),
            template: template.clone(),
            band_noise: 1.0,
            band_share: BAND_SHARE * tolerance,
            rows: Vec::new(),
            row_factor: 1,
            window: None,
            floor: 0.0,
            estimated_error: 0.0,
            build_evaluations: 0,
            kernel_rings: CacheUse::default(),
        };
        if let Some(finished) = finished {
            // The same field was built before: its last round again, with that round's check.
            field.row_factor = finished.row_factor;
            field.finish_round(&finished, resolution.azimuth_factor);
            field.kernel_rings = kernel_rings;
            return field;
        }
        let mut window_width = (band == BandRule::PerTown
            && field.sources.len() >= BAND_WINDOW_MIN_TOWNS)
            .then_some(BAND_WINDOW_RAD);
        // Each half of the tolerance refined on its own: the kernel (finer rings and grid) where
        // its sampled error misses, the azimuth grids where the aggregation misses; the band's
        // window widens where its rows' error takes too much of the band's allowance.
        let tables_cost = TABLE_LINE_INTEGRALS * field.sources.len() as f64;
        let mut kernel_refinements = 0;
        // The aggregation's error before its last refinement, and the axis refined: its error is
        // in azimuth (the bins and samples) or in elevation (the rows, where a lone cluster's light
        // rises from its towns' horizon edges); each is refined while it helps, then the other.
        let mut aggregation_before = f64::INFINITY;
        let mut refine_rows = false;
        let mut axes_tried = 1;
        // The rows depend on the kernel and the azimuth samples only: a round that refined just
        // the band's window keeps them.
        let mut rows_current = false;
        for round in 1..=MAX_CHECK_ROUNDS {
            if !rows_current {
                field.assemble(resolution.azimuth_factor);
                rows_current = true;
            }
            field.window =
                window_width.map(|w| BandWindow::build(&field, w, resolution.azimuth_factor));
            let check = field.self_check(method, &evaluations);
            let window_fails = field.take_check(&check);
            let this_round = FinishedRound {
                resolution,
                row_factor: field.row_factor,
                window_width,
                window_dropped: window_fails,
                check,
            };
            if window_fails {
                window_width = window_width.map(|w| 2.0 * w).filter(|&w| w < FRAC_PI_2);
            }
            let kernel_budget = match field.estimated_error > tolerance {
                true => MISSING_KERNEL_SHARE_OF_TABLES,
                false => KERNEL_SHARE_OF_TABLES,
            };
            let refine_kernel = check.kernel > REFINE_ABOVE * share
                && (kernel_refinements < MAX_REFINEMENTS
                    || field.refined_kernel_cost() <= kernel_budget * tables_cost);
            let aggregation_misses = check.aggregation > REFINE_ABOVE * share;
            if aggregation_misses && check.aggregation >= 0.9 * aggregation_before {
                refine_rows = !refine_rows;
                axes_tried += 1;
            }
            let room = match refine_rows {
                true => field.row_factor < MAX_ROW_FACTOR,
                false => resolution.azimuth_factor * MIN_AZIMUTH_SAMPLES < MAX_AZIMUTH_SAMPLES,
            };
            let aggregation_fails = aggregation_misses && axes_tried <= 2 && room;
            // The kernel's error alone misses and is refined no more: no other refinement helps.
            let hopeless = !refine_kernel && check.kernel.max(check.faint_band) > tolerance;
            if round == MAX_CHECK_ROUNDS
                || hopeless
                || !(refine_kernel || aggregation_fails || window_fails)
            {
                if window_fails {
                    // Its rows still miss: the band town by town, which holds to its share.
                    field.window = None;
                }
                cache::remember_field(&record_key, &this_round.encode());
                break;
            }
            if refine_kernel {
                kernel_refinements += 1;
                resolution.ring_step /= REFINE_FACTOR;
                resolution.grid_step /= REFINE_FACTOR;
                resolution.height_step_km /= REFINE_FACTOR;
                let (kernel, heights, usage) = kernels(&resolution);
                field.kernel = kernel;
                field.heights = heights;
                kernel_rings += usage;
                rows_current = false;
            }
            if aggregation_fails {
                aggregation_before = check.aggregation;
                match refine_rows {
                    true => field.row_factor *= 2,
                    false => resolution.azimuth_factor *= 2,
                }
                rows_current = false;
            }
        }
        field.build_evaluations = evaluations.into_inner();
        field.kernel_rings = kernel_rings;
        field
    }

    /// Take `check`'s results into the field: its estimated error, the band's noise and the
    /// window's error; whether the window misses its share of the band's allowance.
    fn take_check(&mut self, check: &FieldCheck) -> bool {
        self.estimated_error = check.kernel.max(check.faint_band) + check.aggregation;
        // Twice the worst seen (the check samples the band), and at least the kernel's error
        // above the band: where every band check is darker than the floor (a lone cluster away
        // from its azimuth) none measures it.
        self.band_noise = (2.0 * check.band_noise).max(check.kernel).min(1.0);
        let band_share = self.band_share;
        self.window.as_mut().is_some_and(|w| {
            // Twice the worst seen, as for the band noise.
            w.error = (2.0 * check.window).max(check.kernel).min(1.0);
            w.error > BAND_WINDOW_SHARE * band_share
        })
    }

    /// The field as a build's last round left it (`finished`), its kernel already that round's:
    /// its rows, its band's window and that round's check, with no integrand evaluated.
    fn finish_round(&mut self, finished: &FinishedRound, azimuth_factor: usize) {
        self.assemble(azimuth_factor);
        self.window = (finished.window_width).map(|w| BandWindow::build(self, w, azimuth_factor));
        self.take_check(&finished.check);
        if finished.window_dropped {
            self.window = None;
        }
    }

    /// What a field's build depends on, for its [`FinishedRound`] in the cache: its towns' kind
    /// (the unit city, but its name), each town's output, azimuth, distance and height (hashed),
    /// the tolerance, the direct rule and the band's rule.
    fn record_key(
        template: &PreparedCity,
        sources: &[(f64, f64, f64)],
        heights: &[f64],
        tolerance: f64,
        method: &Method,
        band: BandRule,
    ) -> String {
        let unit = PreparedCity {
            name: String::new(),
            ..template.clone()
        };
        let towns: Vec<u8> = (sources.iter())
            .flat_map(|&(scale, azimuth, distance)| [scale, azimuth, distance])
            .chain(heights.iter().copied())
            .flat_map(f64::to_le_bytes)
            .collect();
        format!(
            "town field|{unit:?}|{band:?}|tolerance {:?}|{method:?}|{} towns {:016x}",
            tolerance.to_bits(),
            sources.len(),
            cache::hash(&towns)
        )
    }

    /// Azimuth samples of the row at `elevation`.
    fn azimuth_samples(elevation: f64, factor: usize) -> usize {
        let step = AZIMUTH_STEP_OF_ELEVATION * elevation.max(PEAK_FLOOR_RAD);
        ((TAU / step).ceil() as usize)
            .next_power_of_two()
            .saturating_mul(factor)
            .clamp(MIN_AZIMUTH_SAMPLES, MAX_AZIMUTH_SAMPLES)
    }

    /// Every real row of the field: the sum over rings of (bins ⊛ kernel row); and each town's rings.
    fn assemble(&mut self, factor: usize) {
        self.town_rings = (self.sources.iter())
            .map(|s| self.kernel.town_rings(s.2))
            .collect();
        let per_node = self.node_sources();
        // Rows below the horizon band's stencil are never looked up (the band takes each town
        // from the kernel) and are left empty: they are the finest in azimuth, most of the FFTs.
        // One row of margin for the GPU's f32 row position at the band's edge.
        let m = self.row_factor;
        let first_used = match self.band {
            BandRule::PerTown => self.field_row_stencil(HORIZON_BAND_RAD).rows[0]
                .saturating_sub(1)
                .max(1),
            BandRule::Rows => 1,
        };
        let field_rows = self.field_row_count();
        let rows: Vec<Vec<f64>> = (1..field_rows)
            .into_par_iter()
            .map(|row| {
                if row < first_used {
                    return Vec::new();
                }
                let n = Self::azimuth_samples(self.field_row_elevation(row), factor);
                let mut sum = vec![0.0; n];
                for (node, per_ring) in &per_node {
                    let stencil = match (row - 1) % m {
                        0 => node.exact_row(1 + (row - 1) / m),
                        _ => node.row_stencil(self.field_row_elevation(row)),
                    };
                    let node_sum = Self::row_sum(node, per_ring, &stencil, n, None);
                    sum.iter_mut().zip(node_sum).for_each(|(s, v)| *s += v);
                }
                sum
            })
            .collect();
        let open_row = (1..field_rows)
            .find(|&r| self.field_row_elevation(r) >= 5f64.to_radians())
            .unwrap_or(field_rows - 1);
        let open_peak = rows[open_row - 1..]
            .iter()
            .flatten()
            .copied()
            .fold(0.0f64, f64::max);
        self.floor = (open_peak * FLOOR_OF_PEAK).max(1e-300);
        let floor = self.floor;
        let mut field_rows: Vec<FieldRow> = rows
            .into_iter()
            .map(|s| FieldRow {
                samples: s.iter().map(|&v| (v.max(0.0) + floor).ln()).collect(),
            })
            .collect();
        // The ghost row below the horizon (used only if the horizon row is): the first row's
        // samples, extrapolated linearly from the second resampled onto them.
        let first = &field_rows[0];
        let ghost: Vec<f64> = if first_used > 1 {
            Vec::new()
        } else {
            (0..first.samples.len())
                .map(|i| {
                    let phi = TAU * i as f64 / first.samples.len() as f64;
                    2.0 * first.samples[i] - periodic(&field_rows[1].samples, phi)
                })
                .collect()
        };
        field_rows.insert(0, FieldRow { samples: ghost });
        self.rows = field_rows;
    }

    /// Each ring's sources: (output × ring weight, azimuth).
    fn ring_sources(&self) -> Vec<Vec<(f64, f64)>> {
        ring_sources(&self.kernel, &self.sources)
    }

    /// Each node's kernel and its rings' sources (one node but over heights), each town's output
    /// weighted by its node weights.
    fn node_sources(&self) -> Vec<(&Kernel, RingSources)> {
        let Some(axis) = &self.heights else {
            return vec![(&self.kernel, self.ring_sources())];
        };
        let mut per_node = vec![Vec::new(); axis.kernels.len()];
        for (c, &(scale, azimuth, distance)) in self.sources.iter().enumerate() {
            for (k, w) in axis.node_weights(axis.member_heights[c]) {
                per_node[k].push((scale * w, azimuth, distance));
            }
        }
        (axis.kernels.iter().zip(per_node))
            .map(|(kernel, sources)| (kernel, ring_sources(kernel, &sources)))
            .collect()
    }

    /// The interpolated kernel's T of member `c` at (e, β), cd km⁻² per unit of its output.
    fn member_value(&self, c: usize, elevation: f64, beta: f64) -> f64 {
        let distance = self.sources[c].2;
        match &self.heights {
            Some(axis) => axis.value(c, distance, elevation, beta),
            None => self.kernel.value(distance, elevation, beta),
        }
    }

    /// The rows of an elevation for every member's lookup there: one [`Rows`] a node of height.
    fn rows_for_members(&self, elevation: f64) -> Vec<Rows> {
        match &self.heights {
            Some(axis) => (axis.kernels.iter())
                .map(|k| k.rows_for_many(elevation))
                .collect(),
            None => vec![self.kernel.rows_for_many(elevation)],
        }
    }

    /// [`TownField::member_value`] at the elevation of `rows` ([`TownField::rows_for_members`]).
    fn member_value_at(&self, rows: &[Rows], c: usize, beta: f64) -> f64 {
        let distance = self.sources[c].2;
        match &self.heights {
            Some(axis) => axis.value_at(rows, c, distance, beta),
            None => self.kernel.value_at(&rows[0], distance, beta),
        }
    }

    /// Member `c`'s unit city (output 1, azimuth 0), at its own height above its ground.
    fn member_unit(&self, c: usize) -> PreparedCity {
        match &self.heights {
            Some(axis) => (self.template).with_observer_height(axis.member_heights[c]),
            None => self.template.clone(),
        }
    }

    /// One row's S at `n` azimuths: Σ over rings of the circular convolution of the ring's bins
    /// with its kernel row, by FFT.
    /// With a `window` width, each town's light is weighted by 1 − [`window_weight`] (the band
    /// window's rows).
    fn row_sum(
        kernel: &Kernel,
        per_ring: &[Vec<(f64, f64)>],
        rows: &RowStencil,
        n: usize,
        window: Option<f64>,
    ) -> Vec<f64> {
        let rows = Rows::few(*rows);
        let row_ln = |ring: usize, column: usize| kernel.ring_ln(ring, column, &rows);
        convolve_rings(kernel, per_ring, row_ln, n, window)
    }
}

/// Each ring's sources, (output × ring weight, azimuth), of `sources` (output scale, azimuth,
/// distance).
fn ring_sources(kernel: &Kernel, sources: &[(f64, f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut per_ring = vec![Vec::new(); kernel.rings.len()];
    for &(scale, azimuth, distance) in sources {
        for (k, w) in kernel.ring_weights(distance) {
            per_ring[k].push((scale * w, azimuth));
        }
    }
    per_ring
}

/// S at `n` azimuths of the kernel row whose ln(T + floor) at a ring's column is `row_ln`: Σ over
/// rings of the circular convolution of the ring's bins with that row, by FFT (see
/// [`TownField::row_sum`]).
fn convolve_rings(
    kernel: &Kernel,
    per_ring: &[Vec<(f64, f64)>],
    row_ln: impl Fn(usize, usize) -> f64,
    n: usize,
    window: Option<f64>,
) -> Vec<f64> {
    let mut planner = FftPlanner::<f64>::new();
    let forward = planner.plan_fft_forward(n);
    let inverse = planner.plan_fft_inverse(n);
    let step = TAU / n as f64;
    let mut total = vec![Complex::new(0.0, 0.0); n];
    // The row's azimuths fall on the same columns of every ring.
    let stencils: Vec<([usize; 4], [f64; 4])> = (0..n)
        .map(|m| kernel.column_stencil(m as f64 * step))
        .collect();
    let beyond_window: Vec<f64> = (0..n)
        .map(|m| window.map_or(1.0, |w| 1.0 - window_weight(m as f64 * step, w)))
        .collect();
    for (k, (ring, sources)) in kernel.rings.iter().zip(per_ring).enumerate() {
        if sources.is_empty() {
            continue;
        }
        let mut bins = vec![Complex::new(0.0, 0.0); n];
        for &(weight, azimuth) in sources {
            let p = azimuth.rem_euclid(TAU) / step;
            let i = p.floor();
            let w = catmull_rom(p - i);
            for (a, wa) in w.iter().enumerate() {
                let j = (i as isize - 1 + a as isize).rem_euclid(n as isize) as usize;
                bins[j].re += weight * wa;
            }
        }
        // The row's ln T at each column, once (a column above an edge interpolates its own rows).
        let row: Vec<f64> = (0..kernel.columns).map(|c| row_ln(k, c)).collect();
        let mut response: Vec<Complex<f64>> = (stencils.iter().zip(&beyond_window))
            .map(|((columns, w), share)| {
                let ln: f64 = (0..4).map(|a| w[a] * row[columns[a]]).sum();
                Complex::new(share * (ln.exp() - ring.values.floor).max(0.0), 0.0)
            })
            .collect();
        forward.process(&mut bins);
        forward.process(&mut response);
        for ((t, b), r) in total.iter_mut().zip(&bins).zip(&response) {
            *t += b * r;
        }
    }
    inverse.process(&mut total);
    total.iter().map(|c| c.re / n as f64).collect()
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
    fn field_row_elevation(&self, row: usize) -> f64 {
        let k = &self.kernel;
        let position = (row as f64 - 1.0) / self.row_factor as f64;
        k.elevation_warp.inverse(position * k.step_elevation)
    }

    /// The field's rows around an elevation and their Catmull-Rom weights.
    fn field_row_stencil(&self, elevation: f64) -> RowStencil {
        let f = (self.kernel.row_position(elevation) - 1.0) * self.row_factor as f64 + 1.0;
        RowStencil::at(elevation, f, self.field_row_count())
    }

    /// The field's rows, ghosts included, on its kernel and row factor (those it is assembling).
    fn field_row_count(&self) -> usize {
        (self.kernel.rows - 2) * self.row_factor + 2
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
                    0 => Self::azimuth_samples(elevation, 1),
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
    fn self_check(&self, method: &Method, evaluations: &AtomicU64) -> FieldCheck {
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

impl TownField {
    /// The field as plain data, for another implementation of its lookups (the GPU's).
    pub fn export(&self) -> TownFieldData<'_> {
        let k = &self.kernel;
        TownFieldData {
            members: &self.members,
            band_by_rows: self.band == BandRule::Rows,
            sources: &self.sources,
            template: &self.template,
            band_spread_factor: BAND_SPREAD_FACTOR,
            band_noise: self.band_noise,
            band_share: self.band_share,
            band_floor: FIELD_FLOOR_CD_KM2,
            rows: self.rows.iter().map(|r| r.samples.as_slice()).collect(),
            row_factor: self.row_factor,
            floor: self.floor,
            kernel: KernelData {
                ln_distance0: k.ln_distance0,
                ring_step: k.ring_step,
                rings: k
                    .rings
                    .iter()
                    .map(|r| RingData {
                        distance_km: r.distance_km,
                        floor: r.values.floor,
                        values: &r.values.values,
                        edges: &r.edges,
                    })
                    .collect(),
                elevation_warp: k.elevation_warp,
                azimuth_warp: k.azimuth_warp,
                rows: k.rows,
                step_elevation: k.step_elevation,
                columns: k.columns,
                step_azimuth: k.step_azimuth,
            },
        }
    }

    /// The nodes of height of its kernel: 1 for towns of one height, more for a field over
    /// heights ([`TownField::build_over_heights`]).
    pub fn height_nodes(&self) -> usize {
        self.heights.as_ref().map_or(1, |axis| axis.kernels.len())
    }

    /// The line integrals of the next refinement's kernel, about (each of its steps divided by
    /// [`REFINE_FACTOR`]).
    fn refined_kernel_cost(&self) -> f64 {
        let k = &self.kernel;
        let axes = if self.heights.is_some() { 4 } else { 3 };
        (self.height_nodes() * k.rings.len() * k.rows * k.columns) as f64 * REFINE_FACTOR.powi(axes)
    }

    /// The width of the horizon band's window (see [`BAND_WINDOW_RAD`]) and its rows' error
    /// bound (relative to the sky); None where every town of the band is summed one by one.
    pub fn band_window(&self) -> Option<(f64, f64)> {
        self.window.as_ref().map(|w| (w.width_rad, w.error))
    }

    /// Whether `city` (a point town, not necessarily a member) can be looked up in this field's
    /// kernel: of the field's kind and within the kernel's distances.
    pub fn can_look_up(&self, city: &PreparedCity) -> bool {
        self.heights.is_none()
            && kernel_key(city).is_some_and(|k| Some(k) == kernel_key(&self.template))
            && self.kernel.covers(city.distance_km)
    }

    /// `city`'s light in `dir` from this field's kernel (see [`TownField::can_look_up`]), cd km⁻²,
    /// above the horizon band; None in the band, where the kernel alone is not held to the
    /// tolerance for near towns (the band's bounds do that for the field's own towns).
    pub fn town_value(&self, city: &PreparedCity, dir: Direction) -> Option<f64> {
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
    pub fn member_kernel_value(&self, c: usize, dir: Direction) -> f64 {
        let azimuth = self.sources[c].1;
        self.member_value(c, FRAC_PI_2 - dir.zenith_rad, dir.azimuth_rad - azimuth)
    }
}

/// A [`TownField`] as plain data: what its lookups read, named as there.
#[derive(Debug, Clone)]
pub struct TownFieldData<'a> {
    /// The scene indices of its cities.
    pub members: &'a [usize],
    /// Its horizon band comes from its rows (else from each member, see [`BandRule`]).
    pub band_by_rows: bool,
    /// Each member's output scale, azimuth (rad) and distance (km).
    pub sources: &'a [(f64, f64, f64)],
    /// The kernel's unit city (output 1, azimuth 0).
    pub template: &'a PreparedCity,
    /// In the horizon band, a town's error bound as a multiple of its kernel spread.
    pub band_spread_factor: f64,
    /// ... plus this fraction of its light.
    pub band_noise: f64,
    /// The bounds left unevaluated in a band pixel are at most this fraction of its sky.
    pub band_share: f64,
    /// Below this sky the band's towns are held to an absolute error (share × it), cd km⁻².
    pub band_floor: f64,
    /// ln(S + floor) on periodic azimuth grids, `row_factor` rows to a kernel row (row 0 a ghost
    /// below the horizon): field row j is at the kernel's fractional row 1 + (j − 1) / row_factor.
    pub rows: Vec<&'a [f64]>,
    /// Field rows to a kernel row.
    pub row_factor: usize,
    /// The floor under ln S, cd km⁻².
    pub floor: f64,
    /// The response kernel.
    pub kernel: KernelData<'a>,
}

/// The response kernel of a [`TownField`] as plain data.
#[derive(Debug, Clone)]
pub struct KernelData<'a> {
    /// ln d of ring 0; rings are `ring_step` apart.
    pub ln_distance0: f64,
    /// Step of the rings in ln d.
    pub ring_step: f64,
    /// Each ring's grid.
    pub rings: Vec<RingData<'a>>,
    /// The warp of the elevation.
    pub elevation_warp: Warp,
    /// The warp of the relative azimuth.
    pub azimuth_warp: Warp,
    /// Elevation rows, ghosts included (row 1 the horizon).
    pub rows: usize,
    /// Warped step of the rows.
    pub step_elevation: f64,
    /// β columns from 0 to π.
    pub columns: usize,
    /// Warped step of the columns.
    pub step_azimuth: f64,
}

/// One ring of a [`KernelData`].
#[derive(Debug, Clone, Copy)]
pub struct RingData<'a> {
    /// The ring's distance, km.
    pub distance_km: f64,
    /// The floor under ln T, cd km⁻².
    pub floor: f64,
    /// ln(T + floor) at its nodes, row-major: column c's row r at elevation
    /// (the kernel's row r) + `edges[c]`.
    pub values: &'a [f64],
    /// Where each column's rows start above the horizon (the ring's horizon edge), rad.
    pub edges: &'a [f64],
}

/// A field build's last round: its resolutions, its band's window and its check; kept in the
/// cache ([`cache::field_record`]) so that the next build of the same field is that round
/// alone and gives the same field.
#[derive(Debug, Clone, Copy)]
struct FinishedRound {
    resolution: Resolution,
    row_factor: usize,
    /// The band's window the round was checked with.
    window_width: Option<f64>,
    /// Whether its window missed and was dropped for the band town by town.
    window_dropped: bool,
    check: FieldCheck,
}

impl FinishedRound {
    fn encode(&self) -> Vec<f64> {
        let r = &self.resolution;
        let c = &self.check;
        vec![
            r.ring_step,
            r.grid_step,
            r.azimuth_factor as f64,
            r.height_step_km,
            self.row_factor as f64,
            self.window_width.unwrap_or(f64::NAN),
            f64::from(u8::from(self.window_dropped)),
            c.kernel,
            c.aggregation,
            c.band_noise,
            c.faint_band,
            c.window,
        ]
    }

    /// The round `encode` wrote, if `values` are one (anything else: None, and the build runs).
    fn decode(values: &[f64]) -> Option<FinishedRound> {
        let &[
            ring_step,
            grid_step,
            azimuth_factor,
            height_step_km,
            row_factor,
            window_width,
            window_dropped,
            kernel,
            aggregation,
            band_noise,
            faint_band,
            window,
        ] = values
        else {
            return None;
        };
        let count = |v: f64| ((1.0..=1e6).contains(&v) && v.fract() == 0.0).then_some(v as usize);
        let step = |v: f64| (v > 0.0 && v.is_finite()).then_some(v);
        Some(FinishedRound {
            resolution: Resolution {
                ring_step: step(ring_step)?,
                grid_step: step(grid_step)?,
                azimuth_factor: count(azimuth_factor)?,
                height_step_km: step(height_step_km)?,
            },
            row_factor: count(row_factor)?,
            window_width: step(window_width),
            window_dropped: window_dropped == 1.0,
            check: FieldCheck {
                kernel,
                aggregation,
                band_noise,
                faint_band,
                window,
            },
        })
    }
}

/// The worst errors a field's check found (relative to its sky).
#[derive(Debug, Clone, Copy, Default)]
struct FieldCheck {
    kernel: f64,
    aggregation: f64,
    /// In the horizon band, the towns' kernel error beyond their spread bounds (relative to the
    /// sky, estimated as the kernel's: the light-weighted mean over the drawn towns).
    band_noise: f64,
    /// In the horizon band where the sky is below [`FIELD_FLOOR_CD_KM2`], the towns' summed error
    /// from the interpolated kernel relative to the floor.
    faint_band: f64,
    /// In the horizon band, the kernel's error for the towns beyond the band's window, relative to
    /// the sky (estimated as the kernel's, from towns drawn by their light beyond the window).
    window: f64,
}

/// The resolution of the kernel the render plan probes with: coarser than a render's (its values
/// decide shares of the tolerance, not pixels), about 1e6 integrand evaluations for a group.
const PROBE_RESOLUTION: Resolution = Resolution {
    ring_step: 0.25,
    grid_step: 0.45,
    azimuth_factor: 1,
    height_step_km: 0.2,
};

/// Each city's line (or disk) integral at each probe, cd km⁻² (`[probe][city]`): for groups of at
/// least [`AGGREGATE_MIN_CITIES`] point cities that share a kernel, from one coarse kernel per
/// group (so that the plan's cost does not grow with the towns' integrals), the others directly.
pub fn probe_values(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
) -> Vec<Vec<f64>> {
    let groups = kernel_groups(cities, |_| true);
    map_probes(cities, &groups, probes, method, |values| values)
}

/// [`probe_sums`] convolves a group's towns where some group has this many; else it looks each
/// town up (the convolutions, about a thousand FFTs of up to 32,768 samples for the hemisphere's
/// probes and three variants, cost about as much as looking up 20,000 towns; measured: 1,000
/// towns planned in 0.23 s convolved against 0.03 s looked up).
const PROBE_CONVOLUTION_MIN_TOWNS: usize = 20_000;

/// The sum over the cities of [`probe_values`] at each probe, cd km⁻², without a value per city
/// and probe: where a group has [`PROBE_CONVOLUTION_MIN_TOWNS`] or more, the groups' towns (see
/// [`probe_values`]) summed as a field's rows are, by one
/// convolution per ring and probe elevation on that elevation's azimuth grid (their lookups,
/// 96 probes × 1,000,000 towns a variant, were most of a million-town plan), the other cities
/// directly.
pub fn probe_sums(cities: &[PreparedCity], probes: &[Direction], method: &Method) -> Vec<f64> {
    let groups = kernel_groups(cities, |_| true);
    if sums_are_lookups(&groups) {
        map_probes(cities, &groups, probes, method, |values| {
            values.iter().sum()
        })
    } else {
        convolved_probe_sums(cities, &groups, probes, method)
    }
}

/// Whether [`probe_sums`] looks each town of `groups` up (no group has
/// [`PROBE_CONVOLUTION_MIN_TOWNS`]) rather than convolving them.
fn sums_are_lookups(groups: &[Vec<usize>]) -> bool {
    groups.iter().all(|g| g.len() < PROBE_CONVOLUTION_MIN_TOWNS)
}

/// [`probe_values`] and [`probe_sums`] together: where the sums would look each town up anyway,
/// they are the values' sums (each city's integral at each probe computed once, not twice; the
/// plan's full probe of a scene with a disk around the observer is the most of its cost).
pub fn probe_values_and_sums(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let groups = kernel_groups(cities, |_| true);
    let values = map_probes(cities, &groups, probes, method, |values| values);
    let sums = if sums_are_lookups(&groups) {
        values.iter().map(|v| v.iter().sum()).collect()
    } else {
        convolved_probe_sums(cities, &groups, probes, method)
    };
    (values, sums)
}

/// [`probe_sums`] with the towns of `groups` (see [`kernel_groups`]) convolved, whatever their
/// number.
pub fn convolved_probe_sums(
    cities: &[PreparedCity],
    groups: &[Vec<usize>],
    probes: &[Direction],
    method: &Method,
) -> Vec<f64> {
    let mut in_kernel = vec![false; cities.len()];
    groups.iter().flatten().for_each(|&i| in_kernel[i] = true);
    let disks = disk_probe_values(cities, probes, method);
    let mut sums: Vec<f64> = (probes.par_iter().enumerate())
        .map(|(p, &dir)| {
            (cities.iter().zip(&in_kernel).zip(&disks))
                .filter(|((_, k), _)| !**k)
                .map(|((c, _), disk)| direct_probe_value(c, disk, p, dir, method))
                .sum()
        })
        .collect();
    // The probes above the horizon by elevation: one row a group's ring and elevation.
    let by_elevation = probes_by_angle(probes, |dir| {
        dir.is_above_horizon().then_some(FRAC_PI_2 - dir.zenith_rad)
    });
    let evaluations = AtomicU64::new(0);
    for group in groups {
        let (kernel, sources) = probe_kernel(cities, group, method, &evaluations);
        let per_ring = ring_sources(&kernel, &sources);
        let rows: Vec<(Vec<f64>, &Vec<usize>)> = (by_elevation.par_iter())
            .map(|&(elevation, ref at)| {
                let rows = kernel.rows_for_many(elevation);
                let row_ln = |ring: usize, column: usize| kernel.ring_ln(ring, column, &rows);
                let n = TownField::azimuth_samples(elevation, 1);
                (convolve_rings(&kernel, &per_ring, row_ln, n, None), at)
            })
            .collect();
        for (row, at) in rows {
            for &p in at {
                sums[p] += periodic(&row, probes[p].azimuth_rad).max(0.0);
            }
        }
    }
    sums
}

/// The light of a scene's grouped towns (see [`kernel_groups`]) along the lowest row of a view,
/// from each group's probe kernel by one convolution per ring. A point town's own light peaks
/// there, towards its azimuth, within a degree or less for a far town: between the plan's probes
/// of a scene of many towns, which are 30° apart. The plan bounds the light of the towns it culls
/// on it as well as on its probes.
pub struct LowestRow {
    elevation: f64,
    groups: Vec<RowGroup>,
    /// Every grouped town's light along the row, cd km⁻², at least the comparisons' floor. The
    /// other cities are left out: a share of it is at least that share of the whole sky.
    totals: Vec<f64>,
}

/// A group's probe kernel, its members (scene indices) and their sources (output scale, azimuth,
/// distance).
type RowGroup = (Kernel, Vec<usize>, Vec<(f64, f64, f64)>);

impl LowestRow {
    /// The row at `elevation` (radians) of the towns among `cities`.
    pub fn new(cities: &[PreparedCity], elevation: f64, method: &Method) -> LowestRow {
        let evaluations = AtomicU64::new(0);
        let groups: Vec<_> = (kernel_groups(cities, |_| true).into_iter())
            .map(|group| {
                let (kernel, sources) = probe_kernel(cities, &group, method, &evaluations);
                (kernel, group, sources)
            })
            .collect();
        let mut row = LowestRow {
            elevation,
            groups,
            totals: Vec::new(),
        };
        row.totals = (row.light_of(|_| true).into_iter())
            .map(|t| t.max(FIELD_FLOOR_CD_KM2))
            .collect();
        row
    }

    /// Along the row, the light of the grouped towns for which `include` (of a scene index) holds,
    /// cd km⁻².
    fn light_of(&self, include: impl Fn(usize) -> bool + Sync) -> Vec<f64> {
        let n = TownField::azimuth_samples(self.elevation, 1);
        let per_group: Vec<Vec<f64>> = (self.groups.par_iter())
            .map(|(kernel, members, sources)| {
                let chosen: Vec<(f64, f64, f64)> = (members.iter().zip(sources))
                    .filter(|(i, _)| include(**i))
                    .map(|(_, &s)| s)
                    .collect();
                let rows = kernel.rows_for_many(self.elevation);
                let row_ln = |ring: usize, column: usize| kernel.ring_ln(ring, column, &rows);
                convolve_rings(kernel, &ring_sources(kernel, &chosen), row_ln, n, None)
            })
            .collect();
        (0..n)
            .map(|m| per_group.iter().map(|row| row[m]).sum::<f64>().max(0.0))
            .collect()
    }

    /// Each of the `count` cities' own light at its own azimuth on the row, as a share of the
    /// row's there; 0 for a city in no group (the probes alone bound it).
    pub fn own_shares(&self, count: usize) -> Vec<f64> {
        let mut shares = vec![0.0; count];
        for (kernel, members, sources) in &self.groups {
            let rows = kernel.rows_for_many(self.elevation);
            let column = kernel.column_stencil(0.0);
            for (&i, &(scale, azimuth, distance)) in members.iter().zip(sources) {
                let own = scale * kernel.value_on(&rows, &column, &kernel.ring_weights(distance));
                let total = periodic(&self.totals, azimuth);
                shares[i] = (own.max(0.0) / total.max(own).max(FIELD_FLOOR_CD_KM2)).min(1.0);
            }
        }
        shares
    }

    /// The largest share of the row, anywhere along it, of the grouped towns for which `culled`
    /// (of a scene index) holds.
    pub fn share_of(&self, culled: impl Fn(usize) -> bool + Sync) -> f64 {
        (self.light_of(culled).iter().zip(&self.totals))
            .map(|(c, t)| c / t)
            .fold(0.0, f64::max)
    }
}

/// The coarse probe kernel of a group of towns (scene indices into `cities`) and their sources
/// (output scale, azimuth, distance).
fn probe_kernel(
    cities: &[PreparedCity],
    group: &[usize],
    method: &Method,
    evaluations: &AtomicU64,
) -> (Kernel, Vec<(f64, f64, f64)>) {
    let sources: Vec<(f64, f64, f64)> = (group.iter())
        .map(|&i| {
            let c = &cities[i];
            let scale = unit_emission(c).map_or(0.0, |(s, _)| s);
            (scale, c.azimuth_rad, c.distance_km.max(1e-3))
        })
        .collect();
    let range = (sources.iter()).fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
        (lo.min(s.2), hi.max(s.2))
    });
    let template = unit_city(&cities[group[0]]);
    let (kernel, _) = Kernel::build(&template, range, &PROBE_RESOLUTION, method, evaluations);
    (kernel, sources)
}

/// `reduce` of each probe's [`probe_values`] row, in the probes' order, each row made and reduced
/// on its own; `groups` are the cities' [`kernel_groups`].
fn map_probes<T: Send>(
    cities: &[PreparedCity],
    groups: &[Vec<usize>],
    probes: &[Direction],
    method: &Method,
    reduce: impl Fn(Vec<f64>) -> T + Sync,
) -> Vec<T> {
    let mut in_kernel = vec![false; cities.len()];
    let evaluations = AtomicU64::new(0);
    // Each group's kernel and its towns: (scene index, output scale, azimuth, rings).
    type Town = (usize, f64, f64, [(usize, f64); 4]);
    let kernels: Vec<(Vec<Town>, Kernel)> = (groups.iter())
        .map(|g| {
            g.iter().for_each(|&i| in_kernel[i] = true);
            let (kernel, sources) = probe_kernel(cities, g, method, &evaluations);
            // A town's rings depend on its distance only: found once, not once a probe.
            let towns = (g.iter().zip(&sources))
                .map(|(&i, &(scale, azimuth, distance))| {
                    (i, scale, azimuth, kernel.ring_weights(distance))
                })
                .collect();
            (towns, kernel)
        })
        .collect();
    // Probes of one azimuth share each town's column stencil (the hemisphere's 96 probes have 12
    // azimuths): made once an azimuth, not once a probe.
    let azimuths: Vec<Vec<usize>> = (probes_by_angle(probes, |dir| Some(dir.azimuth_rad)))
        .into_iter()
        .map(|(_, at)| at)
        .collect();
    let disks = &disk_probe_values(cities, probes, method);
    let (kernels, in_kernel, reduce) = (&kernels, &in_kernel, &reduce);
    let mut reduced: Vec<(usize, T)> = azimuths
        .par_iter()
        .flat_map(|group| {
            let azimuth = probes[group[0]].azimuth_rad;
            let columns: Vec<Vec<([usize; 4], [f64; 4])>> = (kernels.iter())
                .map(|(towns, kernel)| {
                    (towns.iter())
                        .map(|town| kernel.column_stencil(azimuth - town.2))
                        .collect()
                })
                .collect();
            let columns = &columns;
            group
                .par_iter()
                .map(move |&p| {
                    let dir = probes[p];
                    let mut values: Vec<f64> = (cities.iter().zip(in_kernel).zip(disks))
                        .map(|((c, &k), disk)| {
                            if k {
                                0.0
                            } else {
                                direct_probe_value(c, disk, p, dir, method)
                            }
                        })
                        .collect();
                    if dir.is_above_horizon() {
                        let elevation = FRAC_PI_2 - dir.zenith_rad;
                        for ((towns, kernel), columns) in kernels.iter().zip(columns) {
                            // One elevation a probe: its rows are every town's.
                            let rows = kernel.rows_for_many(elevation);
                            for (&(i, scale, _, rings), column) in towns.iter().zip(columns) {
                                values[i] = scale * kernel.value_on(&rows, column, &rings);
                            }
                        }
                    }
                    (p, reduce(values))
                })
                .collect::<Vec<_>>()
        })
        .collect();
    reduced.sort_by_key(|r| r.0);
    reduced.into_iter().map(|r| r.1).collect()
}

/// Each disk city's integral at every probe ([`crate::fast::kernel::disk_probe_values`]: from one element
/// kernel per zenith angle), `None` for a point city.
fn disk_probe_values(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
) -> Vec<Option<Vec<f64>>> {
    (cities.iter())
        .map(|c| {
            (c.disk_radius_km.is_some())
                .then(|| crate::fast::kernel::disk_probe_values(c, probes, method))
        })
        .collect()
}

/// A city's integral at probe `p` (direction `dir`) where no shared kernel holds it: a disk's from
/// its [`disk_probe_values`], a point's directly.
fn direct_probe_value(
    city: &PreparedCity,
    disk: &Option<Vec<f64>>,
    p: usize,
    dir: Direction,
    method: &Method,
) -> f64 {
    match disk {
        Some(values) => values[p],
        None => city.integral(dir, method).value.max(0.0),
    }
}

/// A periodic row of samples (over 2π) interpolated at `phi` by Catmull-Rom.
fn periodic(samples: &[f64], phi: f64) -> f64 {
    let n = samples.len();
    let p = phi.rem_euclid(TAU) / TAU * n as f64;
    let i = p.floor();
    let w = catmull_rom(p - i);
    let i = i as isize;
    (0..4)
        .map(|a| w[a] * samples[(i - 1 + a as isize).rem_euclid(n as isize) as usize])
        .sum()
}

/// S at `azimuth` from rows of ln(S + `floor`) index-aligned with a kernel's, on the kernel's row
/// `stencil` of an elevation, cd km⁻².
fn rows_value(rows: &[FieldRow], stencil: &RowStencil, azimuth: f64, floor: f64) -> f64 {
    let ln: f64 = (0..4)
        .map(|a| stencil.weights[a] * periodic(&rows[stencil.rows[a]].samples, azimuth))
        .sum();
    (ln.exp() - floor).max(0.0)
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

/// The share of a town at relative azimuth β that a band window of `width` sums one by one: 1
/// within half the width, 0 beyond it, a smootherstep between (so that the rows' share, one less
/// this, is smooth on their azimuth grid).
fn window_weight(beta: f64, width: f64) -> f64 {
    let x = (2.0 * wrap_angle(beta).abs() / width - 1.0).clamp(0.0, 1.0);
    1.0 - x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}

/// A per-town horizon band split in azimuth (see [`BAND_WINDOW_RAD`]): the towns near a pixel's
/// azimuth one by one, the others from rows.
struct BandWindow {
    /// Towns within this relative azimuth of a pixel are summed one by one.
    width_rad: f64,
    /// The members (indices into the field's sources) by azimuth in [0, 2π), and those azimuths.
    order: Vec<usize>,
    azimuths: Vec<f64>,
    /// ln(S + the field's floor) of the towns' light weighted by 1 − [`window_weight`], on the
    /// kernel's rows from 0 (a ghost below the horizon) to the top of the band's stencil.
    rows: Vec<FieldRow>,
    /// The error of the towns beyond the window relative to the sky: twice the worst the field's
    /// check estimated (the kernel's for those towns), the band's bound for the towns it does
    /// not sum one by one. Why relative to the sky and not to their light: near the horizon every
    /// town within a few km is off by a few 1e-3 in the kernel, whatever its azimuth, but beyond
    /// the window they are a small part of the light (a tenth to a quarter on 100,000 random
    /// towns at 4°).
    error: f64,
}

impl BandWindow {
    fn build(field: &TownField, width_rad: f64, factor: usize) -> BandWindow {
        let kernel = &field.kernel;
        let mut order: Vec<usize> = (0..field.sources.len()).collect();
        let azimuth = |c: usize| field.sources[c].1.rem_euclid(TAU);
        order.sort_by(|&a, &b| azimuth(a).total_cmp(&azimuth(b)));
        let azimuths = order.iter().map(|&c| azimuth(c)).collect();
        let per_ring = field.ring_sources();
        let top = kernel.row_stencil(HORIZON_BAND_RAD).rows[3];
        let n = ((BAND_WINDOW_SAMPLES_PER_WIDTH * TAU / width_rad).ceil() as usize)
            .next_power_of_two()
            .saturating_mul(factor)
            .clamp(MIN_AZIMUTH_SAMPLES, MAX_AZIMUTH_SAMPLES);
        let ln = |s: Vec<f64>| FieldRow {
            samples: s.iter().map(|&v| (v.max(0.0) + field.floor).ln()).collect(),
        };
        let mut rows: Vec<FieldRow> = (1..=top)
            .into_par_iter()
            .map(|row| {
                ln(TownField::row_sum(
                    kernel,
                    &per_ring,
                    &kernel.exact_row(row),
                    n,
                    Some(width_rad),
                ))
            })
            .collect();
        // The ghost row below the horizon, extrapolated linearly (same samples as row 1).
        let ghost = (rows[0].samples.iter().zip(&rows[1].samples))
            .map(|(a, b)| 2.0 * a - b)
            .collect();
        rows.insert(0, FieldRow { samples: ghost });
        BandWindow {
            width_rad,
            order,
            azimuths,
            rows,
            error: 1.0,
        }
    }

    /// The members within the window of a pixel at `azimuth`.
    fn members_near(&self, azimuth: f64) -> impl Iterator<Item = usize> + '_ {
        let start = (azimuth - self.width_rad).rem_euclid(TAU);
        let end = start + 2.0 * self.width_rad;
        let index = |a: f64| self.azimuths.partition_point(|&x| x < a);
        let first = index(start)..index(end.min(TAU));
        let wrapped = 0..if end > TAU {
            index(end - TAU).min(first.start)
        } else {
            0
        };
        (first.chain(wrapped)).map(|i| self.order[i])
    }

    /// The towns' light beyond the window at an elevation's row stencil and `azimuth`, cd km⁻².
    fn value(&self, rows: &RowStencil, azimuth: f64, floor: f64) -> f64 {
        rows_value(&self.rows, rows, azimuth, floor)
    }
}

/// The direction of a kernel node at elevation `elevation` (past π/2 for the ghost row above the
/// zenith, which is the other side of the sky) and relative azimuth `beta`.
fn kernel_direction(elevation: f64, beta: f64) -> Direction {
    if elevation > FRAC_PI_2 {
        Direction {
            zenith_rad: (elevation - FRAC_PI_2).min(FRAC_PI_2),
            azimuth_rad: beta + PI,
        }
    } else {
        Direction {
            zenith_rad: (FRAC_PI_2 - elevation).max(0.0),
            azimuth_rad: beta,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_finished_round_round_trips_and_a_damaged_record_is_refused() {
        let round = FinishedRound {
            resolution: Resolution {
                azimuth_factor: 4,
                ..Resolution::for_tolerance(0.003)
            },
            row_factor: 2,
            window_width: Some(BAND_WINDOW_RAD),
            window_dropped: true,
            check: FieldCheck {
                kernel: 1.5e-3,
                aggregation: 2.5e-4,
                band_noise: 3e-4,
                faint_band: 0.0,
                window: 7e-4,
            },
        };
        let again = FinishedRound::decode(&round.encode()).expect("a whole record");
        assert_eq!(format!("{again:?}"), format!("{round:?}"));
        let no_window = FinishedRound {
            window_width: None,
            ..round
        };
        let decoded = FinishedRound::decode(&no_window.encode()).expect("a whole record");
        assert_eq!(decoded.window_width, None);

        let mut record = round.encode();
        assert!(FinishedRound::decode(&record[..record.len() - 1]).is_none());
        record[2] = 2.5; // an azimuth factor that no build wrote
        assert!(FinishedRound::decode(&record).is_none());
        record[2] = 4.0;
        record[0] = f64::NAN; // a ring step
        assert!(FinishedRound::decode(&record).is_none());
    }
}
