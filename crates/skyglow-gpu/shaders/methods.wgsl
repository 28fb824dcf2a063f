// The samplers (core: methods/{uniform,paper,fast}.rs): one line integral each.

// Twin of methods::uniform::line_integral (twin::uniform_line_integral).
fn uniform_line_integral(o: GpuOptics, f: LineIntegrand, distance_km: f32, m: GpuMethod) -> LineResult {
    let line = f.line;
    if !line.visible || m.uniform_samples < 2u {
        return LineResult(0.0, 0u);
    }
    let step = max(distance_km, 1.0e-6) * m.uniform_spacing_fraction;
    let n = m.uniform_samples;
    var sum = KahanSum(0.0, 0.0);
    for (var i = 0u; i < n; i++) {
        let weight = select(1.0, 0.5, i == 0u || i == n - 1u);
        kahan_add(&sum, weight * line_integrand_value(o, f, line.start_km + f32(i) * step));
    }
    return LineResult(sum.sum * step, n);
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

// Twin of twin::PaperIntervalEnds.
struct PaperIntervalEnds {
    a: f32,
    b: f32,
    fa: f32,
    fb: f32,
}

// Twin of the paper sampler's Sampler::interval (twin::paper_interval): the recursion as an
// explicit stack, left halves first, so the samples are the core's, in the core's order.
fn paper_interval(o: GpuOptics, f: LineIntegrand, m: GpuMethod, forced_min_length: f32,
                  start: PaperIntervalEnds, total: ptr<function, KahanSum>) -> u32 {
    let closest = f.line.closest_approach_km;
    var stack: array<PaperInterval, PAPER_STACK_SIZE>;
    stack[0] = PaperInterval(start.a, start.b, start.fa, start.fb, 0u);
    var top = 1u;
    var evaluations = 0u;
    while top > 0u {
        top -= 1u;
        let iv = stack[top];
        let trapezoid = 0.5 * (iv.b - iv.a) * (iv.fa + iv.fb);
        if iv.depth >= m.paper_max_depth {
            kahan_add(total, trapezoid);
            continue;
        }
        let forced = forced_min_length >= 0.0 && iv.b - iv.a >= forced_min_length
            && iv.a <= closest && closest <= iv.b;
        let mid = 0.5 * (iv.a + iv.b);
        let fm = line_integrand_value(o, f, mid);
        evaluations += 1u;
        let interpolation = 0.5 * (iv.fa + iv.fb);
        let test = fm > 0.0 && fm - interpolation >= m.paper_threshold * interpolation;
        if forced || test {
            stack[top] = PaperInterval(mid, iv.b, fm, iv.fb, iv.depth + 1u);
            stack[top + 1u] = PaperInterval(iv.a, mid, iv.fa, fm, iv.depth + 1u);
            top += 2u;
        } else {
            kahan_add(total, trapezoid);
        }
    }
    return evaluations;
}

// Twin of methods::paper::line_integral (twin::paper_line_integral).
fn paper_line_integral(o: GpuOptics, f: LineIntegrand, zenith: f32, beta: f32, distance_km: f32,
                       m: GpuMethod) -> LineResult {
    let line = f.line;
    if !line.visible {
        return LineResult(0.0, 0u);
    }
    let start = line.start_km;
    let end = paper_range_end(f, distance_km, m);
    if end <= start {
        return LineResult(0.0, 0u);
    }
    let d = max(distance_km, 1.0e-6);
    let nominal = d * m.paper_interval_fraction;
    let count = u32(clamp(ceil((end - start) / nominal), 1.0,
                          f32(max(m.paper_max_initial_intervals, 1u))));
    let step = (end - start) / f32(count);
    let horizon = m.paper_horizon_rule != 0u && zenith > m.paper_horizon_zenith_rad
        && abs(beta) < m.paper_horizon_beta_rad;
    let forced_min_length = select(-1.0, 0.5 * nominal, horizon);
    var total = KahanSum(0.0, 0.0);
    var evaluations = 1u;
    var a = start;
    var fa = line_integrand_value(o, f, a);
    for (var i = 1u; i <= count; i++) {
        var b = end;
        if i != count {
            b = start + f32(i) * step;
        }
        let fb = line_integrand_value(o, f, b);
        evaluations += 1u;
        evaluations += paper_interval(o, f, m, forced_min_length, PaperIntervalEnds(a, b, fa, fb),
                                      &total);
        a = b;
        fa = fb;
    }
    return LineResult(total.sum, evaluations);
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

// Twin of methods::fast::direct_line_integral (twin::fast_direct_line_integral).
fn fast_direct_line_integral(o: GpuOptics, f: LineIntegrand, m: GpuMethod) -> LineResult {
    let line = f.line;
    if !line.visible {
        return LineResult(0.0, 0u);
    }
    let points = line_integrand_breakpoints(o, f);
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    for (var i = 1u; i < points.count; i++) {
        evaluations += fast_panel(o, f, m, fast_to_w(f, points.points[i - 1u]),
                                  fast_to_w(f, points.points[i]), &total);
    }
    if f.end_bounded {
        return LineResult(total.sum, evaluations);
    }
    var upper = line.start_km;
    if points.count > 0u {
        upper = points.points[points.count - 1u];
    }
    let first = max(max(upper, line.start_km + 1.0), 2.0 * line.element_distance_km + 1.0);
    if first > upper {
        evaluations += fast_panel(o, f, m, fast_to_w(f, upper), fast_to_w(f, first), &total);
        upper = first;
    }
    for (var k = 0u; k < FAST_MAX_DOUBLINGS; k++) {
        if line_integrand_tail_bound(o, f, upper) <= m.fast_tail_fraction * abs(total.sum) {
            break;
        }
        let next = 2.0 * upper;
        evaluations += fast_panel(o, f, m, fast_to_w(f, upper), fast_to_w(f, next), &total);
        upper = next;
    }
    return LineResult(total.sum, evaluations);
}

// Twin of methods::line_integral for one element (twin::method_line_integral).
fn method_line_integral(o: GpuOptics, zenith: f32, beta: f32, distance_km: f32,
                        observer_height_km: f32, m: GpuMethod) -> LineResult {
    let f = line_integrand_new(o, zenith, beta, distance_km, observer_height_km);
    if m.kind == METHOD_PAPER {
        return paper_line_integral(o, f, zenith, beta, distance_km, m);
    }
    if m.kind == METHOD_FAST {
        return fast_direct_line_integral(o, f, m);
    }
    return uniform_line_integral(o, f, distance_km, m);
}
