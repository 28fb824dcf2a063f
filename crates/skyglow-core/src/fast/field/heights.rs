//! The height axis: a field's kernel with the observer's height above the towns' ground as a
//! fourth axis, one kernel a node of height.

use super::kernel::{Kernel, Rows, lagrange_cubic};
use super::tuning::Resolution;
use crate::fast::cache::CacheUse;
use crate::sky::PreparedCity;
use skyglow_model::methods::Method;
use std::sync::atomic::AtomicU64;

/// The observer's height above the towns' ground as a fourth axis of a field's kernel: one
/// kernel a node of height (at whole multiples of the step, so that the cache shares them), each
/// town's output split between the four nodes around its height by cubic Lagrange weights, as
/// between rings. Every node's kernel has the same grid and rings (the field's `kernel` is node
/// 0's, for the grid).
pub(super) struct HeightAxis {
    /// The observer's height above node 0's ground, km; nodes are `step_km` apart.
    height0_km: f64,
    step_km: f64,
    pub(super) kernels: Vec<Kernel>,
    /// Each member's observer height, km.
    pub(super) member_heights: Vec<f64>,
}

impl HeightAxis {
    /// The kernels for towns whose observer heights are `heights` (km, each at least two steps),
    /// `template` a unit town of the kind at any height.
    pub(super) fn build(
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
    pub(super) fn node_weights(&self, height_km: f64) -> [(usize, f64); 4] {
        let x = (height_km - self.height0_km) / self.step_km;
        let k = (x.floor() as isize).clamp(1, self.kernels.len() as isize - 3) as usize;
        let l = lagrange_cubic(x - k as f64);
        [0, 1, 2, 3].map(|a| (k - 1 + a, l[a]))
    }

    /// T of member `c` at `distance_km`, (e, β), cd km⁻² per unit of its output.
    pub(super) fn value(&self, c: usize, distance_km: f64, elevation: f64, beta: f64) -> f64 {
        (self.node_weights(self.member_heights[c]).iter())
            .map(|&(k, w)| w * self.kernels[k].value(distance_km, elevation, beta))
            .sum::<f64>()
            .max(0.0)
    }

    /// [`HeightAxis::value`] at the elevation of `rows`, each node's (see [`Kernel::rows_for_many`]).
    pub(super) fn value_at(&self, rows: &[Rows], c: usize, distance_km: f64, beta: f64) -> f64 {
        (self.node_weights(self.member_heights[c]).iter())
            .map(|&(k, w)| w * self.kernels[k].value_at(&rows[k], distance_km, beta))
            .sum::<f64>()
            .max(0.0)
    }
}

/// The unit town `template` with its ground at the observer's height, its coefficients and sphere
/// to 12 digits: the same for every town of its [`height_kind_key`](super::height_kind_key),
/// whichever is the template (they differ in their last bits, coming from different altitudes),
/// so that a field's nodes, and their cache keys, do not change when a town is moved or raised.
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
