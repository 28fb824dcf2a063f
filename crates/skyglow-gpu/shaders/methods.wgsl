// The samplers (core: methods/{uniform,paper,fast}.rs): one line integral each.

// Twin of methods::uniform::line_integral (twin::uniform_line_integral).
fn uniform_line_integral(o: GpuOptics, f: LineIntegrand, distance_km: f32, m: GpuMethod) -> LineResult {
    let line = f.line;
    if !line.visible || m.uniform_samples < 2u {
        return LineResult(0.0, 0u, 0u);
    }
    let n = m.uniform_samples;
    var step = max(distance_km, 1.0e-6) * m.uniform_spacing_fraction;
    if m.uniform_spread != 0u {
        let u_end = paper_range_end(f, distance_km, m);
        if u_end <= line.start_km {
            return LineResult(0.0, 0u, 0u);
        }
        step = (u_end - line.start_km) / f32(n - 1u);
    }
    var sum = KahanSum(0.0, 0.0);
    var i = 0u;
    while i < n {
        let weight = select(1.0, 0.5, i == 0u || i == n - 1u);
        kahan_add(&sum, weight * line_integrand_value(o, f, line.start_km + f32(i) * step));
        i += 1u;
    }
    return LineResult(sum.sum * step, n, select(0u, 1u, i != n));
}

// Twin of the paper sampler's range_end (twin::paper_range_end).
fn paper_range_end(f: LineIntegrand, distance_km: f32, m: GpuMethod) -> f32 {
    let line = f.line;
    var end: f32;
    if m.paper_upper_end == UPPER_END_DISTANCE {
        end = m.paper_upper_end_value * distance_km;
    } else {
        let h = m.paper_upper_end_value;
        let a = line.observer_height_km;
        let cz = line.cos_zenith;
        if line.sphere_radius_km <= 0.0 {
            if cz > 0.0 {
                end = min((h - a) / max(cz, 1.0e-30), UNBOUNDED_KM);
            } else {
                end = UNBOUNDED_KM;
            }
        } else {
            let r = line.sphere_radius_km;
            let ra = r + a;
            let rhs = (h - a) * (2.0 * r + h + a);
            if rhs <= 0.0 {
                end = 0.0;
            } else {
                end = rhs / (ra * cz + sqrt(ra * ra * cz * cz + rhs));
            }
        }
    }
    return min(end, m.paper_max_path_km);
}

// Twin of twin::PaperInterval.
struct PaperInterval {
    a: f32,
    b: f32,
    fa: f32,
    fb: f32,
    depth: u32,
}

// Twin of twin::paper_unsplit_integral: an interval the midpoint test did not split, as two
// trapezoids (or, with paper_midpoint_kept 0, the ends' one).
fn paper_unsplit_integral(iv: PaperInterval, fm: f32, m: GpuMethod) -> f32 {
    if m.paper_midpoint_kept != 0u {
        return 0.25 * (iv.b - iv.a) * (iv.fa + 2.0 * fm + iv.fb);
    }
    return 0.5 * (iv.b - iv.a) * (iv.fa + iv.fb);
}

