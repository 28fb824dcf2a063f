//! The `fast` method. Its line integral substitutes u = u* + s_min sinh w, which turns the 1/s²
//! peak at the closest approach into the gentle 1/cosh w and spreads every distance scale from
//! s_min to the far tail evenly over w; fixed Gauss–Legendre panels in w then need a few dozen
//! evaluations where adaptive sampling in u needs hundreds. Images are built from per-city tables
//! of this integral (see `crate::tables`).

use super::DiskRule;
use crate::integrand::LineFunction;
use crate::quadrature::{GaussLegendre, Integral};

/// Settings of the fast method: one knob, the target relative error.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FastParams {
    /// Target relative error of each pixel against the reference (e.g. 0.01 for 1 %).
    pub tolerance: f64,
}

impl Default for FastParams {
    fn default() -> Self {
        FastParams { tolerance: 0.01 }
    }
}

/// The fixed rule of the direct line integral.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DirectRule {
    /// Gauss–Legendre points per panel in w.
    pub nodes: usize,
    /// Widest panel in w.
    pub max_panel_width: f64,
    /// The tail is dropped once its bound is below this fraction of the integral so far.
    pub tail_fraction: f64,
    /// Each panel of the ladder from the start of the light is this many times the last.
    pub ladder_ratio: f64,
}

impl FastParams {
    /// The direct rule for this tolerance: tighter tolerances get more points per panel.
    pub fn rule(&self) -> DirectRule {
        let t = self.tolerance.clamp(1e-9, 0.5);
        let nodes = if t >= 0.03 {
            4
        } else if t >= 3e-3 {
            6
        } else if t >= 3e-4 {
            8
        } else if t >= 3e-5 {
            12
        } else {
            16
        };
        // Below 3e-5 the panels narrow as well (a verification setting, 20x the evaluations): a
        // line of sight that starts on a city's horizon plane far beyond the closest approach
        // falls by orders of magnitude within one unit of w, and one-unit panels then stall near
        // 1e-5 (measured: 5.6e-5 at width 1, 1.3e-5 at 0.25, 3e-8 at 0.05).
        let max_panel_width = if t >= 3e-5 { 1.0 } else { 0.05 };
        DirectRule {
            nodes,
            max_panel_width,
            tail_fraction: 0.05 * t,
            // Measured on the random suite of tests/far_cities.rs: ratio 3 keeps 1.6e-4 at 0.01 and
            // 5e-6 at 1e-3, as ratio 2 does, with 18 % fewer evaluations; ratio 4 is 15x worse.
            ladder_ratio: if t >= 3e-4 { 3.0 } else { 2.0 },
        }
    }

    /// The rule over extended cities for this tolerance.
    pub fn disk_rule(&self) -> DiskRule {
        let t = self.tolerance.clamp(1e-9, 0.5);
        // Measured from inside the hard scene's home town at the horizon (β 0° and 170°), with
        // the ladder of pieces beside the ridge (disk::ridge_offsets) and a disk's 1 nm
        // miss-distance floor (DISK_ELEMENT_MIN_MISS_DISTANCE_KM), against the nested adaptive
        // disk integral: 16 × 6 +2e-4, 16 × 12 −1.2e-4, 24 × 16 −1e-5.
        let (azimuth_nodes, radial_nodes) = if t >= 3e-3 {
            // Looser tolerances get no coarser rule: at 6x4 the hard scene's bench found 8 % at
            // tolerance 0.05 and 9 % at 0.1 low over the horizon inside a disk.
            (16, 6)
        } else if t >= 3e-4 {
            (16, 12)
        } else {
            (24, 16)
        };
        DiskRule {
            azimuth_nodes,
            radial_nodes,
        }
    }
}

/// Most doublings of the far range before giving up on the tail bound.
const MAX_DOUBLINGS: usize = 40;

/// ∫ F du with the sinh substitution and fixed Gauss–Legendre panels in w.
pub fn direct_line_integral(integrand: &impl LineFunction, rule: DirectRule) -> Integral {
    if !integrand.line().visible {
        return Integral::default();
    }
    let mut value = [0.0];
    let evaluations = direct_rule(
        integrand,
        rule,
        &mut value,
        |u, out| out[0] = integrand.value(u),
        |upper, out| out[0] = integrand.tail_bound(upper),
    );
    Integral {
        value: value[0],
        error: f64::NAN,
        evaluations,
    }
}

