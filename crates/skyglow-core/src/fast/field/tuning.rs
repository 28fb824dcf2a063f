//! The town fields' tuning constants and first resolutions. Each says what it sets and, in one
//! line, why; what was measured for it is in docs/many-sources.md, "Tuning constants" (one entry
//! a constant).

/// Point cities of one kind are aggregated into a field from this many on; fewer are tabulated
/// one by one.
/// Why: a field's kernel costs millions of evaluations once, a town's table about 7e4 each.
/// (docs/many-sources.md, "Tuning constants")
pub const AGGREGATE_MIN_CITIES: usize = 20;

/// Values below this fraction of the largest open-sky value are floored.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const FLOOR_OF_PEAK: f64 = 1e-7;

/// A check is passed when its error is within this fraction of its share of the tolerance.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const REFINE_ABOVE: f64 = 0.7;

/// Refinements of a field's kernel allowed whatever its cost ...
/// (docs/many-sources.md, "Tuning constants")
pub(super) const MAX_REFINEMENTS: u32 = 2;
/// ... and more while the next kernel's line integrals are at most this share of what its towns'
/// own tables would cost (each refinement multiplies them by about 2.2, or 2.9 over heights).
/// Why: a field that misses gives every town a table.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const KERNEL_SHARE_OF_TABLES: f64 = 0.25;
/// ... or this share while the field misses its tolerance.
/// Why: else every town gets a table; a field that keeps its tolerance stays at a quarter.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const MISSING_KERNEL_SHARE_OF_TABLES: f64 = 0.5;
/// A city's table, in kernel line integrals.
/// Why: a table is about 1.5e5 evaluations, a line integral of the kernel about 80.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const TABLE_LINE_INTEGRALS: f64 = 1_800.0;
/// Most rounds of checks of a field.
/// Why: the aggregation's and the band window's refinements cost no kernel, so they go on past
/// [`MAX_REFINEMENTS`]. (docs/many-sources.md, "Tuning constants")
pub(super) const MAX_CHECK_ROUNDS: u32 = 8;

/// The azimuth step of a field row, as a fraction of its elevation, with the elevation taken at
/// least [`PEAK_FLOOR_RAD`].
/// Why: a town's peak at an elevation is about as wide as the elevation.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const AZIMUTH_STEP_OF_ELEVATION: f64 = 0.125;
/// Below this elevation a row's azimuth step no longer shrinks.
/// Why: there a town's peak is as narrow as its own direction's depression, which no grid follows.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const PEAK_FLOOR_RAD: f64 = 0.000_872_664_6; // 0.05°
/// Azimuth samples of a row, at least (a power of two, for the FFT).
/// (docs/many-sources.md, "Tuning constants")
pub(super) const MIN_AZIMUTH_SAMPLES: usize = 256;
/// Azimuth samples of a row, at most (a power of two, for the FFT).
/// (docs/many-sources.md, "Tuning constants")
pub(super) const MAX_AZIMUTH_SAMPLES: usize = 1 << 16;
/// The most rows a field has to one of its kernel's.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const MAX_ROW_FACTOR: usize = 8;

/// Below this elevation a field's rows are not used: each town is taken from the interpolated
/// kernel with an error bound, and the brightest are evaluated directly.
/// Why: there the kernel misses by several % for the nearest towns, whose sky changes a lot in a
/// cell. (docs/many-sources.md, "Tuning constants")
pub const HORIZON_BAND_RAD: f64 = 0.003_490_658_5; // 0.2°

/// The kernel's elevation warp is linear below this: its rows are about 0.006° apart at the
/// horizon.
/// Why: the nearest towns' light changes by a factor of a few between the first rows at 0.1°.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const KERNEL_HORIZON_FINE_RAD: f64 = 0.000_349_065_85; // 0.02°

/// In the horizon band a town's error bound is this factor times its kernel spread (see
/// [`Kernel::value_and_spread`](super::kernel::Kernel::value_and_spread)), plus the field's band
/// noise times its light (see [`FieldCheck::band_noise`](super::check::FieldCheck::band_noise)).
/// Why: a town's error stayed under 3 spreads but for the kernel's noise, which the check measures.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_SPREAD_FACTOR: f64 = 3.0;
/// The horizon band's share of the tolerance.
/// Why: the kernel's half of the field's, the band having no aggregation error (its towns are
/// summed one by one). (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_SHARE: f64 = 0.5;

/// In the horizon band of a [`BandRule::PerTown`](super::BandRule::PerTown) field of at least
/// [`BAND_WINDOW_MIN_TOWNS`], only the towns within this relative azimuth of a pixel are summed
/// one by one (with a weight falling smoothly from 1 at half of it to 0 at it,
/// [`window_weight`](super::convolve::window_weight)); the light of the rest comes from the
/// field's band rows. Doubled while the rows' share of the band's error misses (see
/// [`BAND_WINDOW_SHARE`]).
/// Why: a near town's light changes by a factor of a few in a kernel cell only near its direction.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_WINDOW_RAD: f64 = 0.069_813_17; // 4°
/// Fields with fewer towns sum the whole band town by town.
/// Why: the window's rows and checks would cost more than the lookups they save.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_WINDOW_MIN_TOWNS: usize = 1_000;
/// The band rows' estimated error (relative to the sky) may take at most this share of the band's
/// allowance; else the window widens.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_WINDOW_SHARE: f64 = 0.75;
/// Azimuth samples of a band row per window width.
/// Why: the rows hold towns beyond half the window, whose light changes on their azimuth's scale.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_WINDOW_SAMPLES_PER_WIDTH: f64 = 16.0;

