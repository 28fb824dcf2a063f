//! Extended cities (docs/model.md section 9): a uniform disk of radius R_c carrying the whole output,
//! b = ∫∫ b_point(ρ, β − α) ρ dρ dα / (π R_c²), in polar coordinates centred on the observer.
//!
//! Outside the disk the azimuth is substituted by sin α = (R_c/D) sin τ, which removes the square-root
//! ends of the chord (a plain rule in α converges slowly there, or misses the city). Inside, α runs all
//! round and ρ from the observer to the edge, so the 1/ρ of the nearby elements is cancelled by the
//! area element ρ dρ. Both are split where the line of sight's ground track crosses the disk.

use crate::geometry::GroundCrossing;
use crate::integrand::DISK_ELEMENT_MIN_MISS_DISTANCE_KM;
use crate::methods::DiskRule;
use crate::quadrature::{GaussLegendre, Integral, integrate_adaptive};
use std::cell::Cell;
use std::f64::consts::{FRAC_PI_2, PI};

/// A disk city as the observer sees it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Disk {
    /// Ground distance from the observer to the centre, km.
    pub centre_distance_km: f64,
    /// Radius, km (> 0).
    pub radius_km: f64,
}

/// One piece of the outer (azimuthal) variable.
struct Outer {
    /// The observer is outside the disk (or on its edge): the variable is τ; inside, it is α.
    outside: bool,
    /// Breakpoints of the outer variable, increasing.
    breakpoints: Vec<f64>,
}

/// The elements under the line of sight's ground track are missed by it by only ρ |cos z| (ρ their
/// ground distance), so their line integrals peak like 1/√((α − β)² + cos² z) in the element
/// azimuth α: a ridge this wide (radians of α) on each side of the ground track gets pieces of its
/// own, so that a fixed rule resolves it near the horizon.
pub fn ridge_half_width(zenith: f64) -> f64 {
    4.0 * zenith.cos().abs()
}

/// Ridges wider than this (radians) are smooth on the scale of a piece and need no pieces of their own.
pub const RIDGE_MAX_HALF_WIDTH: f64 = 0.2;

/// Outside a narrow ridge the element integrals still fall like 1/|α − β| out to about
/// [`RIDGE_MAX_HALF_WIDTH`], which one piece of a fixed rule cannot follow over many decades: the
/// pieces beside the ridge end at [`RIDGE_MAX_HALF_WIDTH`] / ratio^k, k = 1 to
/// [`RIDGE_LADDER_STEPS`] (those wider than the ridge). Measured from inside the hard scene's home
/// town at the horizon (16 × 6 nodes): +7.5 % without the ladder, −0.33 % with it; its last step,
/// 4.9e-5 rad, already holds where the ridge's own width goes to zero (a fourth step changed
/// nothing).
pub const RIDGE_LADDER_RATIO: f64 = 16.0;

/// How many steps the ladder beside the ridge has (see [`RIDGE_LADDER_RATIO`]).
pub const RIDGE_LADDER_STEPS: i32 = 3;

/// The half-widths (radians of α) at which pieces end beside the line of sight's ground track:
/// the ridge's own and the ladder's steps wider than it; none when the ridge is smooth anyway.
pub fn ridge_offsets(zenith: f64) -> impl Iterator<Item = f64> {
    let ridge = ridge_half_width(zenith);
    let with_ridge = ridge < RIDGE_MAX_HALF_WIDTH;
    let ladder = ladder_steps().filter(move |&w| w > ridge);
    std::iter::once(ridge)
        .chain(ladder)
        .filter(move |_| with_ridge)
}

/// Every step of the ladder beside the ridge: [`RIDGE_MAX_HALF_WIDTH`] / ratio^k, k = 1 to
/// [`RIDGE_LADDER_STEPS`], radians of α.
fn ladder_steps() -> impl Iterator<Item = f64> {
    (1..=RIDGE_LADDER_STEPS).map(|k| RIDGE_MAX_HALF_WIDTH / RIDGE_LADDER_RATIO.powi(k))
}

