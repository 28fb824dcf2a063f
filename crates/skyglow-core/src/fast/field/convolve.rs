//! A field's rows: the towns of a kernel summed on periodic azimuth rows, ring by ring, as the
//! circular convolution of their bins with the kernel's row (by FFT), and such rows read back.

use super::kernel::{Kernel, RowStencil, Rows};
use super::tuning::{
    AZIMUTH_STEP_OF_ELEVATION, MAX_AZIMUTH_SAMPLES, MIN_AZIMUTH_SAMPLES, PEAK_FLOOR_RAD,
};
use crate::fast::interp::catmull_rom;
use crate::sky::wrap_angle;
use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use std::f64::consts::TAU;

/// One row of the field: ln(S + floor) on a periodic grid of azimuths from north.
pub(super) struct FieldRow {
    pub(super) samples: Vec<f64>,
}

/// Each ring's sources of a field: (output × ring weight, azimuth), ring by ring.
pub(super) type RingSources = Vec<Vec<(f64, f64)>>;

/// Each ring's sources, (output × ring weight, azimuth), of `sources` (output scale, azimuth,
/// distance).
pub(super) fn ring_sources(kernel: &Kernel, sources: &[(f64, f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    let mut per_ring = vec![Vec::new(); kernel.rings.len()];
    for &(scale, azimuth, distance) in sources {
        for (k, w) in kernel.ring_weights(distance) {
            per_ring[k].push((scale * w, azimuth));
        }
    }
    per_ring
}

/// Azimuth samples of the row at `elevation`.
pub(super) fn azimuth_samples(elevation: f64, factor: usize) -> usize {
    let step = AZIMUTH_STEP_OF_ELEVATION * elevation.max(PEAK_FLOOR_RAD);
    ((TAU / step).ceil() as usize)
        .next_power_of_two()
        .saturating_mul(factor)
        .clamp(MIN_AZIMUTH_SAMPLES, MAX_AZIMUTH_SAMPLES)
}

/// One row's S at `n` azimuths: Σ over rings of the circular convolution of the ring's bins
/// with its kernel row, by FFT.
/// With a `window` width, each town's light is weighted by 1 − [`window_weight`] (the band
/// window's rows).
pub(super) fn row_sum(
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

/// S at `n` azimuths of the kernel row whose ln(T + floor) at a ring's column is `row_ln`: Σ over
/// rings of the circular convolution of the ring's bins with that row, by FFT (see
/// [`row_sum`]).
pub(super) fn convolve_rings(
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

/// A periodic row of samples (over 2π) interpolated at `phi` by Catmull-Rom.
pub(super) fn periodic(samples: &[f64], phi: f64) -> f64 {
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
pub(super) fn rows_value(rows: &[FieldRow], stencil: &RowStencil, azimuth: f64, floor: f64) -> f64 {
    let ln: f64 = (0..4)
        .map(|a| stencil.weights[a] * periodic(&rows[stencil.rows[a]].samples, azimuth))
        .sum();
    (ln.exp() - floor).max(0.0)
}

/// The share of a town at relative azimuth β that a band window of `width` sums one by one: 1
/// within half the width, 0 beyond it, a smootherstep between (so that the rows' share, one less
/// this, is smooth on their azimuth grid).
pub(super) fn window_weight(beta: f64, width: f64) -> f64 {
    let x = (2.0 * wrap_angle(beta).abs() / width - 1.0).clamp(0.0, 1.0);
    1.0 - x * x * x * (x * (6.0 * x - 15.0) + 10.0)
}
