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

// Twin of extinction::curved_column_km (twin::curved_column_km): the column integrated over
// height (w^2 = k (h - h0)) with one Gauss-Legendre rule of COLUMN_NODES points, an override
// constant: a constant trip count lets drivers unroll the loop (lavapipe counts every iteration
// of a loop it does not unroll against a budget of 65535 per invocation).
fn curved_column_km(k: f32, sphere_radius_km: f32, start_height_km: f32, length_km: f32,
                    cos_zenith: f32, max_efolds: f32) -> f32 {
    if length_km <= 0.0 {
        return 0.0;
    }
    let r0 = sphere_radius_km + start_height_km;
    let mu = clamp(cos_zenith, 0.0, 1.0);
    let l = length_km;
    let q2 = r0 * r0 + l * l + 2.0 * l * r0 * mu;
    let rise = (l * l + 2.0 * l * r0 * mu) / (sqrt(q2) + r0);
    let w_end = sqrt(min(k * rise, max_efolds));
    let r0mu2 = r0 * r0 * mu * mu;
    let half_width = 0.5 * w_end;
    var sum = 0.0;
    for (var i = 0u; i < COLUMN_NODES; i++) {
        let g = gauss_legendre_node(COLUMN_NODES, i);
        let w = half_width + half_width * g.x;
        let y = w * w;
        let dr = y / k;
        sum += g.y * exp(-y) * 2.0 * w * (r0 + dr) / sqrt(r0mu2 + 2.0 * r0 * dr + dr * dr);
    }
    return exp(-k * start_height_km) * sum * half_width / k;
}
