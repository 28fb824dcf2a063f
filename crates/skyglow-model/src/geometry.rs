//! Geometry of one line of sight against one city element (docs/model.md sections 3 and 4).
//!
//! Everything is written relative to the city element X, so that no large coordinate is ever
//! subtracted from another: the miss distance s_min and the closest-approach abscissa u* give
//! s² = s_min² + (u − u*)² exactly, and s cos ψ is linear in u. The same formulation keeps f32 (the
//! GPU) accurate.

use std::f64::consts::FRAC_PI_2;

/// The shape of the ground.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Earth {
    /// Flat Earth (Garstang 1986): the city's ground is the plane z = 0.
    Flat,
    /// Curved Earth (Garstang 1989): the city lies on a sphere of this radius (Earth radius plus the
    /// city's altitude), km.
    Curved {
        /// Radius of the sphere through the city, km.
        sphere_radius_km: f64,
    },
}

/// Where a city element is, seen from the observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ElementPosition {
    /// Ground distance D from the observer to the element, km (arc length on a curved Earth).
    pub distance_km: f64,
    /// Height A of the observer above the element's ground plane or sphere, km (may be negative).
    pub observer_height_km: f64,
}

/// One line of sight (zenith angle z, azimuth β relative to the element) against one element:
/// the quantities that do not depend on the distance u along the line.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SightLine {
    /// cos z of the line of sight at the observer.
    pub cos_zenith: f64,
    /// Height A of the observer above the element's ground, km.
    pub observer_height_km: f64,
    /// Radius of the sphere through the element, km; `None` on a flat Earth.
    pub sphere_radius_km: Option<f64>,
    /// Straight-line distance l from the observer to the element, km.
    pub element_distance_km: f64,
    /// u* = l cos θ: distance along the line of sight of the closest approach to the element, km
    /// (negative when the element is behind the observer).
    pub closest_approach_km: f64,
    /// s_min = l sin θ: the distance of the line of sight from the element at closest approach, km.
    pub miss_distance_km: f64,
    /// d(s cos ψ)/du: how fast the line of sight rises above the element's horizon plane.
    pub rise_per_km: f64,
    /// s cos ψ at u = 0: the observer's height above the element's horizon plane, km.
    pub plane_height_km: f64,
    /// u0: where the line of sight rises above the element's horizon plane, km (docs/model.md 4, u0 rules).
    pub start_km: f64,
    /// False when the line of sight never rises above the element's horizon plane: no light at all.
    pub visible: bool,
}

/// The geometry at one point Q on the line of sight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointGeometry {
    /// Distance s from the element X to Q, km.
    pub s_km: f64,
    /// Height h of Q above the element's ground plane or sphere, km.
    pub height_km: f64,
    /// Emission zenith angle ψ of the ray X→Q at X, radians.
    pub psi: f64,
    /// cos ψ.
    pub cos_psi: f64,
    /// Scattering angle ω at Q between X→Q and Q→O, radians (0 = forward).
    pub omega: f64,
    /// cos ω.
    pub cos_omega: f64,
}

