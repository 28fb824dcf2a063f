//! The twin of `shaders/extinction.wgsl`: the extinction columns, flat and curved (core:
//! `extinction`).

use super::common::gauss_legendre_node;

/// Twin of `extinction::one_minus_exp_ratio`: g(x) = (1 − e^{−x})/x, by its Taylor series where
/// 1 − e^{−x} would cancel (|x| < 0.5; the first dropped term is below 6e-10) and directly beyond.
#[inline]
pub fn one_minus_exp_ratio(x: f32) -> f32 {
    if x.abs() < 0.5 {
        // Σ (−x)^n / (n+1)!, n = 0..8, by Horner.
        1.0 - x
            * (1.0 / 2.0
                - x * (1.0 / 6.0
                    - x * (1.0 / 24.0
                        - x * (1.0 / 120.0
                            - x * (1.0 / 720.0
                                - x * (1.0 / 5040.0 - x * (1.0 / 40320.0 - x / 362880.0)))))))
    } else {
        (1.0 - (-x).exp()) / x
    }
}

/// Twin of `extinction::flat_column_km`.
#[inline]
pub fn flat_column_km(k: f32, start_height_km: f32, length_km: f32, cos_zenith: f32) -> f32 {
    (-k * start_height_km).exp() * length_km * one_minus_exp_ratio(k * length_km * cos_zenith)
}

/// The integrand of [`curved_column_km`] in w (core: its `factor` closure, with k multiplied
/// through): e^{−w²} · 2w (k r0 + w²) / √((w² + w_c²) (w² + k r0 (1 + sin ζ))), given k r0, w_c²
/// and k r0 (1 + sin ζ).
#[inline]
pub fn curved_column_factor(k_r0: f32, w_branch_sq: f32, k_far_radius: f32, w: f32) -> f32 {
    let y = w * w;
    (-y).exp() * 2.0 * w * (k_r0 + y) / ((y + w_branch_sq) * (y + k_far_radius)).sqrt()
}

/// Twin of `extinction::curved_column_km`: the column integrated over height, by the substitution
/// w² = k (h − h0), up to `max_efolds` e-folds, with the core's panels: one `nodes`-point
/// Gauss–Legendre rule over [0, W] when the branch point w_c = √(k r0 μ² / (1 + sin ζ)) is at or
/// beyond W/2 or below 1e-10 W; otherwise `nodes` points over [0, 2 w_c] and then panels growing
/// fourfold to W with ⌈nodes/2⌉ points each (at most 17 of them: 4¹⁷ · 2e-10 > 1).
pub fn curved_column_km(
    k: f32,
    sphere_radius_km: f32,
    start_height_km: f32,
    length_km: f32,
    cos_zenith: f32,
    nodes: u32,
    max_efolds: f32,
) -> f32 {
    if length_km <= 0.0 {
        return 0.0;
    }
    let r0 = sphere_radius_km + start_height_km;
    let mu = cos_zenith.clamp(0.0, 1.0);
    let sin_zeta = (1.0 - mu * mu).sqrt();
    let l = length_km;
    // Height gained over the path, without cancellation.
    let q2 = r0 * r0 + l * l + 2.0 * l * r0 * mu;
    let rise = (l * l + 2.0 * l * r0 * mu) / (q2.sqrt() + r0);
    let w_end = (k * rise).min(max_efolds).sqrt();
    // w_c² = k r0 (1 − sin ζ), without cancellation.
    let w_branch_sq = k * r0 * mu * mu / (1.0 + sin_zeta);
    let (k_r0, k_far_radius) = (k * r0, k * r0 * (1.0 + sin_zeta));
    let w_branch = w_branch_sq.sqrt();
    let single = w_branch >= 0.5 * w_end || w_branch < 1.0e-10 * w_end;
    // The first panel: the whole range, or [0, 2 w_c].
    let first_end = if single { w_end } else { 2.0 * w_branch };
    let half = 0.5 * first_end;
    let mut panel = 0.0f32;
    for i in 0..nodes {
        let [x, wt] = gauss_legendre_node(nodes, i);
        panel += wt * curved_column_factor(k_r0, w_branch_sq, k_far_radius, half + half * x);
    }
    let mut integral = panel * half;
    // The graded panels (none when `single`: then first_end = w_end).
    let graded = nodes.div_ceil(2);
    let mut lower = first_end;
    while lower < w_end {
        let upper = (4.0 * lower).min(w_end);
        let half = 0.5 * (upper - lower);
        let mid = 0.5 * (lower + upper);
        let mut panel = 0.0f32;
        for i in 0..graded {
            let [x, wt] = gauss_legendre_node(graded, i);
            panel += wt * curved_column_factor(k_r0, w_branch_sq, k_far_radius, mid + half * x);
        }
        integral += panel * half;
        lower = upper;
    }
    (-k * start_height_km).exp() * integral / k
}
