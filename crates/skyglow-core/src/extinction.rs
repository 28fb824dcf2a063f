//! Optical paths (model.md section 7): the columns ∫ exp(−k h) dt along the two legs X→Q and Q→O,
//! in the numerically stable closed form on a flat Earth and by panelled Gauss–Legendre quadrature
//! on a curved Earth.

use crate::quadrature::GaussLegendre;

/// g(x) = (1 − e^{−x}) / x = −expm1(−x)/x, with g(0) = 1: the stable core of every flat-Earth column.
#[inline]
pub fn one_minus_exp_ratio(x: f64) -> f64 {
    if x.abs() < 1e-8 {
        1.0 - 0.5 * x
    } else {
        -(-x).exp_m1() / x
    }
}

/// Flat Earth: ∫₀^L exp(−k (h0 + t cos ζ)) dt = e^{−k h0} L g(k L cos ζ), in km, for a straight path
/// of length L from height h0 (km above the reference level) at zenith angle ζ.
#[inline]
pub fn flat_column_km(k: f64, start_height_km: f64, length_km: f64, cos_zenith: f64) -> f64 {
    (-k * start_height_km).exp() * length_km * one_minus_exp_ratio(k * length_km * cos_zenith)
}

/// How curved-Earth columns are integrated: the path is cut into panels at the heights where the
/// density has fallen by e¹, e³, e⁷, e¹⁵, … (each panel spans twice the e-folds of the last), and
/// each panel gets a Gauss–Legendre rule of `nodes` points. Beyond `max_efolds` e-folds the rest of
/// the path is dropped (its share is below e^{−max_efolds}).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnRule {
    /// Gauss–Legendre points per panel.
    pub nodes: usize,
    /// Density e-folds above the start beyond which the path is ignored.
    pub max_efolds: f64,
}

impl ColumnRule {
    /// The rule of the reference method: accurate to ~1e-10 relative.
    pub const REFERENCE: ColumnRule = ColumnRule {
        nodes: 12,
        max_efolds: 40.0,
    };
}

/// Curved Earth: ∫₀^L exp(−k h(t)) dt, km, along a straight path of length L that starts at height h0
/// above a sphere of radius R and leaves it at local zenith angle ζ (cos ζ ≥ 0), where
/// h(t) = |P(t)| − R. Heights rise monotonically along such a path.
pub fn curved_column_km(
    k: f64,
    sphere_radius_km: f64,
    start_height_km: f64,
    length_km: f64,
    cos_zenith: f64,
    rule: ColumnRule,
) -> f64 {
    if length_km <= 0.0 {
        return 0.0;
    }
    let r = sphere_radius_km;
    let h0 = start_height_km;
    let r0 = r + h0;
    let mu = cos_zenith.clamp(0.0, 1.0);
    let height_at = |t: f64| {
        let q2 = r0 * r0 + t * t + 2.0 * t * r0 * mu;
        h0 + (t * t + 2.0 * t * r0 * mu) / (q2.sqrt() + r0)
    };
    // Distance along the path at which the height is h0 + dh.
    let distance_at_rise = |dh: f64| {
        let r2_minus_r02 = dh * (2.0 * r + 2.0 * h0 + dh);
        r2_minus_r02 / (r0 * mu + (r0 * r0 * mu * mu + r2_minus_r02).sqrt())
    };
    let h_end = height_at(length_km);
    let gl = GaussLegendre::of_order(rule.nodes);
    let mut total = 0.0;
    let mut t_lo = 0.0;
    let mut efolds = 1.0;
    loop {
        let dh = efolds / k.max(1e-300);
        let last = h0 + dh >= h_end || efolds > rule.max_efolds;
        let t_hi = if last {
            length_km
        } else {
            distance_at_rise(dh).min(length_km)
        };
        if t_hi > t_lo {
            total += gl.integrate(t_lo, t_hi, |t| (-k * height_at(t)).exp());
        }
        if last || t_hi >= length_km {
            break;
        }
        t_lo = t_hi;
        efolds = 2.0 * efolds + 1.0;
    }
    total
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn flat_column_is_the_closed_form_and_stable_when_horizontal() {
        let (k, h0, l, mu) = (0.716f64, 0.3f64, 25.0f64, 0.4f64);
        let direct = ((-k * h0).exp() - (-k * (h0 + l * mu)).exp()) / (k * mu);
        assert!((flat_column_km(k, h0, l, mu) - direct).abs() < 1e-12 * direct);
        // cos ζ → 0: the column tends to e^{−k h0} L with no 0/0.
        let horizontal = flat_column_km(k, h0, l, 0.0);
        assert!((horizontal - (-k * h0).exp() * l).abs() < 1e-12);
        assert!((flat_column_km(k, h0, l, 1e-12) - horizontal).abs() < 1e-9);
    }

    #[test]
    fn curved_column_tends_to_flat_for_a_huge_sphere() {
        for &(k, l, mu) in &[(0.104, 50.0, 0.3), (0.716, 200.0, 0.05), (0.716, 10.0, 1.0)] {
            let flat = flat_column_km(k, 0.2, l, mu);
            let curved = curved_column_km(k, 1e10, 0.2, l, mu, ColumnRule::REFERENCE);
            assert!((curved - flat).abs() < 1e-8 * flat, "{curved} vs {flat}");
        }
    }

    #[test]
    fn curved_column_converges_with_more_nodes() {
        // Near-horizontal 300 km paths are where the curvature matters most (model.md 7.2).
        for &(k, l, mu) in &[
            (0.104, 300.0, 0.0),
            (0.716, 300.0, 0.0),
            (0.716, 100.0, 0.035),
            (0.104, 60.0, 1.0),
        ] {
            let a = curved_column_km(k, 6371.0, 0.0, l, mu, ColumnRule::REFERENCE);
            let b = curved_column_km(
                k,
                6371.0,
                0.0,
                l,
                mu,
                ColumnRule {
                    nodes: 48,
                    max_efolds: 60.0,
                },
            );
            assert!((a - b).abs() < 1e-10 * b, "k={k} l={l} mu={mu}: {a} vs {b}");
        }
    }
}
