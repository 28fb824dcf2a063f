//! The reference method: adaptive Gauss–Kronrod (G10/K21) over u with breakpoints where the
//! integrand is not smooth, extended panel by panel until a proven bound on the remaining tail is
//! negligible. Its error estimate is the sum of the panel estimates and the tail bound.

use crate::integrand::LineFunction;
use crate::quadrature::{AdaptiveIntegrator, Integral, integrate_adaptive};

/// Settings of the reference method.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ReferenceParams {
    /// Target relative error of each line (and disk) integral.
    pub rel_tol: f64,
}

impl Default for ReferenceParams {
    fn default() -> Self {
        ReferenceParams { rel_tol: 1e-8 }
    }
}

/// The most panels one line integral may be split into.
const MAX_PANELS: usize = 4000;
/// The tail is extended until its bound is below this fraction of the tolerance.
const TAIL_SHARE: f64 = 0.01;
/// No line of sight is followed further than this, km (every bound is negligible long before).
const MAX_DISTANCE_KM: f64 = 1.0e6;

/// ∫_{u0}^∞ F(u) du to a relative accuracy `rel_tol`, in cd km⁻².
pub fn line_integral(integrand: &impl LineFunction, rel_tol: f64) -> Integral {
    let line = integrand.line();
    if !line.visible {
        return Integral::default();
    }
    let mut f = |u: f64| integrand.value(u);
    if integrand.end_km().is_finite() {
        // A finite atmosphere: its end is the last breakpoint and there is no tail.
        let points = integrand.breakpoints_with_ladder(integrand.end_km(), 2.0);
        return integrate_adaptive(&points, rel_tol, 0.0, MAX_PANELS, f);
    }
    let last = integrand
        .breakpoints()
        .last()
        .copied()
        .unwrap_or(line.start_km);
    // First finite range: past every breakpoint and beyond the element, where the tail bound works.
    let mut upper = (2.0 * last)
        .max(line.start_km + 1.0)
        .max(2.0 * line.element_distance_km + 1.0);
    let points = integrand.breakpoints_with_ladder(upper, 2.0);
    let mut integrator = AdaptiveIntegrator::new(MAX_PANELS);
    integrator.add_panels(&points, &mut f);
    integrator.refine(rel_tol, 0.0, &mut f);
    let mut tail = integrand.tail_bound(upper);
    while tail > TAIL_SHARE * rel_tol * integrator.value().abs() && upper < MAX_DISTANCE_KM {
        let next = 2.0 * upper;
        integrator.add_panels(&[upper, next], &mut f);
        integrator.refine(rel_tol, 0.0, &mut f);
        upper = next;
        tail = integrand.tail_bound(upper);
    }
    let mut result = integrator.result();
    result.error += tail;
    result
}
