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
//!
//! The files, lowest first (each uses only those above it):
//! - `tuning`: the tuning constants and first resolutions (what was measured for each:
//!   docs/many-sources.md, "Tuning constants");
//! - `kinds`: which towns share a kernel (the grouping keys) and their unit emission;
//! - `kernel`: the response kernel, its rings and its stencils;
//! - `heights`: the height axis of a field over heights, a kernel a node;
//! - `convolve`: a field's rows, the towns convolved with a kernel row, and their reading;
//! - `band`: the horizon band's window in azimuth;
//! - `lookup`: [`TownField`] and its lookups;
//! - `check`: a field's self-check;
//! - `build`: a field's build and refinement, and the record of its last round;
//! - `fields`: a scene's fields of a kind (the splits by distance, the fields over heights);
//! - `probes`: the plan's probes from shared kernels;
//! - `gpu`: the field as plain data for the GPU.

mod band;
mod build;
mod check;
mod convolve;
mod fields;
mod gpu;
mod heights;
mod kernel;
mod kinds;
mod lookup;
mod probes;
mod tuning;

pub use fields::{height_fields, town_fields};
pub use gpu::{KernelData, RingData, TownFieldData};
pub use kinds::{height_kind_key, kernel_groups, kernel_key};
pub use lookup::{BandRule, TownField};
pub use probes::{
    LowestRow, convolved_probe_sums, probe_sums, probe_values, probe_values_and_sums,
};
pub use tuning::{AGGREGATE_MIN_CITIES, HORIZON_BAND_RAD};
