//! The twin of `shaders/methods.wgsl`: the line integral of each method, `uniform`, `paper` and
//! `fast`'s direct rule (core: `methods`).

use super::common::{
    KahanSum, LineResult, asinh_f32, cosh_f32, gauss_legendre_node, kahan_add, sinh_f32,
};
use super::integrand::{
    Breakpoints, LineIntegrand, line_integrand_breakpoints, line_integrand_new,
    line_integrand_tail_bound, line_integrand_value, line_integrand_value_at_offset,
};
use crate::layout::{
    FAST_MAX_DOUBLINGS, GpuMethod, GpuOptics, PAPER_STACK_SIZE, UNBOUNDED_KM, tag,
};

/// Twin of `methods::uniform::line_integral`; `distance_km` is the element's D.
pub fn uniform_line_integral(
    o: &GpuOptics,
    f: &LineIntegrand,
    distance_km: f32,
    m: &GpuMethod,
) -> LineResult {
    let line = &f.line;
    if !line.visible || m.uniform_samples < 2 {
        return LineResult::default();
    }
    let n = m.uniform_samples;
    let step = if m.uniform_spread != 0 {
        // Spread evenly to the paper sampler's end (its fields hold that rule for `uniform`).
        let u_end = paper_range_end(f, distance_km, m);
        if u_end <= line.start_km {
            return LineResult::default();
        }
        (u_end - line.start_km) / (n - 1) as f32
    } else {
        distance_km.max(1.0e-6) * m.uniform_spacing_fraction
    };
    let mut sum = KahanSum::default();
    let mut i = 0u32;
    while i < n {
        let weight = if i == 0 || i == n - 1 { 0.5 } else { 1.0 };
        kahan_add(
            &mut sum,
            weight * line_integrand_value(o, f, line.start_km + i as f32 * step),
        );
        i += 1;
    }
    LineResult {
        value: sum.sum * step,
        evaluations: n,
        incomplete: u32::from(i != n),
    }
}

/// Twin of the paper sampler's `range_end`.
pub fn paper_range_end(f: &LineIntegrand, distance_km: f32, m: &GpuMethod) -> f32 {
    let line = &f.line;
    let end = if m.paper_upper_end == tag::UPPER_END_DISTANCE {
        m.paper_upper_end_value * distance_km
    } else {
        let h = m.paper_upper_end_value;
        let a = line.observer_height_km;
        let cz = line.cos_zenith;
        if line.sphere_radius_km <= 0.0 {
            if cz > 0.0 {
                ((h - a) / cz.max(1.0e-30)).min(UNBOUNDED_KM)
            } else {
                UNBOUNDED_KM
            }
        } else {
            let r = line.sphere_radius_km;
            let ra = r + a;
            let rhs = (h - a) * (2.0 * r + h + a);
            if rhs <= 0.0 {
                0.0
            } else {
                rhs / (ra * cz + (ra * ra * cz * cz + rhs).sqrt())
            }
        }
    };
    end.min(m.paper_max_path_km)
}

/// The integral of an interval whose midpoint value `fm` did not split it: two trapezoids, or, in
/// the literal reading (`paper_midpoint_kept` 0), the ends' trapezoid (core: `Sampler::interval`).
pub fn paper_unsplit_integral(iv: &PaperInterval, fm: f32, m: &GpuMethod) -> f32 {
    if m.paper_midpoint_kept != 0 {
        0.25 * (iv.b - iv.a) * (iv.fa + 2.0 * fm + iv.fb)
    } else {
        0.5 * (iv.b - iv.a) * (iv.fa + iv.fb)
    }
}

/// The smallest midpoint value the paper sampler refines on (cd km⁻³): see `paper_line_integral`.
pub const PAPER_MIN_VALUE: f32 = 1.0e-30;

/// One pending interval of the paper sampler: [a, b] with its end values and depth.
#[derive(Debug, Clone, Copy, Default)]
pub struct PaperInterval {
    /// Left end, km.
    pub a: f32,
    /// Right end, km.
    pub b: f32,
    /// F(a).
    pub fa: f32,
    /// F(b).
    pub fb: f32,
    /// Halvings from the initial interval.
    pub depth: u32,
}