/// The half-widths (radians of α) at which pieces end beside the ground track: the ridge's
/// ([`ridge_offsets`]), or, where the line of sight rises through the disk's ground near it
/// ([`Disk::crossing_near`]), the ridge's (at most [`RIDGE_MAX_HALF_WIDTH`]) and every step of the
/// ladder: there the inner integral peaks like log |α − β| over every scale down to the element
/// floor, at any zenith angle and inside the ridge too (measured at the hard scene's ridge town,
/// its ground crossed at 89.63°: 16 × 12 nodes +2.8e-4 with the ridge's pieces only, −5e-6 with
/// the ladder).
fn azimuth_offsets(zenith: f64, crossing: bool) -> Vec<f64> {
    if !crossing {
        return ridge_offsets(zenith).collect();
    }
    let ridge = ridge_half_width(zenith).min(RIDGE_MAX_HALF_WIDTH);
    std::iter::once(ridge).chain(ladder_steps()).collect()
}

/// A crossing this many radii or less from the disk's centre gets the crossing's pieces: further
/// off, the elements nearest it are at least a radius from the line of sight, and its peak is
/// smooth across the disk.
pub const CROSSING_NEAR_RADII: f64 = 2.0;

/// How the radial variable of one chord is integrated: in one clustered piece, or, beside a ground
/// crossing, through the peak of the elements nearest it.
#[derive(Debug, Clone, Copy)]
enum Radial {
    /// ρ over [ρ1, ρ2] through the clustering map.
    Plain { rho1: f64, rho2: f64 },
    /// Piece k: ρ = centre + widths[k] · sinh s for s over spans[k], each through the clustering
    /// map: the elements' integrals fall like 1 / √((ρ − centre)² + width²) on each side of the
    /// centre, which is flat in s.
    Peak {
        centre_km: f64,
        widths_km: [f64; 2],
        spans: [[f64; 2]; 2],
    },
}

impl Radial {
    /// The chord [ρ1, ρ2] at element azimuth α, the line of sight at relative azimuth β rising
    /// through the ground at `crossing` (if near the disk).
    fn new(
        [rho1, rho2]: [f64; 2],
        alpha: f64,
        beta: f64,
        crossing: Option<GroundCrossing>,
    ) -> Self {
        let plain = Radial::Plain { rho1, rho2 };
        let Some(c) = crossing else {
            return plain;
        };
        // δ: the elements' azimuth from the ground track. The chord passes nearest the crossing at
        // ρ = ρ_c cos δ, |δ| ρ_c from it. Nearer the observer the line of sight is below the
        // elements' ground up to the crossing, so their integrals go like 1 / (distance to the
        // crossing): that half-width. Beyond it they see the line pass over them, missed by
        // √((ρ_c sin δ)² + (x sin e)²) at x beyond the centre (e the elevation there): that
        // half-width, 1 / sin e times longer (a grazing line of sight runs low over the ground).
        let (sin_d, cos_d) = crate::direction::wrap_angle(beta - alpha).sin_cos();
        if cos_d <= 0.0 {
            return plain;
        }
        let centre_km = c.distance_km * cos_d;
        let near_km = (c.distance_km * sin_d.abs()).max(DISK_ELEMENT_MIN_MISS_DISTANCE_KM);
        let beyond_km = near_km / c.sin_elevation;
        let span = |width: f64| {
            let s_of = |rho: f64| ((rho - centre_km) / width).asinh();
            [s_of(rho1), s_of(rho2)]
        };
        let halves = |[a, b]: [f64; 2]| [[a, 0.5 * (a + b)], [0.5 * (a + b), b]];
        let (widths_km, spans) = if centre_km <= rho1 {
            ([beyond_km; 2], halves(span(beyond_km)))
        } else if centre_km >= rho2 {
            ([near_km; 2], halves(span(near_km)))
        } else {
            (
                [near_km, beyond_km],
                [[span(near_km)[0], 0.0], [0.0, span(beyond_km)[1]]],
            )
        };
        Radial::Peak {
            centre_km,
            widths_km,
            spans,
        }
    }