impl SightLine {
    /// The line of sight of zenith angle `zenith` and azimuth `beta` (radians, measured from the
    /// vertical plane through the observer and the element) against an element at `position`.
    pub fn new(zenith: f64, beta: f64, position: ElementPosition, earth: Earth) -> Self {
        let (sin_z, cos_z) = zenith.sin_cos();
        let (sin_b, cos_b) = beta.sin_cos();
        let v = [sin_z * cos_b, sin_z * sin_b, cos_z];
        let d = position.distance_km;
        let a = position.observer_height_km;
        // Observer minus element (O − X), and the local vertical n at X, in a frame where X lies
        // towards +x from O.
        let (ox, n, sphere_radius_km) = match earth {
            Earth::Flat => ([-d, 0.0, a], [0.0, 0.0, 1.0], None),
            Earth::Curved {
                sphere_radius_km: r,
            } => {
                let chi = d / r;
                let (sin_chi, cos_chi) = chi.sin_cos();
                let half = (0.5 * chi).sin();
                let sag = 2.0 * r * half * half; // R (1 − cos χ), computed without cancellation
                (
                    [-r * sin_chi, 0.0, a + sag],
                    [sin_chi, 0.0, cos_chi],
                    Some(r),
                )
            }
        };
        let closest_approach_km = -(ox[0] * v[0] + ox[1] * v[1] + ox[2] * v[2]);
        let cross = [
            ox[1] * v[2] - ox[2] * v[1],
            ox[2] * v[0] - ox[0] * v[2],
            ox[0] * v[1] - ox[1] * v[0],
        ];
        let miss_distance_km =
            (cross[0] * cross[0] + cross[1] * cross[1] + cross[2] * cross[2]).sqrt();
        let element_distance_km = (ox[0] * ox[0] + ox[1] * ox[1] + ox[2] * ox[2]).sqrt();
        let rise_per_km = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        // (O − X)·n: the observer's height above the element's horizon plane,
        // = (R + A) cos χ − R = A cos χ − R (1 − cos χ) on a curved Earth, without cancellation.
        let plane_height_km = match earth {
            Earth::Flat => a,
            Earth::Curved {
                sphere_radius_km: r,
            } => {
                let chi = d / r;
                let half = (0.5 * chi).sin();
                a * chi.cos() - 2.0 * r * half * half
            }
        };
        let (start_km, visible) = if plane_height_km >= 0.0 {
            (0.0, true)
        } else if rise_per_km > 0.0 {
            (-plane_height_km / rise_per_km, true)
        } else {
            (0.0, false)
        };
        SightLine {
            cos_zenith: cos_z,
            observer_height_km: a,
            sphere_radius_km,
            element_distance_km,
            closest_approach_km,
            miss_distance_km,
            rise_per_km,
            plane_height_km,
            start_km,
            visible,
        }
    }

    /// Height of the point at distance u along the line of sight above the element's ground, km.
    #[inline]
    pub fn height_km(&self, u: f64) -> f64 {
        let a = self.observer_height_km;
        match self.sphere_radius_km {
            None => a + u * self.cos_zenith,
            Some(r) => {
                // |Q| − R with |Q|² = (R+A)² + u² + 2u(R+A) cos z, without cancellation.
                let ra = r + a;
                let q2 = ra * ra + u * u + 2.0 * u * ra * self.cos_zenith;
                (a * (2.0 * r + a) + u * u + 2.0 * u * ra * self.cos_zenith) / (q2.sqrt() + r)
            }
        }
    }

    /// Distance s from the element to the point at u, km: s² = s_min² + (u − u*)².
    #[inline]
    pub fn element_to_point_km(&self, u: f64) -> f64 {
        self.miss_distance_km.hypot(u - self.closest_approach_km)
    }

    /// The distance along the line of sight at which the scattering angle is `omega` (radians), km:
    /// u = u* − s_min cot ω (ω grows monotonically from θ at u = 0 to π at u = ∞).
    pub fn distance_at_scattering_angle(&self, omega: f64) -> f64 {
        self.closest_approach_km - self.miss_distance_km * (omega.cos() / omega.sin())
    }

    /// The geometry at distance u along the line of sight.
    #[inline]
    pub fn at(&self, u: f64) -> PointGeometry {
        let dx = u - self.closest_approach_km;
        let s = self.miss_distance_km.hypot(dx);
        let s_cos_psi = self.plane_height_km + u * self.rise_per_km;
        let s_sin_psi = ((s - s_cos_psi) * (s + s_cos_psi)).max(0.0).sqrt();
        let psi = s_sin_psi.atan2(s_cos_psi);
        let cos_psi = if s > 0.0 { s_cos_psi / s } else { 1.0 };
        let omega = self.miss_distance_km.atan2(-dx);
        let cos_omega = if s > 0.0 { -dx / s } else { 0.0 };
        let height_km = match self.sphere_radius_km {
            None => s_cos_psi,
            Some(_) => self.height_km(u),
        };
        PointGeometry {
            s_km: s,
            height_km,
            psi,
            cos_psi,
            omega,
            cos_omega,
        }
    }
}

/// Where a line of sight rises through the ground of a city above the observer.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GroundCrossing {
    /// Ground distance from the observer to the crossing, km (arc length on a curved Earth).
    pub distance_km: f64,
    /// Sine of the line of sight's elevation above the ground there.
    pub sin_elevation: f64,
}