// Twin of methods::paper::line_integral (twin::paper_line_integral): one loop, an explicit stack
// and one evaluation per step, the core's samples in the core's order.
fn paper_line_integral(o: GpuOptics, f: LineIntegrand, zenith: f32, beta: f32, distance_km: f32,
                       m: GpuMethod) -> LineResult {
    let line = f.line;
    if !line.visible {
        return LineResult(0.0, 0u, 0u);
    }
    let start = line.start_km;
    let end = paper_range_end(f, distance_km, m);
    if end <= start {
        return LineResult(0.0, 0u, 0u);
    }
    let d = max(distance_km, 1.0e-6);
    let nominal = d * m.paper_interval_fraction;
    let count = u32(clamp(ceil((end - start) / nominal), 1.0,
                          f32(max(m.paper_max_initial_intervals, 1u))));
    let step = (end - start) / f32(count);
    let horizon = m.paper_horizon_rule != 0u && zenith > m.paper_horizon_zenith_rad
        && abs(beta) < m.paper_horizon_beta_rad;
    let forced_min_length = select(-1.0, 0.5 * nominal, horizon);
    let closest = line.closest_approach_km;
    var stack: array<PaperInterval, PAPER_STACK_SIZE>;
    var top = 0u;
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var next_end = 0u;
    var a = start;
    var fa = 0.0;
    var finished = false;
    loop {
        var u: f32;
        let midpoint = top > 0u;
        if midpoint {
            let iv = stack[top - 1u];
            if iv.depth >= m.paper_max_depth {
                kahan_add(&total, 0.5 * (iv.b - iv.a) * (iv.fa + iv.fb));
                top -= 1u;
                continue;
            }
            u = 0.5 * (iv.a + iv.b);
        } else if next_end <= count {
            if next_end == 0u {
                u = start;
            } else if next_end == count {
                u = end;
            } else {
                u = start + f32(next_end) * step;
            }
        } else {
            finished = true;
            break;
        }
        let fu = line_integrand_value(o, f, u);
        evaluations += 1u;
        if midpoint {
            top -= 1u;
            let iv = stack[top];
            let forced = forced_min_length >= 0.0 && iv.b - iv.a >= forced_min_length
                && iv.a <= closest && closest <= iv.b;
            let interpolation = 0.5 * (iv.fa + iv.fb);
            let test = fu > PAPER_MIN_VALUE
                && fu - interpolation >= m.paper_threshold * interpolation;
            if forced || test {
                let left = PaperInterval(iv.a, u, iv.fa, fu, iv.depth + 1u);
                let right = PaperInterval(u, iv.b, fu, iv.fb, iv.depth + 1u);
                stack[top] = right;
                stack[top + 1u] = left;
                top += 2u;
            } else {
                kahan_add(&total, paper_unsplit_integral(iv, fu, m));
            }
        } else {
            if next_end > 0u {
                stack[0] = PaperInterval(a, u, fa, fu, 0u);
                top = 1u;
            }
            a = u;
            fa = fu;
            next_end += 1u;
        }
    }
    return LineResult(total.sum, evaluations, select(1u, 0u, finished));
}

// Twin of the panel closure of methods::fast::direct_line_integral (twin::fast_panel).
fn fast_panel(o: GpuOptics, f: LineIntegrand, m: GpuMethod, wa: f32, wb: f32,
              total: ptr<function, KahanSum>) -> u32 {
    let centre = f.line.closest_approach_km;
    let scale = f.line.miss_distance_km;
    let pieces = u32(max(ceil((wb - wa) / m.fast_max_panel_width), 1.0));
    let width = (wb - wa) / f32(pieces);
    for (var k = 0u; k < pieces; k++) {
        let a = wa + f32(k) * width;
        let half_width = 0.5 * width;
        let mid = a + half_width;
        var piece = 0.0;
        for (var i = 0u; i < m.fast_nodes; i++) {
            let g = gauss_legendre_node(m.fast_nodes, i);
            let w = mid + half_width * g.x;
            let dx = scale * sinh_f32(w);
            let u = centre + dx;
            piece += g.y * line_integrand_value_at_offset(o, f, u, dx) * scale * cosh_f32(w);
        }
        kahan_add(total, piece * half_width);
    }
    return pieces * m.fast_nodes;
}

// Twin of twin::fast_to_w: w of the point u, the inverse of u = u* + s_min sinh w.
fn fast_to_w(f: LineIntegrand, u: f32) -> f32 {
    return asinh_f32((u - f.line.closest_approach_km) / f.line.miss_distance_km);
}

// Twin of twin::fast_first_far (core: first_far in methods::fast::direct_line_integral): the
// end of a bounded atmosphere, else past every breakpoint and beyond the element.
fn fast_first_far(f: LineIntegrand, points: Breakpoints) -> f32 {
    if f.end_bounded {
        return f.end_km;
    }
    let last = points.points[points.count - 1u];
    return max(max(last, f.line.start_km + 1.0), 2.0 * f.line.element_distance_km + 1.0);
}