    /// How many pieces the radial variable has.
    fn pieces(&self) -> usize {
        match self {
            Radial::Plain { .. } => 1,
            Radial::Peak { .. } => 2,
        }
    }

    /// ρ and dρ/dv at v ∈ [0, 1] of piece `k`.
    fn point(&self, k: usize, v: f64) -> (f64, f64) {
        match *self {
            Radial::Plain { rho1, rho2 } => clustered_point(rho1, rho2, v),
            Radial::Peak {
                centre_km,
                widths_km,
                spans,
            } => {
                let (s, ds_dv) = clustered_point(spans[k][0], spans[k][1], v);
                let rho = (centre_km + widths_km[k] * s.sinh()).max(0.0);
                (rho, widths_km[k] * s.cosh() * ds_dv)
            }
        }
    }
}

impl Disk {
    /// `crossing` if it lies within [`CROSSING_NEAR_RADII`] radii of the disk's centre, the line
    /// of sight at relative azimuth `beta`.
    pub fn crossing_near(
        &self,
        beta: f64,
        crossing: Option<GroundCrossing>,
    ) -> Option<GroundCrossing> {
        let (d, r) = (self.centre_distance_km, self.radius_km);
        crossing.filter(|c| {
            let rho = c.distance_km;
            let half = (0.5 * beta).sin();
            let from_centre_sq = (rho - d) * (rho - d) + 4.0 * rho * d * half * half;
            from_centre_sq < (CROSSING_NEAR_RADII * r).powi(2)
        })
    }

    fn outer(&self, beta: f64, zenith: f64, near_crossing: bool) -> Outer {
        let (d, r) = (self.centre_distance_km, self.radius_km);
        if d >= r {
            let mut points = vec![-FRAC_PI_2, 0.0, FRAC_PI_2];
            let s = d * beta.sin() / r;
            if beta.cos() > 0.0 && s.abs() < 1.0 {
                let crossing = s.asin();
                points.push(crossing);
                // dτ/dα at the crossing turns widths in α into ones in τ.
                let dtau_dalpha = beta.cos() * d / (r * crossing.cos()).max(1e-12);
                for width in azimuth_offsets(zenith, near_crossing) {
                    let width = width * dtau_dalpha;
                    points.extend([crossing - width, crossing + width]);
                }
            }
            points.retain(|t| t.abs() <= FRAC_PI_2);
            points.sort_by(f64::total_cmp);
            points.dedup();
            Outer {
                outside: true,
                breakpoints: points,
            }
        } else {
            let mut points = vec![-PI, -FRAC_PI_2, 0.0, FRAC_PI_2, PI];
            let b = crate::direction::wrap_angle(beta);
            points.push(b);
            for width in azimuth_offsets(zenith, near_crossing) {
                points.extend([b - width, b + width]);
            }
            points.retain(|t| t.abs() <= PI);
            points.sort_by(f64::total_cmp);
            points.dedup();
            Outer {
                outside: false,
                breakpoints: points,
            }
        }
    }

    /// For outer variable t: the element azimuth α, dα/dt and the radial range [ρ1, ρ2].
    fn chord(&self, outside: bool, t: f64) -> (f64, f64, f64, f64) {
        let (d, r) = (self.centre_distance_km, self.radius_km);
        if outside {
            let sin_alpha = (r / d) * t.sin();
            let alpha = sin_alpha.clamp(-1.0, 1.0).asin();
            let cos_alpha = alpha.cos();
            let half_chord = r * t.cos();
            let dalpha = if cos_alpha > 0.0 {
                (r / d) * t.cos() / cos_alpha
            } else {
                0.0
            };
            let mid = d * cos_alpha;
            (alpha, dalpha, (mid - half_chord).max(0.0), mid + half_chord)
        } else {
            let (s, c) = t.sin_cos();
            let edge = d * c + (r * r - d * d * s * s).max(0.0).sqrt();
            (t, 1.0, 0.0, edge)
        }
    }

