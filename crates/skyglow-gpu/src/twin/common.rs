//! The twin of `shaders/common.wgsl`: the small numerical helpers every stage uses (the
//! Gauss–Legendre nodes, the compensated sum, `sinh`, `cosh` and `asinh` written out, the sort,
//! the angle wraps) and the line integral's result.

use crate::layout::consts::*;

/// The Gauss–Legendre rules the shaders read (see [`crate::layout::gauss_legendre_table`]).
fn gl_table() -> &'static [[f32; 2]] {
    static TABLE: std::sync::OnceLock<Vec<[f32; 2]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(crate::layout::gauss_legendre_table)
}

/// Node i (in [−1, 1]) and weight of the n-point Gauss–Legendre rule.
#[inline]
pub fn gauss_legendre_node(n: u32, i: u32) -> [f32; 2] {
    gl_table()[(n * (n - 1) / 2 + i) as usize]
}

/// A compensated (Kahan) running sum.
#[derive(Debug, Clone, Copy, Default)]
pub struct KahanSum {
    /// The sum so far.
    pub sum: f32,
    /// The running compensation.
    pub compensation: f32,
}

/// Add `x` to a compensated sum.
#[inline]
pub fn kahan_add(k: &mut KahanSum, x: f32) {
    let y = x - k.compensation;
    let t = k.sum + y;
    k.compensation = (t - k.sum) - y;
    k.sum = t;
}

/// sinh, accurate near 0 and without overflow for |w| ≤ 88.
#[inline]
pub fn sinh_f32(w: f32) -> f32 {
    if w.abs() < 0.5 {
        let w2 = w * w;
        w * (1.0 + w2 * (1.0 / 6.0 + w2 * (1.0 / 120.0 + w2 * (1.0 / 5040.0 + w2 / 362880.0))))
    } else {
        let e = w.abs().min(88.0).exp();
        (0.5 * (e - 1.0 / e)).copysign(w)
    }
}

/// cosh without overflow for |w| ≤ 88.
#[inline]
pub fn cosh_f32(w: f32) -> f32 {
    let e = w.abs().min(88.0).exp();
    0.5 * (e + 1.0 / e)
}

/// asinh, accurate near 0 and without overflow for any finite x.
#[inline]
pub fn asinh_f32(x: f32) -> f32 {
    let a = x.abs();
    let r = if a > 1.0e4 {
        (2.0 * a).ln()
    } else if a < 0.5 {
        // asinh a = 2 asinh(y) with y = sinh(w/2) = a / sqrt(2 + 2 sqrt(1 + a²)) ≤ 0.243, then the
        // series y − y³/6 + 3y⁵/40 − 15y⁷/336 + 105y⁹/3456 − 945y¹¹/42240 (next term < 1e-9 y).
        let y = a / (2.0 + 2.0 * (1.0 + a * a).sqrt()).sqrt();
        let y2 = y * y;
        2.0 * y
            * (1.0
                + y2 * (-1.0 / 6.0
                    + y2 * (3.0 / 40.0
                        + y2 * (-15.0 / 336.0 + y2 * (105.0 / 3456.0 + y2 * (-945.0 / 42240.0))))))
    } else {
        (a + (a * a + 1.0).sqrt()).ln()
    };
    r.copysign(x)
}

/// Sort `values` ascending in place: an insertion sort by adjacent swaps, the shaders' form (the
/// form that keeps the value aside was miscompiled on Mesa's OpenGL path).
pub fn sort_ascending(values: &mut [f32]) {
    for i in 1..values.len() {
        for j in (1..=i).rev() {
            let (a, b) = (values[j - 1], values[j]);
            if a <= b {
                break;
            }
            values[j - 1] = b;
            values[j] = a;
        }
    }
}

/// Wrap an angle to [−π, π] (core: `sky::wrap_angle`).
#[inline]
pub fn wrap_angle(angle: f32) -> f32 {
    let shifted = angle + PI;
    let a = shifted - TAU * (shifted / TAU).floor() - PI;
    if a < -PI {
        a + TAU
    } else if a > PI {
        a - TAU
    } else {
        a
    }
}

/// a mod 2π into [0, 2π) (core: `rem_euclid(TAU)`).
#[inline]
pub fn rem_euclid_tau(a: f32) -> f32 {
    let r = a - TAU * (a / TAU).floor();
    if r >= TAU { r - TAU } else { r.max(0.0) }
}

/// A line integral and the integrand evaluations it took (core: `quadrature::Integral`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LineResult {
    /// The integral, cd km⁻².
    pub value: f32,
    /// Integrand evaluations.
    pub evaluations: u32,
    /// How many line integrals in this result stopped before their sampler's natural end: on
    /// lavapipe, whose shaders stop every loop after 65535 iterations per invocation, a sign that
    /// the result is wrong. Always 0 on the CPU.
    pub incomplete: u32,
}