/// A group's towns from this distance on make a field of their own whose horizon band comes from
/// its rows ([`BandRule::Rows`](super::BandRule::Rows)); the nearer ones keep
/// [`BandRule::PerTown`](super::BandRule::PerTown). The split moves out (doubling) while the far
/// field misses its tolerance.
/// Why: near the horizon a town's light changes on the scale of d / 2R, which rows follow far out.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_ROWS_FROM_KM: f64 = 10.0;
/// A group is split only where at least this many towns are beyond the split (and no fewer than
/// before it).
/// Why: the split saves a lookup per far town and band pixel and costs a second field's checks.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const BAND_ROWS_MIN_TOWNS: usize = 2_000;
/// A per-town field that misses its tolerance is built again without its towns nearer than
/// this (km), then twice this, up to [`NEAREST_LEFT_OUT_UP_TO_KM`]; those towns get tables.
/// Why: the kernel's nearest rings are the hardest, and one such town fails the field of the rest.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const NEAREST_LEFT_OUT_FROM_KM: f64 = 0.25;
/// The farthest cut of [`NEAREST_LEFT_OUT_FROM_KM`], km.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const NEAREST_LEFT_OUT_UP_TO_KM: f64 = 2.0;
/// Members drawn at each check point to estimate the kernel's error there.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const KERNEL_SAMPLES: usize = 16;
/// Each refinement divides the kernel's steps by this.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const REFINE_FACTOR: f64 = 1.3;
/// A field's sky is held to a relative error where it is brighter than this, and to an absolute
/// error of the tolerance times this where it is darker, cd km⁻²: the comparisons' floor
/// ([`skyglow_model::units::ERROR_FLOOR_CD_M2`], 1/1000 of the darkest natural sky).
/// Why: seen away from a lone cluster, low, its light through the Earth's shadow is out of reach.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const FIELD_FLOOR_CD_KM2: f64 =
    skyglow_model::units::ERROR_FLOOR_CD_M2 / skyglow_model::units::CD_M2_PER_CD_KM2;

/// Points the field checks (fewer for very large fields).
/// Why: each costs a lookup per city and ring.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const FIELD_CHECKS: usize = 240;

/// Towns of one kind but for their ground's altitude (every real site) share a field whose kernel
/// has the observer's height above their ground as a fourth axis
/// ([`HeightAxis`](super::heights::HeightAxis)), from this distance on, its horizon band from its
/// rows. The split moves out (doubling, up to [`HEIGHT_AXIS_UP_TO_KM`]) while the field misses.
/// Why: as for [`BAND_ROWS_FROM_KM`], whose band by rows follows only the farther towns.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const HEIGHT_AXIS_FROM_KM: f64 = BAND_ROWS_FROM_KM;
/// The farthest split of [`HEIGHT_AXIS_FROM_KM`], km.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const HEIGHT_AXIS_UP_TO_KM: f64 = 80.0;
/// ... and where the observer is at least this far above their ground, km.
/// Why: near the observer's height and above it a near town's peak moves with its height.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const HEIGHT_AXIS_MIN_KM: f64 = 0.25;

/// The grid resolution for a tolerance.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Resolution {
    /// Step of the rings in ln d.
    pub(super) ring_step: f64,
    /// Step of the kernel grid in warped elevation and azimuth.
    pub(super) grid_step: f64,
    /// Multiplies every row's azimuth samples (a power of two).
    pub(super) azimuth_factor: usize,
    /// Step of the nodes of a [`HeightAxis`](super::heights::HeightAxis), km.
    pub(super) height_step_km: f64,
}

impl Resolution {
    /// The first resolution of a field at `tolerance`: steps at 1 % scaled by (tolerance / 1 %)^¼.
    /// Why: the checks refine from there; the kernel's error falls like the square of the ring
    /// step. (docs/many-sources.md, "Tuning constants")
    pub(super) fn for_tolerance(tolerance: f64) -> Self {
        let scale = (tolerance / 0.01).powf(0.25);
        Resolution {
            ring_step: (0.1 * scale).clamp(0.03, 0.4),
            grid_step: (0.3 * scale).clamp(0.04, 0.7),
            azimuth_factor: 1,
            height_step_km: (0.15 * scale).clamp(0.02, 0.3),
        }
    }

    /// The first resolution of a field over heights ([`HeightAxis`](super::heights::HeightAxis)):
    /// its rings and grid start 1.5 times coarser (refined by its checks as any field's).
    /// Why: its towns are from [`HEIGHT_AXIS_FROM_KM`] on, where the kernel is smoother, and each
    /// node of height costs a kernel. (docs/many-sources.md, "Tuning constants")
    pub(super) fn over_heights(tolerance: f64) -> Self {
        let plain = Self::for_tolerance(tolerance);
        Resolution {
            ring_step: plain.ring_step * 1.5,
            grid_step: plain.grid_step * 1.5,
            ..plain
        }
    }
}

/// The resolution of the kernel the render plan probes with, coarser than a render's.
/// Why: its values decide shares of the tolerance, not pixels.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const PROBE_RESOLUTION: Resolution = Resolution {
    ring_step: 0.25,
    grid_step: 0.45,
    azimuth_factor: 1,
    height_step_km: 0.2,
};

/// [`probe_sums`](super::probe_sums) convolves a group's towns where some group has this many;
/// else it looks each town up.
/// Why: the convolutions (about a thousand FFTs) cost about as much as looking up 20,000 towns.
/// (docs/many-sources.md, "Tuning constants")
pub(super) const PROBE_CONVOLUTION_MIN_TOWNS: usize = 20_000;