    /// The disk integral of `point(ρ, α)` (an element's line integral at ground distance ρ and
    /// azimuth offset α from the centre) by nested adaptive Gauss–Kronrod, to `rel_tol`; the line
    /// of sight rises through the city's ground at `crossing`, if anywhere.
    pub fn integrate_adaptive(
        &self,
        beta: f64,
        zenith: f64,
        rel_tol: f64,
        crossing: Option<GroundCrossing>,
        point: &dyn Fn(f64, f64) -> Integral,
    ) -> Integral {
        let crossing = self.crossing_near(beta, crossing);
        // The crossing's ladder too: without it the outer error estimate misses the grazing
        // crossing's narrow peak in α (the hard scene's ridge town at 89.66°: 1.07e-4 high at
        // rel_tol 1e-5 and 1e-6, right at 1e-7); with it 1e-5 is right, at up to six times the
        // evaluations (measured).
        let outer = self.outer(beta, zenith, crossing.is_some());
        let evaluations = Cell::new(0u64);
        let worst_inner = Cell::new(0.0f64);
        let inner_tol = 0.25 * rel_tol;
        // Piece k of the outer variable is [k, k + 1] of s, through the clustering map of the
        // fixed rule (`clustered_point`): the peaks at the pieces' ends (log |α − β| at the
        // ground track, ρ log ρ at the observer) become smooth in s, which the panels need
        // far fewer bisections to resolve (at the horizon inside a disk, where the elements under
        // the ground track have no floor to stop at, they would need tens of millions of
        // evaluations otherwise).
        let pieces = &outer.breakpoints;
        let unit_points: Vec<f64> = (0..pieces.len()).map(|k| k as f64).collect();
        let result = integrate_adaptive(&unit_points, 0.5 * rel_tol, 0.0, 2000, |s| {
            let k = (s.floor() as usize).min(pieces.len() - 2);
            let (t, dt_ds) = clustered_point(pieces[k], pieces[k + 1], s - k as f64);
            let (alpha, dalpha, rho1, rho2) = self.chord(outer.outside, t);
            if dalpha == 0.0 || rho2 <= rho1 || dt_ds == 0.0 {
                return 0.0;
            }
            let radial = Radial::new([rho1, rho2], alpha, beta, crossing);
            // The pieces' ends in v: one or two pieces.
            let radial_points = &[0.0, 1.0, 2.0][..=radial.pieces()];
            let inner = integrate_adaptive(radial_points, inner_tol, 0.0, 2000, |v| {
                let k = (v.floor() as usize).min(radial.pieces() - 1);
                let (rho, drho_dv) = radial.point(k, v - k as f64);
                let p = point(rho, alpha);
                evaluations.set(evaluations.get() + p.evaluations);
                if p.value != 0.0 && p.error.is_finite() {
                    worst_inner.set(worst_inner.get().max(p.error / p.value.abs()));
                }
                p.value * rho * drho_dv
            });
            if inner.value != 0.0 {
                worst_inner.set(worst_inner.get().max(inner.error / inner.value.abs()));
            }
            inner.value * dalpha * dt_ds
        });
        let norm = 1.0 / (PI * self.radius_km * self.radius_km);
        let value = result.value * norm;
        Integral {
            value,
            error: result.error * norm + 2.0 * worst_inner.get() * value.abs(),
            evaluations: evaluations.get(),
        }
    }

