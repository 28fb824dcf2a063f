// Optical paths (core: extinction.rs): the flat closed form and the curved panelled quadrature.

// Twin of extinction::one_minus_exp_ratio (twin::one_minus_exp_ratio): a Taylor series where
// 1 - exp(-x) would cancel, as WGSL has no expm1.
fn one_minus_exp_ratio(x: f32) -> f32 {
    if abs(x) < 0.5 {
        return 1.0 - x * (1.0 / 2.0 - x * (1.0 / 6.0 - x * (1.0 / 24.0 - x * (1.0 / 120.0
            - x * (1.0 / 720.0 - x * (1.0 / 5040.0 - x * (1.0 / 40320.0 - x / 362880.0)))))));
    }
    return (1.0 - exp(-x)) / x;
}

// Twin of extinction::flat_column_km (twin::flat_column_km).
fn flat_column_km(k: f32, start_height_km: f32, length_km: f32, cos_zenith: f32) -> f32 {
    return exp(-k * start_height_km) * length_km * one_minus_exp_ratio(k * length_km * cos_zenith);
}

// Twin of twin::curved_column_factor (core: the factor closure of extinction::curved_column_km,
// with k multiplied through): the column's integrand in w, given k r0, w_c^2 and k r0 (1 + sin zeta).
fn curved_column_factor(k_r0: f32, w_branch_sq: f32, k_far_radius: f32, w: f32) -> f32 {
    let y = w * w;
    return exp(-y) * 2.0 * w * (k_r0 + y) / sqrt((y + w_branch_sq) * (y + k_far_radius));
}

// Twin of extinction::curved_column_km (twin::curved_column_km): the column integrated over
// height (w^2 = k (h - h0)), split at the branch point w_c as the core does: one rule of
// COLUMN_NODES points over [0, W], or over [0, 2 w_c] followed by panels growing fourfold to W
// with (COLUMN_NODES + 1) / 2 points each. Both node counts come from an override constant: a
// constant trip count lets drivers unroll the node loops (lavapipe counts every iteration of a
// loop it does not unroll against a budget of 65535 per invocation). Only the loop over graded
// panels counts: on lavapipe one iteration per call even when it has no panel (its shaders enter
// every loop under a mask, whatever the condition), plus one per graded panel, at most 17
// (4^17 * 2e-10 > 1); paths within a degree or so of horizontal take a few to a dozen.
fn curved_column_km(k: f32, sphere_radius_km: f32, start_height_km: f32, length_km: f32,
                    cos_zenith: f32, max_efolds: f32) -> f32 {
    if length_km <= 0.0 {
        return 0.0;
    }
    let r0 = sphere_radius_km + start_height_km;
    let mu = clamp(cos_zenith, 0.0, 1.0);
    let sin_zeta = sqrt(1.0 - mu * mu);
    let l = length_km;
    let q2 = r0 * r0 + l * l + 2.0 * l * r0 * mu;
    let rise = (l * l + 2.0 * l * r0 * mu) / (sqrt(q2) + r0);
    let w_end = sqrt(min(k * rise, max_efolds));
    let w_branch_sq = k * r0 * mu * mu / (1.0 + sin_zeta);
    let k_r0 = k * r0;
    let k_far_radius = k * r0 * (1.0 + sin_zeta);
    let w_branch = sqrt(w_branch_sq);
    let single = w_branch >= 0.5 * w_end || w_branch < 1.0e-10 * w_end;
    let first_end = select(2.0 * w_branch, w_end, single);
    let half_width = 0.5 * first_end;
    var panel = 0.0;
    for (var i = 0u; i < COLUMN_NODES; i++) {
        let g = gauss_legendre_node(COLUMN_NODES, i);
        panel += g.y * curved_column_factor(k_r0, w_branch_sq, k_far_radius,
                                            half_width + half_width * g.x);
    }
    var integral = panel * half_width;
    let graded = (COLUMN_NODES + 1u) / 2u;
    var lower = first_end;
    while lower < w_end {
        let upper = min(4.0 * lower, w_end);
        let half = 0.5 * (upper - lower);
        let mid = 0.5 * (lower + upper);
        var graded_panel = 0.0;
        for (var i = 0u; i < graded; i++) {
            let g = gauss_legendre_node(graded, i);
            graded_panel += g.y * curved_column_factor(k_r0, w_branch_sq, k_far_radius,
                                                       mid + half * g.x);
        }
        integral += graded_panel * half;
        lower = upper;
    }
    return exp(-k * start_height_km) * integral / k;
}
