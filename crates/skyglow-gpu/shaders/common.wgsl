// Small numerical helpers; each has its twin of the same name in src/twin/common.rs.

// Twin of twin::gauss_legendre_node: node (in [-1, 1]) and weight i of the n-point rule.
fn gauss_legendre_node(n: u32, i: u32) -> vec2<f32> {
    return gauss_legendre[n * (n - 1u) / 2u + i];
}

// Twin of twin::KahanSum.
struct KahanSum {
    sum: f32,
    compensation: f32,
}

// Twin of twin::kahan_add.
fn kahan_add(k: ptr<function, KahanSum>, x: f32) {
    let y = x - (*k).compensation;
    let t = (*k).sum + y;
    (*k).compensation = (t - (*k).sum) - y;
    (*k).sum = t;
}

// Twin of twin::sinh_f32.
fn sinh_f32(w: f32) -> f32 {
    if abs(w) < 0.5 {
        let w2 = w * w;
        return w * (1.0 + w2 * (1.0 / 6.0 + w2 * (1.0 / 120.0 + w2 * (1.0 / 5040.0 + w2 / 362880.0))));
    }
    let e = exp(min(abs(w), 88.0));
    let r = 0.5 * (e - 1.0 / e);
    return select(-r, r, w >= 0.0);
}

// Twin of twin::cosh_f32.
fn cosh_f32(w: f32) -> f32 {
    let e = exp(min(abs(w), 88.0));
    return 0.5 * (e + 1.0 / e);
}

// Twin of twin::asinh_f32.
fn asinh_f32(x: f32) -> f32 {
    let a = abs(x);
    var r: f32;
    if a > 1.0e4 {
        r = log(2.0 * a);
    } else if a < 0.5 {
        let y = a / sqrt(2.0 + 2.0 * sqrt(1.0 + a * a));
        let y2 = y * y;
        r = 2.0 * y * (1.0 + y2 * (-1.0 / 6.0 + y2 * (3.0 / 40.0 + y2 * (-15.0 / 336.0
            + y2 * (105.0 / 3456.0 + y2 * (-945.0 / 42240.0))))));
    } else {
        r = log(a + sqrt(a * a + 1.0));
    }
    return select(-r, r, x >= 0.0);
}

// Twin of twin::wrap_angle (core: sky::wrap_angle).
fn wrap_angle(angle: f32) -> f32 {
    let shifted = angle + PI;
    let a = shifted - TAU * floor(shifted / TAU) - PI;
    if a < -PI {
        return a + TAU;
    }
    if a > PI {
        return a - TAU;
    }
    return a;
}

// Twin of twin::rem_euclid_tau.
fn rem_euclid_tau(a: f32) -> f32 {
    let r = a - TAU * floor(a / TAU);
    if r >= TAU {
        return r - TAU;
    }
    return max(r, 0.0);
}

// Twin of twin::LineResult (core: quadrature::Integral).
struct LineResult {
    value: f32,
    evaluations: u32,
    incomplete: u32,
}

// Twin of twin::sort_ascending: sorts values[..n] in place, an insertion sort by adjacent swaps.
// Not the usual form that keeps the value aside (`while j > 0 && v[j - 1] > x { v[j] = v[j - 1];
// j -= 1 } v[j] = x`): Mesa 22.3's OpenGL path (naga's GLSL through Mesa's GLSL compiler on
// llvmpipe) miscompiled that one, and breakpoints came back unsorted (docs/gpu-backends.md).
fn sort_ascending(values: ptr<function, array<f32, 8>>, n: u32) {
    for (var i = 1u; i < n; i++) {
        for (var j = i; j > 0u; j--) {
            let a = (*values)[j - 1u];
            let b = (*values)[j];
            if a <= b {
                break;
            }
            (*values)[j - 1u] = b;
            (*values)[j] = a;
        }
    }
}