    /// The disk integral with a fixed Gauss–Legendre rule (used by the sampling methods). Every
    /// piece is mapped by x = a + (b − a)(3t² − 2t³), which clusters the nodes at its ends: the
    /// pieces end where the line of sight's ground track crosses (where the elements' integrals peak
    /// like log |α − β| near the horizon) and at the observer (ρ log ρ), and the map's vanishing
    /// derivative there tames both, so that the rule's result varies smoothly with the direction.
    /// Where the line of sight rises through the city's ground near the disk (`crossing`), each
    /// chord is integrated through that peak ([`Radial`]) and the azimuth pieces beside the ground
    /// track get the ladder.
    pub fn integrate_fixed(
        &self,
        beta: f64,
        zenith: f64,
        rule: DiskRule,
        crossing: Option<GroundCrossing>,
        point: &dyn Fn(f64, f64) -> Integral,
    ) -> Integral {
        let crossing = self.crossing_near(beta, crossing);
        let outer = self.outer(beta, zenith, crossing.is_some());
        let gl_outer = GaussLegendre::of_order(rule.azimuth_nodes);
        let gl_inner = GaussLegendre::of_order(rule.radial_nodes);
        let mut evaluations = 0u64;
        let mut total = 0.0;
        for w in outer.breakpoints.windows(2) {
            total += clustered(gl_outer, w[0], w[1], &mut |t| {
                let (alpha, dalpha, rho1, rho2) = self.chord(outer.outside, t);
                if dalpha == 0.0 || rho2 <= rho1 {
                    return 0.0;
                }
                let radial = Radial::new([rho1, rho2], alpha, beta, crossing);
                let mut inner = 0.0;
                for k in 0..radial.pieces() {
                    inner += gl_inner.integrate(0.0, 1.0, |v| {
                        let (rho, drho_dv) = radial.point(k, v);
                        let p = point(rho, alpha);
                        evaluations += p.evaluations;
                        p.value * rho * drho_dv
                    });
                }
                inner * dalpha
            });
        }
        Integral {
            value: total / (PI * self.radius_km * self.radius_km),
            error: f64::NAN,
            evaluations,
        }
    }
}

/// The map x = a + (b − a)(3t² − 2t³) of t ∈ [0, 1] onto [a, b], which clusters points at both
/// ends: x and dx/dt.
fn clustered_point(a: f64, b: f64, t: f64) -> (f64, f64) {
    let span = b - a;
    (
        a + span * t * t * (3.0 - 2.0 * t),
        span * 6.0 * t * (1.0 - t),
    )
}

/// ∫_a^b f with `rule` after the map of [`clustered_point`].
fn clustered(rule: &GaussLegendre, a: f64, b: f64, f: &mut dyn FnMut(f64) -> f64) -> f64 {
    rule.integrate(0.0, 1.0, |t| {
        let (x, dx_dt) = clustered_point(a, b, t);
        f(x) * dx_dt
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit(_rho: f64, _alpha: f64) -> Integral {
        Integral {
            value: 1.0,
            error: 0.0,
            evaluations: 1,
        }
    }

    #[test]
    fn the_disk_weights_integrate_to_one_inside_outside_and_on_the_edge() {
        for &(d, beta) in &[
            (10.0, 0.3),
            (5.0, 1.0),
            (2.0, -2.0),
            (0.0, 0.0),
            (5.0 + 1e-9, 0.1),
        ] {
            let disk = Disk {
                centre_distance_km: d,
                radius_km: 5.0,
            };
            // Looking up (no ridge pieces) and near the horizon (with them).
            for zenith in [0.3, 1.56] {
                let a = disk.integrate_adaptive(beta, zenith, 1e-10, None, &unit);
                assert!((a.value - 1.0).abs() < 1e-8, "adaptive d={d}: {}", a.value);
                let f = disk.integrate_fixed(
                    beta,
                    zenith,
                    DiskRule {
                        azimuth_nodes: 8,
                        radial_nodes: 4,
                    },
                    None,
                    &unit,
                );
                assert!((f.value - 1.0).abs() < 1e-6, "fixed d={d}: {}", f.value);
            }
        }
    }

    #[test]
    fn the_disk_mean_of_the_distance_squared_is_d2_plus_r2_over_2() {
        // ⟨ρ²⟩ over a disk of radius r at distance d from the origin = d² + r²/2.
        let sq = |rho: f64, _alpha: f64| Integral {
            value: rho * rho,
            error: 0.0,
            evaluations: 1,
        };
        for &d in &[0.0, 3.0, 5.0, 12.0] {
            let disk = Disk {
                centre_distance_km: d,
                radius_km: 5.0,
            };
            let a = disk.integrate_adaptive(0.4, 1.5, 1e-10, None, &sq);
            assert!(
                (a.value - (d * d + 12.5)).abs() < 1e-7 * (d * d + 12.5),
                "d={d}: {}",
                a.value
            );
        }
    }
}
