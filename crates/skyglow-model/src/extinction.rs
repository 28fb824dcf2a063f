//! Optical paths (docs/model.md section 7): the columns ∫ exp(−k h) dt along the two legs X→Q and Q→O,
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

/// How curved-Earth columns are integrated: Gauss–Legendre with `nodes` points in w, where
/// w² = k (h − h0) is the number of density e-folds climbed (see [`curved_column_km`]); the path
/// beyond `max_efolds` e-folds is dropped (its share is below e^{−max_efolds}).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ColumnRule {
    /// Gauss–Legendre points.
    pub nodes: usize,
    /// Density e-folds above the start beyond which the path is ignored.
    pub max_efolds: f64,
}

impl ColumnRule {
    /// The rule of every method: accurate to ~1e-12 relative.
    pub const REFERENCE: ColumnRule = ColumnRule {
        nodes: 20,
        max_efolds: 36.0,
    };
}

/// Curved Earth: ∫₀^L exp(−k h(t)) dt, km, along a straight path of length L that starts at height h0
/// above a sphere of radius R and leaves it at local zenith angle ζ (cos ζ ≥ 0), h(t) = |P(t)| − R.
///
/// Heights rise monotonically along such a path, so it can be integrated over the height instead
/// of the distance: with r = |P| and the impact parameter p = r0 sin ζ (fixed along a line),
/// dt = r dr / √(r² − p²), and with y = k (r − r0) = w²,
///
///   ∫ e^{−k h} dt = e^{−k h0} / k · ∫₀^W e^{−w²} · 2w (r0 + w²/k) / √((w² + w_c²)/k · (w²/k + r0 (1 + sin ζ))) dw,
///
/// where w_c² = k r0 (1 − sin ζ). The factor after e^{−w²} is analytic but for the branch points
/// at w = ±i w_c: it turns from 2w/cos ζ (the path climbing at its own slope) to √(2 k r0) (the
/// height growing as t²/2r0, as on a horizontal path) over w ≈ w_c, which for a path a few
/// thousandths of a radian from horizontal is a few hundredths of the range: one rule over
/// [0, W] was off by up to 4e-3 there. So the range is split at 2 w_c and then in panels growing
/// fourfold, each of which sees the branch point at a distance comparable with its own length:
/// every panel converges geometrically (Bernstein ratio ≥ 2.9), and the column is accurate to
/// about 1e-12 relative for every ζ, the tangent included (w_c = 0, where the factor is smooth).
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
    let h0 = start_height_km;
    let r0 = sphere_radius_km + h0;
    let mu = cos_zenith.clamp(0.0, 1.0);
    let sin_zeta = (1.0 - mu * mu).sqrt();
    let (w_end, w_branch_sq) = column_range(k, r0, length_km, mu, rule.max_efolds);
    // The factor below with k multiplied through (k r0 + y over √((y + w_c²)(y + k r0 (1 + sin ζ))),
    // the same value): no division by k at each node.
    let (k_r0, k_far_radius) = (k * r0, k * r0 * (1.0 + sin_zeta));
    let factor = |w: f64| {
        let y = w * w;
        (-y).exp() * 2.0 * w * (k_r0 + y) / ((y + w_branch_sq) * (y + k_far_radius)).sqrt()
    };
    let w_branch = w_branch_sq.sqrt();
    // Too close to 0 to matter (its share of the column is about w_c / W): one panel of the
    // rule; far from the range (a path that climbs): one panel of the points it needs.
    let one_panel = if w_branch < 1e-10 * w_end {
        Some(rule.nodes)
    } else if w_branch >= 0.5 * w_end {
        Some(one_panel_nodes(w_end, w_branch).min(rule.nodes))
    } else {
        None
    };
    if let Some(nodes) = one_panel {
        let gl = GaussLegendre::of_order(nodes);
        return (-k * h0).exp() * gl.integrate(0.0, w_end, factor) / k;
    }
    let graded = GaussLegendre::of_order(rule.nodes.div_ceil(2));
    // The first panel is a one-panel column of its own (its branch points W/2 away).
    let first = GaussLegendre::of_order(one_panel_nodes(2.0 * w_branch, w_branch).min(rule.nodes));
    let mut integral = first.integrate(0.0, 2.0 * w_branch, factor);
    let mut lower = 2.0 * w_branch;
    while lower < w_end {
        let upper = (4.0 * lower).min(w_end);
        integral += graded.integrate(lower, upper, factor);
        lower = upper;
    }
    (-k * h0).exp() * integral / k
}

/// The range W of a curved column in w (√ of the e-folds climbed, at most √`max_efolds`) and its
/// branch point's w_c² = k r0 (1 − sin ζ), for a path of `length_km` from radius r0 at cos ζ = μ.
fn column_range(k: f64, r0: f64, length_km: f64, mu: f64, max_efolds: f64) -> (f64, f64) {
    let l = length_km;
    // Height gained over the path, without cancellation.
    let rise = (l * l + 2.0 * l * r0 * mu) / ((r0 * r0 + l * l + 2.0 * l * r0 * mu).sqrt() + r0);
    // w_c² written without cancellation.
    let w_branch_sq = k * r0 * mu * mu / (1.0 + (1.0 - mu * mu).sqrt());
    ((k * rise).min(max_efolds).sqrt(), w_branch_sq)
}