/// Where the line of sight of zenith angle `zenith` (radians, at most π/2) from an observer at
/// `observer_height_km` above a city's ground (negative: the city is above it) rises through that
/// ground; `None` when the observer is not below it. The elements there are missed by next to
/// nothing: a disk's integrand has a point peak (like 1 / distance) at the crossing.
pub fn ground_crossing(
    zenith: f64,
    observer_height_km: f64,
    earth: Earth,
) -> Option<GroundCrossing> {
    let a = observer_height_km;
    if a >= 0.0 || zenith > FRAC_PI_2 {
        return None;
    }
    let (sin_z, cos_z) = zenith.sin_cos();
    let crossing = match earth {
        Earth::Flat => {
            let distance_km = -a * sin_z / cos_z;
            GroundCrossing {
                distance_km,
                sin_elevation: cos_z,
            }
        }
        Earth::Curved {
            sphere_radius_km: r,
        } => {
            // |O + u v| = r: u² + 2u (r + a) cos z + a (2r + a) = 0, its positive root written
            // without cancellation.
            let ra = r + a;
            let q = a * (2.0 * r + a);
            let b = ra * cos_z;
            let u = -q / (b + (b * b - q).sqrt());
            GroundCrossing {
                distance_km: r * (u * sin_z).atan2(ra + u * cos_z),
                sin_elevation: (u + b) / r,
            }
        }
    };
    (crossing.distance_km.is_finite() && crossing.sin_elevation > 0.0).then_some(crossing)
}