/// Twin of `methods::paper::line_integral`. The core's loop over initial intervals and its
/// recursion (`Sampler::interval`) become one loop with an explicit stack and one evaluation per
/// step: the end of the next initial interval when the stack is empty, else the midpoint of the
/// interval on top (left halves first). The samples are the core's, in the core's order, and the
/// sum is the core's trapezoids, left to right; one call site of the integrand keeps the shader
/// small.
pub fn paper_line_integral(
    o: &GpuOptics,
    f: &LineIntegrand,
    zenith: f32,
    beta: f32,
    distance_km: f32,
    m: &GpuMethod,
) -> LineResult {
    let line = &f.line;
    if !line.visible {
        return LineResult::default();
    }
    let start = line.start_km;
    let end = paper_range_end(f, distance_km, m);
    if end <= start {
        return LineResult::default();
    }
    let d = distance_km.max(1.0e-6);
    let nominal = d * m.paper_interval_fraction;
    let count = ((end - start) / nominal)
        .ceil()
        .clamp(1.0, m.paper_max_initial_intervals.max(1) as f32) as u32;
    let step = (end - start) / count as f32;
    let horizon = m.paper_horizon_rule != 0
        && zenith > m.paper_horizon_zenith_rad
        && beta.abs() < m.paper_horizon_beta_rad;
    let forced_min_length = if horizon { 0.5 * nominal } else { -1.0 };
    let closest = line.closest_approach_km;
    let mut stack = [PaperInterval::default(); PAPER_STACK_SIZE as usize];
    let mut top = 0usize;
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    // The next initial point to evaluate (0 = the start), and the last one evaluated.
    let mut next_end = 0u32;
    let mut a = start;
    let mut fa = 0.0f32;
    // The WGSL sets its `finished` where this loop breaks: a loop cut short by a driver's budget
    // ends without it.
    let finished = loop {
        let u;
        let midpoint = top > 0;
        if midpoint {
            let iv = stack[top - 1];
            if iv.depth >= m.paper_max_depth {
                kahan_add(&mut total, 0.5 * (iv.b - iv.a) * (iv.fa + iv.fb));
                top -= 1;
                continue;
            }
            u = 0.5 * (iv.a + iv.b);
        } else if next_end <= count {
            u = if next_end == 0 {
                start
            } else if next_end == count {
                end
            } else {
                start + next_end as f32 * step
            };
        } else {
            break true;
        }
        let fu = line_integrand_value(o, f, u);
        evaluations += 1;
        if midpoint {
            top -= 1;
            let iv = stack[top];
            let forced = forced_min_length >= 0.0
                && iv.b - iv.a >= forced_min_length
                && iv.a <= closest
                && closest <= iv.b;
            let interpolation = 0.5 * (iv.fa + iv.fb);
            // The core tests fm > 0; in f32 a line dimmed below 1e-30 cd km⁻³ (far below anything
            // visible) reaches the end of the f32 range, where zeros at the ends and a tiny
            // midpoint would split every interval to the last depth.
            let test =
                fu > PAPER_MIN_VALUE && fu - interpolation >= m.paper_threshold * interpolation;
            if forced || test {
                // Right half below the left, so that the left half is taken next.
                stack[top] = PaperInterval {
                    a: u,
                    b: iv.b,
                    fa: fu,
                    fb: iv.fb,
                    depth: iv.depth + 1,
                };
                stack[top + 1] = PaperInterval {
                    a: iv.a,
                    b: u,
                    fa: iv.fa,
                    fb: fu,
                    depth: iv.depth + 1,
                };
                top += 2;
            } else {
                kahan_add(&mut total, paper_unsplit_integral(&iv, fu, m));
            }
        } else {
            if next_end > 0 {
                stack[0] = PaperInterval {
                    a,
                    b: u,
                    fa,
                    fb: fu,
                    depth: 0,
                };
                top = 1;
            }
            a = u;
            fa = fu;
            next_end += 1;
        }
    };
    LineResult {
        value: total.sum,
        evaluations,
        incomplete: u32::from(!finished),
    }
}

/// One panel [wa, wb] of the fast method in w (u = u* + s_min sinh w), cut into pieces no wider
/// than the rule's widest; adds to `total` and returns the evaluations (core: the `panel` closure
/// of `fast::direct_line_integral`).
pub fn fast_panel(
    o: &GpuOptics,
    f: &LineIntegrand,
    m: &GpuMethod,
    wa: f32,
    wb: f32,
    total: &mut KahanSum,
) -> u32 {
    let centre = f.line.closest_approach_km;
    let scale = f.line.miss_distance_km;
    let pieces = ((wb - wa) / m.fast_max_panel_width).ceil().max(1.0) as u32;
    let width = (wb - wa) / pieces as f32;
    for k in 0..pieces {
        let a = wa + k as f32 * width;
        let half = 0.5 * width;
        let mid = a + half;
        let mut piece = 0.0f32;
        for i in 0..m.fast_nodes {
            let [x, wt] = gauss_legendre_node(m.fast_nodes, i);
            let w = mid + half * x;
            let dx = scale * sinh_f32(w);
            let u = centre + dx;
            piece += wt * line_integrand_value_at_offset(o, f, u, dx) * scale * cosh_f32(w);
        }
        kahan_add(total, piece * half);
    }
    pieces * m.fast_nodes
}

/// w of the point u (the inverse of u = u* + s_min sinh w).
#[inline]
pub fn fast_to_w(f: &LineIntegrand, u: f32) -> f32 {
    asinh_f32((u - f.line.closest_approach_km) / f.line.miss_distance_km)
}

/// The first far point of the fast method (core: `first_far` in `fast::direct_line_integral`):
/// the end of a bounded atmosphere, else past every breakpoint and beyond the element, where the
/// tail bound starts to work.
pub fn fast_first_far(f: &LineIntegrand, points: &Breakpoints) -> f32 {
    if f.end_bounded {
        return f.end_km;
    }
    let line = &f.line;
    let last = points.points[points.count as usize - 1];
    last.max(line.start_km + 1.0)
        .max(2.0 * line.element_distance_km + 1.0)
}

