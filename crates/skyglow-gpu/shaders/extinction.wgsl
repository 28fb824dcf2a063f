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

// Twin of twin::curved_path_height_km (core: the height_at closure of curved_column_km).
fn curved_path_height_km(h0: f32, r0: f32, mu: f32, t: f32) -> f32 {
    let rise = t * t + 2.0 * t * r0 * mu;
    return h0 + rise / (sqrt(r0 * r0 + rise) + r0);
}

// Twin of extinction::curved_column_km (twin::curved_column_km), with the Gauss-Legendre order
// as an override constant (COLUMN_NODES): the node loop then has a constant trip count and
// drivers unroll it (lavapipe counts every iteration of a loop it does not unroll against a
// budget of 65535 per invocation). The panel loop stays a loop, so that it stops when done.
fn curved_column_km(k: f32, sphere_radius_km: f32, start_height_km: f32, length_km: f32,
                    cos_zenith: f32, max_efolds: f32) -> f32 {
    if length_km <= 0.0 {
        return 0.0;
    }
    let r = sphere_radius_km;
    let h0 = start_height_km;
    let r0 = r + h0;
    let mu = clamp(cos_zenith, 0.0, 1.0);
    let h_end = curved_path_height_km(h0, r0, mu, length_km);
    var total = KahanSum(0.0, 0.0);
    var t_lo = 0.0;
    var efolds = 1.0;
    for (var p = 0u; p < COLUMN_PANELS; p++) {
        let dh = efolds / max(k, 1.0e-30);
        let last = h0 + dh >= h_end || efolds > max_efolds;
        var t_hi = length_km;
        if !last {
            let r2_minus_r02 = dh * (2.0 * r + 2.0 * h0 + dh);
            t_hi = min(r2_minus_r02 / (r0 * mu + sqrt(r0 * r0 * mu * mu + r2_minus_r02)),
                       length_km);
        }
        if t_hi > t_lo {
            let half_width = 0.5 * (t_hi - t_lo);
            let mid = 0.5 * (t_hi + t_lo);
            var panel = 0.0;
            for (var i = 0u; i < COLUMN_NODES; i++) {
                let g = gauss_legendre_node(COLUMN_NODES, i);
                let t = mid + half_width * g.x;
                panel += g.y * exp(-k * curved_path_height_km(h0, r0, mu, t));
            }
            kahan_add(&total, panel * half_width);
        }
        if last || t_hi >= length_km {
            break;
        }
        t_lo = t_hi;
        efolds = 2.0 * efolds + 1.0;
    }
    return total.sum;
}