// Twin of twin::Ladder: a walk over the breakpoints merged with the ladder from the start.
struct Ladder {
    points: Breakpoints,
    next_breakpoint: u32,
    step: f32,
    ratio: f32,
    start: f32,
    upper: f32,
    last: f32,
    done: bool,
}

// Twin of twin::line_integrand_ladder (core: the start of
// LineIntegrand::breakpoints_with_ladder): the walk on the start, its first rung 0.1 km or a
// tenth of the distance to the element after it.
fn line_integrand_ladder(f: LineIntegrand, points: Breakpoints, upper: f32, ratio: f32) -> Ladder {
    let start = f.line.start_km;
    return Ladder(points, 1u, clamp(0.1 * f.line.element_distance_km, 1.0e-4, 0.1),
                  max(ratio, 1.1), start, upper, start, start >= upper);
}

// Twin of twin::ladder_next (core: the merge, sort and dedup of breakpoints_with_ladder): one
// step to the smaller of the next breakpoint and the next rung, or to the upper end; whether it is
// a new point (then it is ladder.last).
fn ladder_next(ladder: ptr<function, Ladder>) -> bool {
    let upper = (*ladder).upper;
    let count = (*ladder).points.count;
    let next = (*ladder).next_breakpoint;
    var breakpoint = upper;
    if next < count {
        breakpoint = min((*ladder).points.points[next], upper);
    }
    let rung = (*ladder).start + (*ladder).step;
    let v = min(breakpoint, min(rung, upper));
    if next < count && (*ladder).points.points[next] <= v {
        (*ladder).next_breakpoint = next + 1u;
    }
    if rung <= v {
        (*ladder).step *= (*ladder).ratio;
    }
    if v >= upper {
        (*ladder).done = true;
    }
    let last = (*ladder).last;
    if abs(v - last) <= 1.0e-6 * max(abs(last), 1.0e-9) {
        return false;
    }
    (*ladder).last = v;
    return true;
}

// Twin of methods::fast::direct_line_integral (twin::fast_direct_line_integral): the panels
// between the breakpoints merged with the ladder, then the doublings, through one loop with one
// panel call.
fn fast_direct_line_integral(o: GpuOptics, f: LineIntegrand, m: GpuMethod) -> LineResult {
    let line = f.line;
    if !line.visible {
        return LineResult(0.0, 0u, 0u);
    }
    let points = line_integrand_breakpoints(o, f);
    let first_far = fast_first_far(f, points);
    var ladder = line_integrand_ladder(f, points, first_far, m.fast_ladder_ratio);
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var doublings = 0u;
    var upper = first_far;
    var finished = false;
    loop {
        var ua: f32;
        var ub: f32;
        if !ladder.done {
            let lower = ladder.last;
            if !ladder_next(&ladder) {
                continue;
            }
            ua = lower;
            ub = ladder.last;
        } else if f.end_bounded {
            finished = true;
            break;
        } else {
            if doublings >= FAST_MAX_DOUBLINGS
                || line_integrand_tail_bound(o, f, upper) <= m.fast_tail_fraction * abs(total.sum) {
                finished = true;
                break;
            }
            doublings += 1u;
            ua = upper;
            ub = 2.0 * upper;
            upper = ub;
        }
        evaluations += fast_panel(o, f, m, fast_to_w(f, ua), fast_to_w(f, ub), &total);
    }
    return LineResult(total.sum, evaluations, select(1u, 0u, finished));
}

// Twin of methods::line_integral for one element (twin::method_line_integral). The sampler is
// chosen by the METHOD_KIND override constant (the host sets it to m.kind), so that a pipeline
// compiles one sampler only.
fn method_line_integral(o: GpuOptics, zenith: f32, beta: f32, distance_km: f32,
                        observer_height_km: f32, m: GpuMethod) -> LineResult {
    let f = line_integrand_new(o, zenith, beta, distance_km, observer_height_km);
    if METHOD_KIND == METHOD_PAPER {
        return paper_line_integral(o, f, zenith, beta, distance_km, m);
    }
    if METHOD_KIND == METHOD_FAST {
        return fast_direct_line_integral(o, f, m);
    }
    return uniform_line_integral(o, f, distance_km, m);
}