/// [`direct_line_integral`] of several integrands along one line of sight at once (a colour
/// render's wavelength nodes: the same geometry, other coefficients), into `totals`: `values(u,
/// out)` fills each one's F(u), `tail_bounds(upper, out)` each one's tail bound. They share the
/// panels, so each gets exactly the value it gets alone, except that the tail is followed until
/// every one's bound is negligible. Returns the evaluations (points of the rule, once for all).
pub fn direct_rule(
    shape: &impl LineFunction,
    rule: DirectRule,
    totals: &mut [f64],
    mut values: impl FnMut(f64, &mut [f64]),
    mut tail_bounds: impl FnMut(f64, &mut [f64]),
) -> u64 {
    totals.fill(0.0);
    let line = shape.line();
    if !line.visible {
        return 0;
    }
    let centre = line.closest_approach_km;
    let scale = line.miss_distance_km;
    let to_w = |u: f64| ((u - centre) / scale).asinh();
    let gl = GaussLegendre::of_order(rule.nodes);
    let lanes = totals.len();
    let (mut at, mut piece, mut sum) = (vec![0.0; lanes], vec![0.0; lanes], vec![0.0; lanes]);
    let mut evaluations = 0u64;
    // One panel's integral (in pieces no wider than the rule's), added to `totals`; as
    // `GaussLegendre::integrate` per piece, lane by lane.
    let mut panel = |wa: f64, wb: f64, totals: &mut [f64]| {
        let pieces = ((wb - wa) / rule.max_panel_width).ceil().max(1.0) as usize;
        let width = (wb - wa) / pieces as f64;
        sum.fill(0.0);
        for k in 0..pieces {
            let a = wa + k as f64 * width;
            let b = a + width;
            let (half, mid) = (0.5 * (b - a), 0.5 * (a + b));
            piece.fill(0.0);
            for (x, w) in gl.nodes.iter().zip(&gl.weights) {
                let wv = mid + half * x;
                let u = centre + scale * wv.sinh();
                values(u, &mut at);
                let jacobian = wv.cosh();
                for (p, v) in piece.iter_mut().zip(&at) {
                    *p += w * (v * scale * jacobian);
                }
            }
            for (s, p) in sum.iter_mut().zip(&piece) {
                *s += p * half;
            }
        }
        for (t, s) in totals.iter_mut().zip(&sum) {
            *t += s;
        }
        evaluations += (pieces * rule.nodes) as u64;
    };
    // The panels: every breakpoint, and a geometric ladder from where the light starts. The sinh
    // map resolves distances from the closest approach; the ladder resolves distances from the
    // start, which is where a far city's light comes from: hundreds of km before the closest
    // approach, it rises from the city's horizon plane over a distance from u0 comparable with
    // that distance itself, then falls with the density at Q (one 6-node panel in w over that
    // hump was 23 % off at 600 km).
    let last = shape.breakpoints().last().copied().unwrap_or(line.start_km);
    // Past every breakpoint and beyond the element: where the tail bound starts to work.
    let first_far = if shape.end_km().is_finite() {
        shape.end_km()
    } else {
        last.max(line.start_km + 1.0)
            .max(2.0 * line.element_distance_km + 1.0)
    };
    let points = shape.breakpoints_with_ladder(first_far, rule.ladder_ratio);
    for pair in points.windows(2) {
        panel(to_w(pair[0]), to_w(pair[1]), totals);
    }
    if !shape.end_km().is_finite() {
        // Beyond: grow the range geometrically until every tail is negligible.
        let mut bounds = vec![0.0; lanes];
        let mut upper = first_far;
        for _ in 0..MAX_DOUBLINGS {
            tail_bounds(upper, &mut bounds);
            if bounds
                .iter()
                .zip(totals.iter())
                .all(|(b, t)| *b <= rule.tail_fraction * t.abs())
            {
                break;
            }
            let next = 2.0 * upper;
            panel(to_w(upper), to_w(next), totals);
            upper = next;
        }
    }
    evaluations
}
