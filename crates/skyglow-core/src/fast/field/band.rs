//! The band window: in the horizon band of a large per-town field, the towns near a pixel's
//! azimuth summed one by one and the others from rows.

use super::convolve::{FieldRow, ring_sources, row_sum, rows_value};
use super::kernel::{Kernel, RowStencil};
use super::tuning::{
    BAND_WINDOW_SAMPLES_PER_WIDTH, HORIZON_BAND_RAD, MAX_AZIMUTH_SAMPLES, MIN_AZIMUTH_SAMPLES,
};
use rayon::prelude::*;
use std::f64::consts::TAU;

/// A per-town horizon band split in azimuth (see
/// [`BAND_WINDOW_RAD`](super::tuning::BAND_WINDOW_RAD)): the towns near a pixel's
/// azimuth one by one, the others from rows.
pub(super) struct BandWindow {
    /// Towns within this relative azimuth of a pixel are summed one by one.
    pub(super) width_rad: f64,
    /// The members (indices into the field's sources) by azimuth in [0, 2π), and those azimuths.
    order: Vec<usize>,
    azimuths: Vec<f64>,
    /// ln(S + the field's floor) of the towns' light weighted by 1 −
    /// [`window_weight`](super::convolve::window_weight), on the kernel's rows from 0 (a ghost
    /// below the horizon) to the top of the band's stencil.
    rows: Vec<FieldRow>,
    /// The error of the towns beyond the window relative to the sky: twice the worst the field's
    /// check estimated (the kernel's for those towns), the band's bound for the towns it does
    /// not sum one by one. Why relative to the sky and not to their light: near the horizon every
    /// town within a few km is off by a few 1e-3 in the kernel, whatever its azimuth, but beyond
    /// the window they are a small part of the light (a tenth to a quarter on 100,000 random
    /// towns at 4°).
    pub(super) error: f64,
}

impl BandWindow {
    /// The window of `width_rad` of a field's towns, `sources` (output scale, azimuth, distance),
    /// on its `kernel`: its rows of ln(S + `floor`) at `factor` times their azimuth samples.
    pub(super) fn build(
        kernel: &Kernel,
        sources: &[(f64, f64, f64)],
        floor: f64,
        width_rad: f64,
        factor: usize,
    ) -> BandWindow {
        let mut order: Vec<usize> = (0..sources.len()).collect();
        let azimuth = |c: usize| sources[c].1.rem_euclid(TAU);
        order.sort_by(|&a, &b| azimuth(a).total_cmp(&azimuth(b)));
        let azimuths = order.iter().map(|&c| azimuth(c)).collect();
        let per_ring = ring_sources(kernel, sources);
        let top = kernel.row_stencil(HORIZON_BAND_RAD).rows[3];
        let n = ((BAND_WINDOW_SAMPLES_PER_WIDTH * TAU / width_rad).ceil() as usize)
            .next_power_of_two()
            .saturating_mul(factor)
            .clamp(MIN_AZIMUTH_SAMPLES, MAX_AZIMUTH_SAMPLES);
        let ln = |s: Vec<f64>| FieldRow {
            samples: s.iter().map(|&v| (v.max(0.0) + floor).ln()).collect(),
        };
        let mut rows: Vec<FieldRow> = (1..=top)
            .into_par_iter()
            .map(|row| {
                ln(row_sum(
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
    pub(super) fn members_near(&self, azimuth: f64) -> impl Iterator<Item = usize> + '_ {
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
    pub(super) fn value(&self, rows: &RowStencil, azimuth: f64, floor: f64) -> f64 {
        rows_value(&self.rows, rows, azimuth, floor)
    }
}