/// A walk over the breakpoints merged with the geometric ladder from the start (core: the list
/// `LineIntegrand::breakpoints_with_ladder(upper, ratio)`), one point at a time: two increasing
/// sequences merged without storing the ladder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ladder {
    /// The breakpoints, increasing.
    pub points: Breakpoints,
    /// The next breakpoint not yet merged.
    pub next_breakpoint: u32,
    /// The next rung is at `start + step`.
    pub step: f32,
    /// Each step is this many times the last.
    pub ratio: f32,
    /// Where the line starts (the first point), km.
    pub start: f32,
    /// The last point of the list, km.
    pub upper: f32,
    /// The point last walked to, km.
    pub last: f32,
    /// Whether `upper` has been reached.
    pub done: bool,
}

/// Twin of the start of `LineIntegrand::breakpoints_with_ladder`: the walk stands on the first
/// breakpoint (the start), its first rung 0.1 km or a tenth of the distance to the element after
/// it (at least 0.1 m).
pub fn line_integrand_ladder(
    f: &LineIntegrand,
    points: &Breakpoints,
    upper: f32,
    ratio: f32,
) -> Ladder {
    let start = f.line.start_km;
    Ladder {
        points: *points,
        next_breakpoint: 1,
        step: (0.1 * f.line.element_distance_km).clamp(1.0e-4, 0.1),
        ratio: ratio.max(1.1),
        start,
        upper,
        last: start,
        done: start >= upper,
    }
}

/// One step of the walk (core: the merge, sort and dedup of `breakpoints_with_ladder`): to the
/// smaller of the next breakpoint and the next rung (past both when they are equal), or to
/// `upper` once both are beyond it. Returns whether that is a new point, that is, not within the
/// breakpoints' 1e-6 (relative) of the last one; then it is `ladder.last`.
pub fn ladder_next(ladder: &mut Ladder) -> bool {
    let upper = ladder.upper;
    let mut breakpoint = upper;
    if ladder.next_breakpoint < ladder.points.count {
        breakpoint = ladder.points.points[ladder.next_breakpoint as usize].min(upper);
    }
    let rung = ladder.start + ladder.step;
    let v = breakpoint.min(rung.min(upper));
    if ladder.next_breakpoint < ladder.points.count
        && ladder.points.points[ladder.next_breakpoint as usize] <= v
    {
        ladder.next_breakpoint += 1;
    }
    if rung <= v {
        ladder.step *= ladder.ratio;
    }
    if v >= upper {
        ladder.done = true;
    }
    let last = ladder.last;
    if (v - last).abs() <= 1.0e-6 * last.abs().max(1.0e-9) {
        return false;
    }
    ladder.last = v;
    true
}

/// Twin of `methods::fast::direct_line_integral`: the panels between the points of the
/// breakpoints merged with the ladder up to the first far point, then (for an unbounded
/// atmosphere) the doublings until the tail bound is met, all through one loop with one panel
/// call, so that the shader has one copy of the integrand.
pub fn fast_direct_line_integral(o: &GpuOptics, f: &LineIntegrand, m: &GpuMethod) -> LineResult {
    let line = &f.line;
    if !line.visible {
        return LineResult::default();
    }
    let points = line_integrand_breakpoints(o, f);
    let first_far = fast_first_far(f, &points);
    let mut ladder = line_integrand_ladder(f, &points, first_far, m.fast_ladder_ratio);
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut doublings = 0u32;
    let mut upper = first_far;
    let finished = loop {
        let (ua, ub);
        if !ladder.done {
            let lower = ladder.last;
            if !ladder_next(&mut ladder) {
                continue;
            }
            ua = lower;
            ub = ladder.last;
        } else if f.end_bounded {
            break true;
        } else {
            if doublings >= FAST_MAX_DOUBLINGS
                || line_integrand_tail_bound(o, f, upper) <= m.fast_tail_fraction * total.sum.abs()
            {
                break true;
            }
            doublings += 1;
            ua = upper;
            ub = 2.0 * upper;
            upper = ub;
        }
        evaluations += fast_panel(o, f, m, fast_to_w(f, ua), fast_to_w(f, ub), &mut total);
    };
    LineResult {
        value: total.sum,
        evaluations,
        incomplete: u32::from(!finished),
    }
}

/// Twin of `methods::line_integral` for one element at (distance, relative azimuth `beta`).
pub fn method_line_integral(
    o: &GpuOptics,
    zenith: f32,
    beta: f32,
    distance_km: f32,
    observer_height_km: f32,
    m: &GpuMethod,
) -> LineResult {
    let f = line_integrand_new(o, zenith, beta, distance_km, observer_height_km);
    if m.kind == tag::METHOD_PAPER {
        paper_line_integral(o, &f, zenith, beta, distance_km, m)
    } else if m.kind == tag::METHOD_FAST {
        fast_direct_line_integral(o, &f, m)
    } else {
        uniform_line_integral(o, &f, distance_km, m)
    }
}