/// Whether ψ is above the element's horizontal (light can reach the point at all).
#[inline]
pub fn emits_towards(point: &PointGeometry) -> bool {
    point.cos_psi >= 0.0 && point.psi <= FRAC_PI_2
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
        [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
    }
    fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
        a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    }
    fn norm(a: [f64; 3]) -> f64 {
        dot(a, a).sqrt()
    }

    /// Explicit vector geometry (docs/model.md 4): S at the origin, O = (0,0,R+A), C = R(sin χ,0,cos χ).
    fn vector_geometry(z: f64, beta: f64, d: f64, a: f64, r: f64, u: f64) -> (f64, f64, f64, f64) {
        let chi = d / r;
        let o = [0.0, 0.0, r + a];
        let c = [r * chi.sin(), 0.0, r * chi.cos()];
        let n = [chi.sin(), 0.0, chi.cos()];
        let v = [z.sin() * beta.cos(), z.sin() * beta.sin(), z.cos()];
        let q = [o[0] + u * v[0], o[1] + u * v[1], o[2] + u * v[2]];
        let xq = sub(q, c);
        let s = norm(xq);
        let h = norm(q) - r;
        let cos_psi = dot(xq, n) / s;
        let cos_omega = -dot(xq, v) / s;
        (s, h, cos_psi, cos_omega)
    }

    #[test]
    fn curved_geometry_matches_explicit_vectors() {
        let r = 6367.0;
        for &(z, beta, d, a) in &[
            (0.3, 0.2, 20.0, 0.0),
            (1.4, -0.7, 150.0, 1.2),
            (1.55, 0.01, 50.0, 0.0),
            (0.9, 2.8, 5.0, 3.0),
        ] {
            let line = SightLine::new(
                z,
                beta,
                ElementPosition {
                    distance_km: d,
                    observer_height_km: a,
                },
                Earth::Curved {
                    sphere_radius_km: r,
                },
            );
            for &u in &[0.5, 3.0, 17.0, 120.0] {
                let (s, h, cp, co) = vector_geometry(z, beta, d, a, r, u);
                let p = line.at(u);
                assert!(
                    (p.s_km - s).abs() < 1e-9 * s.max(1.0),
                    "s {} vs {s}",
                    p.s_km
                );
                assert!((p.height_km - h).abs() < 1e-9, "h {} vs {h}", p.height_km);
                assert!(
                    (p.cos_psi - cp).abs() < 1e-9,
                    "cos psi {} vs {cp}",
                    p.cos_psi
                );
                assert!(
                    (p.cos_omega - co).abs() < 1e-9,
                    "cos omega {} vs {co}",
                    p.cos_omega
                );
            }
        }
    }

    #[test]
    fn flat_geometry_matches_garstang_1986_formulas() {
        let (z, beta, d, a) = (1.1f64, 0.4f64, 12.0f64, 0.7f64);
        let line = SightLine::new(
            z,
            beta,
            ElementPosition {
                distance_km: d,
                observer_height_km: a,
            },
            Earth::Flat,
        );
        let l = (d * d + a * a).sqrt();
        let cos_theta = (d * z.sin() * beta.cos() - a * z.cos()) / l;
        for &u in &[0.1, 4.0, 30.0] {
            let h = a + u * z.cos();
            let s = (u * u + l * l - 2.0 * u * l * cos_theta).sqrt();
            let cos_phi = (l - u * cos_theta) / s;
            let omega = cos_theta.acos() + cos_phi.acos();
            let p = line.at(u);
            assert!((p.s_km - s).abs() < 1e-12 * s);
            assert!((p.height_km - h).abs() < 1e-12);
            assert!((p.cos_psi - h / s).abs() < 1e-12);
            assert!((p.omega - omega).abs() < 1e-10);
        }
    }

    #[test]
    fn curved_geometry_tends_to_flat_as_the_radius_grows() {
        let pos = ElementPosition {
            distance_km: 30.0,
            observer_height_km: 0.5,
        };
        let flat = SightLine::new(1.2, 0.3, pos, Earth::Flat);
        let curved = SightLine::new(
            1.2,
            0.3,
            pos,
            Earth::Curved {
                sphere_radius_km: 1e9,
            },
        );
        for &u in &[1.0, 10.0, 50.0] {
            let (a, b) = (flat.at(u), curved.at(u));
            assert!((a.height_km - b.height_km).abs() < 1e-5);
            assert!((a.cos_psi - b.cos_psi).abs() < 1e-7);
        }
    }

    /// The line of sight passes through the element at its ground crossing, rising at the
    /// elevation found, on a flat and a curved Earth, from the zenith to the horizon.
    #[test]
    fn the_ground_crossing_lies_on_the_line_of_sight() {
        let curved = Earth::Curved {
            sphere_radius_km: 6371.5,
        };
        // (A flat Earth's horizontal line of sight never reaches the ground above it.)
        for (earth, last) in [(Earth::Flat, 89.63), (curved, 90.0)] {
            for zenith_deg in [0.0f64, 23.4, 60.0, 89.0, last] {
                let zenith = zenith_deg.to_radians();
                let a = -0.4;
                let c = ground_crossing(zenith, a, earth).expect("a crossing");
                let position = ElementPosition {
                    distance_km: c.distance_km,
                    observer_height_km: a,
                };
                let line = SightLine::new(zenith, 0.0, position, earth);
                assert!(
                    line.miss_distance_km < 1e-9,
                    "{earth:?} {zenith_deg}: {line:?}"
                );
                assert!((line.rise_per_km - c.sin_elevation).abs() < 1e-12);
            }
            assert_eq!(ground_crossing(0.3, 0.0, earth), None);
            assert_eq!(ground_crossing(0.3, 0.2, earth), None);
        }
    }

    #[test]
    fn u0_rules_follow_model_section_4() {
        let r = 6371.0;
        // A far city: the line of sight must first rise above its horizon plane.
        let pos = ElementPosition {
            distance_km: 300.0,
            observer_height_km: 0.0,
        };
        let towards = SightLine::new(
            1.5,
            0.0,
            pos,
            Earth::Curved {
                sphere_radius_km: r,
            },
        );
        assert!(towards.visible && towards.start_km > 0.0);
        let p = towards.at(towards.start_km);
        assert!(p.cos_psi.abs() < 1e-9);
        // Looking horizontally away from it, the line of sight never rises above that plane.
        let away = SightLine::new(
            std::f64::consts::FRAC_PI_2,
            std::f64::consts::PI,
            pos,
            Earth::Curved {
                sphere_radius_km: r,
            },
        );
        assert!(!away.visible);
        // An observer above the plane starts at u0 = 0.
        let high = SightLine::new(
            1.5,
            0.0,
            ElementPosition {
                distance_km: 10.0,
                observer_height_km: 1.0,
            },
            Earth::Curved {
                sphere_radius_km: r,
            },
        );
        assert_eq!(high.start_km, 0.0);
    }
}
