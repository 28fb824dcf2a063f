//! The GPU's export: a [`TownField`] as plain data, read-only, for another implementation of its
//! lookups.

use super::lookup::{BandRule, TownField};
use super::tuning::{BAND_SPREAD_FACTOR, FIELD_FLOOR_CD_KM2};
use crate::fast::interp::Warp;
use crate::sky::PreparedCity;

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