/// Gauss–Legendre points that hold a one-panel curved column (branch points at ±i w_c with
/// w_c ≥ W/2) to about 1e-13 relative: the factor is smoother the shorter the range W (fewer
/// e-folds of e^{−w²} to follow) and the farther the branch points (w_c / W). Most columns of a
/// render are short climbs (a city's light rising a few km to the line of sight), where the 20
/// points of a long one were spent on what 8 hold. Measured against 48 points over k 0.1 to
/// 2 km⁻¹, h0 0 to 10 km, cos ζ 1e-7 to 1 and L 1 m to 3000 km, the worst of each class at most
/// 1e-13 (W reaches 6 at 36 e-folds).
fn one_panel_nodes(w_end: f64, w_branch: f64) -> usize {
    let near_branch = w_branch < w_end;
    match w_end {
        w if w >= 4.0 => 20,
        w if w >= 3.0 => {
            if near_branch {
                20
            } else {
                16
            }
        }
        w if w >= 2.0 => {
            if near_branch {
                16
            } else {
                14
            }
        }
        w if w >= 1.0 => {
            if near_branch {
                14
            } else {
                12
            }
        }
        _ if near_branch => 14,
        _ if w_branch < 2.0 * w_end => 10,
        _ => 8,
    }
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
            // On a 1e9 km sphere the heights differ from the flat ones by t² sin²ζ / 2R ≤ 2e-5 km.
            let curved = curved_column_km(k, 1e9, 0.2, l, mu, ColumnRule::REFERENCE);
            assert!((curved - flat).abs() < 3e-5 * flat, "{curved} vs {flat}");
        }
    }

    /// ∫₀^L exp(−k h(t)) dt along the path itself, adaptively in t (panels doubling from 10 m):
    /// an independent check of the height-variable rule.
    fn column_along_the_path(k: f64, r: f64, h0: f64, l: f64, mu: f64) -> f64 {
        let r0 = r + h0;
        let height = |t: f64| {
            (t * t + 2.0 * t * r0 * mu) / ((r0 * r0 + t * t + 2.0 * t * r0 * mu).sqrt() + r0)
        };
        let mut points = vec![0.0];
        let mut t = 0.01;
        while t < l {
            points.push(t);
            t *= 2.0;
        }
        points.push(l);
        let r = crate::quadrature::integrate_adaptive(&points, 1e-13, 0.0, 100_000, |t| {
            (-k * (h0 + height(t))).exp()
        });
        r.value
    }

    #[test]
    fn curved_column_matches_a_quadrature_along_the_path_on_grazing_paths() {
        let mut worst = 0.0f64;
        // Molecules, aerosols at K = 1 and at K = 5; from the ground and from 2 km up.
        for k in [0.104, 0.716, 0.952] {
            for h0 in [0.0, 2.0] {
                for mu in [0.0, 1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 0.1, 1.0] {
                    for l in [1.0, 30.0, 100.0, 300.0, 1000.0] {
                        let want = column_along_the_path(k, 6371.0, h0, l, mu);
                        let got = curved_column_km(k, 6371.0, h0, l, mu, ColumnRule::REFERENCE);
                        let rel = (got - want).abs() / want;
                        worst = worst.max(rel);
                        assert!(
                            rel < 1e-8,
                            "k={k} h0={h0} mu={mu} L={l}: {got} vs {want} ({rel:.1e})"
                        );
                    }
                }
            }
        }
        eprintln!("worst relative error of the curved column: {worst:.2e}");
    }

    #[test]
    fn short_climbs_on_fewer_nodes_keep_the_column_to_1e_11() {
        // Every class of `one_panel_nodes` (W from 0.03 to 6, w_c / W from 1/2 to 100s): a
        // city's light rising to the line of sight, a steep path out of the atmosphere.
        let mut classes = std::collections::BTreeMap::new();
        for k in [0.104, 0.716, 2.0] {
            for h0 in [0.0, 1.0] {
                for mu in [0.02, 0.05, 0.1, 0.2, 0.5, 1.0] {
                    for l in [0.01, 0.1, 0.5, 2.0, 5.0, 20.0, 60.0] {
                        let want = column_along_the_path(k, 6371.0, h0, l, mu);
                        let got = curved_column_km(k, 6371.0, h0, l, mu, ColumnRule::REFERENCE);
                        let rel = (got - want).abs() / want;
                        assert!(rel < 1e-11, "k={k} h0={h0} mu={mu} L={l}: {rel:.1e}");
                        let (w_end, w_branch_sq) =
                            column_range(k, 6371.0 + h0, l, mu, ColumnRule::REFERENCE.max_efolds);
                        let w_branch = w_branch_sq.sqrt();
                        if w_branch >= 0.5 * w_end {
                            classes.insert(one_panel_nodes(w_end, w_branch), ());
                        }
                    }
                }
            }
        }
        assert_eq!(classes.len(), 6, "classes reached: {:?}", classes.keys());
    }

    #[test]
    fn curved_column_converges_with_more_nodes() {
        // Near-horizontal 300 km paths are where the curvature matters most (docs/model.md 7.2).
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
