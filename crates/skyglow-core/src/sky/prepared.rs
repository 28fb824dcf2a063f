//! One city prepared for evaluation: its bearing, emission, coefficients and optics under a set of
//! effects. The render plan probes with prepared cities and a `Sky` holds them, so both depend on
//! this module and neither on the other's construction.

use crate::scene::{City, CityOutput, Scene};
use skyglow_model::atmosphere::Coefficients;
use skyglow_model::disk::Disk;
use skyglow_model::emission::Emission;
use skyglow_model::extinction::ColumnRule;
use skyglow_model::geometry::{Earth, ElementPosition, GroundCrossing, ground_crossing};
use skyglow_model::integrand::{
    DISK_ELEMENT_MIN_MISS_DISTANCE_KM, LineIntegrand, MIN_MISS_DISTANCE_KM, ObserverLeg, Optics,
};
use skyglow_model::methods::{LineContext, Method, line_integral};
use skyglow_model::quadrature::Integral;
use skyglow_model::{Direction, wrap_angle};

/// The effects a city is prepared with (the plan's decisions, or a probe's variant).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Effects {
    /// Aerosol scattering.
    pub aerosol_scattering: bool,
    /// Double scattering.
    pub double_scattering: bool,
    /// A curved Earth.
    pub earth_curvature: bool,
}

/// One city, ready to be evaluated.
#[derive(Debug, Clone, PartialEq)]
pub struct PreparedCity {
    /// Its name.
    pub name: String,
    /// Azimuth from the observer, radians clockwise from north.
    pub azimuth_rad: f64,
    /// Ground distance of its centre, km.
    pub distance_km: f64,
    /// Height of the observer above the city's ground, km.
    pub observer_height_km: f64,
    /// Disk radius when it is integrated as a disk.
    pub disk_radius_km: Option<f64>,
    /// Its optics: emission, coefficients and the effects in use.
    pub optics: Optics,
}

impl PreparedCity {
    /// `city` of `scene` prepared with `effects`, integrated as a disk of its radius when
    /// `as_disk`, else as a point.
    pub fn new(scene: &Scene, city: &City, effects: Effects, as_disk: bool) -> PreparedCity {
        let atmosphere = &scene.atmosphere;
        let bearing = scene.bearing(city);
        let f = city.f.unwrap_or(scene.emission.f);
        let g = city.g.unwrap_or(scene.emission.g);
        let emission = match city.output {
            CityOutput::Population { population } => {
                let lumens = city
                    .lumens_per_person
                    .unwrap_or(scene.emission.lumens_per_person);
                Emission::from_total_output(lumens * population, f, g)
            }
            CityOutput::UpwardFlux { upward_flux_lm } => {
                Emission::from_upward_flux(upward_flux_lm, f, g).unwrap_or(Emission {
                    lambertian_cd: 0.0,
                    psi4_cd: 0.0,
                })
            }
        };
        let earth = if effects.earth_curvature {
            Earth::Curved {
                sphere_radius_km: atmosphere.earth_radius_km + city.altitude_km,
            }
        } else {
            Earth::Flat
        };
        let optics = Optics {
            emission,
            coefficients: atmosphere.coefficients_at(city.altitude_km, effects.aerosol_scattering),
            aerosol_phase: atmosphere.aerosol_phase,
            double_scattering: effects.double_scattering,
            earth,
            column_rule: ColumnRule::REFERENCE,
            flat_top_km: atmosphere.flat_earth_top_km,
            min_miss_distance_km: if as_disk {
                DISK_ELEMENT_MIN_MISS_DISTANCE_KM
            } else {
                MIN_MISS_DISTANCE_KM
            },
        };
        PreparedCity {
            name: city.name.clone(),
            azimuth_rad: bearing.azimuth_rad,
            distance_km: bearing.distance_km,
            observer_height_km: scene.observer.altitude_km - city.altitude_km,
            disk_radius_km: as_disk.then_some(city.radius_km),
            optics,
        }
    }

    /// This city with its ground moved so that the observer is `observer_height_km` above it
    /// (the observer stays where it is): the coefficients at the new ground and, on a curved
    /// Earth, the sphere through it.
    pub(crate) fn with_observer_height(&self, observer_height_km: f64) -> PreparedCity {
        let raised_km = self.observer_height_km - observer_height_km;
        let earth = match self.optics.earth {
            Earth::Flat => Earth::Flat,
            Earth::Curved { sphere_radius_km } => Earth::Curved {
                sphere_radius_km: sphere_radius_km + raised_km,
            },
        };
        PreparedCity {
            observer_height_km,
            optics: Optics {
                coefficients: self.optics.coefficients.at_ground_raised_by(raised_km),
                earth,
                ..self.optics
            },
            ..self.clone()
        }
    }

    /// The element at the city's centre.
    pub fn centre(&self) -> ElementPosition {
        ElementPosition {
            distance_km: self.distance_km,
            observer_height_km: self.observer_height_km,
        }
    }

    /// This city's line (or disk) integral in direction `dir`, cd km⁻².
    pub fn integral(&self, dir: Direction, method: &Method) -> Integral {
        if !dir.is_above_horizon() {
            return Integral::default();
        }
        let zenith = dir.zenith_rad;
        let beta = wrap_angle(dir.azimuth_rad - self.azimuth_rad);
        match self.disk() {
            // The centre element at relative azimuth 0, wrapped again as a disk's elements are
            // (wrap_angle moves an angle by an ulp; `integral_lanes` relies on these bits).
            None => self.element_integral(zenith, wrap_angle(beta - 0.0), self.distance_km, method),
            Some(disk) => {
                // Every element is seen along the same line of sight: one observer's leg.
                let leg = self.observer_leg(zenith);
                let element = |rho: f64, alpha: f64| {
                    let beta_element = wrap_angle(beta - alpha);
                    self.element_integral_along(zenith, beta_element, rho, method, leg.as_ref())
                };
                let crossing = self.ground_crossing(zenith);
                match method {
                    Method::Reference(p) => {
                        disk.integrate_adaptive(beta, zenith, p.rel_tol, crossing, &element)
                    }
                    other => {
                        disk.integrate_fixed(beta, zenith, other.disk_rule(), crossing, &element)
                    }
                }
            }
        }
    }

    /// Where the line of sight at `zenith` (radians) rises through this city's ground, if the
    /// city is above the observer.
    pub fn ground_crossing(&self, zenith: f64) -> Option<GroundCrossing> {
        ground_crossing(zenith, self.observer_height_km, self.optics.earth)
    }

    /// The observer's leg of this city's lines of sight at `zenith` (radians), for the many
    /// elements seen along one ([`ObserverLeg`]); `None` on a flat Earth.
    pub fn observer_leg(&self, zenith: f64) -> Option<ObserverLeg> {
        ObserverLeg::new(&self.optics, self.observer_height_km, zenith)
    }

    /// [`PreparedCity::integral`] at several wavelengths at once, into `out`: `lanes[n]` are
    /// this city's coefficients at a colour render's node n (the same city prepared in that
    /// node's scene). A point city under the fast method's direct rule shares one walk along the
    /// line of sight between them ([`skyglow_model::methods::fast::direct_rule`]); a disk, or another
    /// method, is integrated lane by lane. Returns the integrand evaluations.
    pub fn integral_lanes(
        &self,
        dir: Direction,
        method: &Method,
        lanes: &[Coefficients],
        out: &mut [f64],
    ) -> u64 {
        out.fill(0.0);
        if !dir.is_above_horizon() {
            return 0;
        }
        let rule = match method {
            Method::Fast(p) if self.disk_radius_km.is_none() => p.rule(),
            _ => {
                let mut evaluations = 0;
                for (o, c) in out.iter_mut().zip(lanes) {
                    let mut city = self.clone();
                    city.optics.coefficients = *c;
                    let r = city.integral(dir, method);
                    *o = r.value;
                    evaluations += r.evaluations;
                }
                return evaluations;
            }
        };
        // The relative azimuth as `integral`'s element at the centre has it (wrapped twice), so
        // that every lane gets the value `integral` gives it, to the bit.
        let beta = wrap_angle(wrap_angle(dir.azimuth_rad - self.azimuth_rad) - 0.0);
        let integrand = LineIntegrand::new(&self.optics, dir.zenith_rad, beta, self.centre());
        skyglow_model::methods::fast::direct_rule(
            &integrand,
            rule,
            out,
            |u, v| integrand.values(u, lanes, v),
            |upper, b| integrand.tail_bounds(upper, lanes, b),
        )
    }

    /// The disk this city is integrated over, if it is extended.
    pub fn disk(&self) -> Option<Disk> {
        self.disk_radius_km.map(|radius_km| Disk {
            centre_distance_km: self.distance_km,
            radius_km,
        })
    }

    /// A disk city the observer stands in (or on the edge of).
    pub(crate) fn holds_observer(&self) -> bool {
        self.disk_radius_km.is_some_and(|r| self.distance_km <= r)
    }

    /// The line integral (cd km⁻² per unit of the city's output) of one element of this city at
    /// ground distance `rho_km`, seen at relative azimuth `beta_element` (radians) and `zenith`.
    pub fn element_integral(
        &self,
        zenith: f64,
        beta_element: f64,
        rho_km: f64,
        method: &Method,
    ) -> Integral {
        self.element_integral_along(zenith, beta_element, rho_km, method, None)
    }

    /// [`PreparedCity::element_integral`] with the observer's columns from `leg` (this city's
    /// [`PreparedCity::observer_leg`] at `zenith`).
    pub(crate) fn element_integral_along(
        &self,
        zenith: f64,
        beta_element: f64,
        rho_km: f64,
        method: &Method,
        leg: Option<&ObserverLeg>,
    ) -> Integral {
        let position = ElementPosition {
            distance_km: rho_km,
            observer_height_km: self.observer_height_km,
        };
        let integrand =
            LineIntegrand::new(&self.optics, zenith, beta_element, position).with_observer_leg(leg);
        let context = LineContext {
            zenith,
            beta: beta_element,
            position,
        };
        line_integral(method, &integrand, &context)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyglow_model::atmosphere::KReference;

    #[test]
    fn a_city_moved_to_another_ground_is_the_city_prepared_there() {
        let effects = Effects {
            aerosol_scattering: true,
            double_scattering: true,
            earth_curvature: true,
        };
        for (reference, curved) in [
            (KReference::SeaLevel, true),
            (KReference::City, true),
            (KReference::SeaLevel, false),
        ] {
            let mut scene = Scene::default();
            scene.atmosphere.k_reference = reference;
            scene.observer.altitude_km = 2.1;
            let effects = Effects {
                earth_curvature: curved,
                ..effects
            };
            let town = |altitude_km: f64| {
                let city = City::point("t", 40.0, 30.0, 2e4).with_altitude(altitude_km);
                PreparedCity::new(&scene, &city, effects, false)
            };
            let (moved, there) = (town(0.4).with_observer_height(2.1 - 1.3), town(1.3));
            let close = |a: f64, b: f64| (a - b).abs() <= 1e-12 * b.abs().max(1e-300);
            let (m, t) = (moved.optics.coefficients, there.optics.coefficients);
            assert!(close(moved.observer_height_km, there.observer_height_km));
            assert!(close(m.molecular_per_km, t.molecular_per_km), "{m:?} {t:?}");
            assert!(close(
                m.aerosol_scattering_per_km,
                t.aerosol_scattering_per_km
            ));
            assert!(close(
                m.aerosol_extinction_per_km,
                t.aerosol_extinction_per_km
            ));
            match (moved.optics.earth, there.optics.earth) {
                (
                    Earth::Curved {
                        sphere_radius_km: a,
                    },
                    Earth::Curved {
                        sphere_radius_km: b,
                    },
                ) => {
                    assert!(close(a, b))
                }
                (a, b) => assert_eq!(a, b),
            }
            let dir = Direction::from_degrees(85.0, 36.0);
            let method = Method::from_name("fast").expect("fast");
            let (a, b) = (moved.integral(dir, &method), there.integral(dir, &method));
            assert!(close(a.value, b.value) || (a.value - b.value).abs() <= 1e-9 * b.value);
        }
    }
}

/// The observer leg's series (`skyglow_model::integrand::ObserverLeg`) against the exact columns of
/// prepared cities.
#[cfg(test)]
mod observer_leg_tests {
    use super::{Effects, PreparedCity};
    use crate::scene::Scene;

    #[test]
    fn the_observer_leg_series_reproduces_the_observer_columns() {
        let effects = Effects {
            aerosol_scattering: true,
            double_scattering: true,
            earth_curvature: true,
        };
        let mut scene = Scene::hard();
        for k in [0.0, 1.0, 5.0] {
            scene.atmosphere.k = k;
            // The ridge town stands 0.4 km above the observer: the leg starts below its ground.
            for city in [&scene.cities[0], &scene.cities[3]] {
                let c = PreparedCity::new(&scene, city, effects, true);
                for zenith_deg in [0.0, 30.0, 70.0, 85.0, 89.0, 89.9, 89.999, 90.0, 95.0] {
                    let zenith = f64::to_radians(zenith_deg);
                    let leg = c.observer_leg(zenith).expect("a curved Earth");
                    let exact = |u: f64| c.optics.columns(c.observer_height_km, u, zenith.cos());
                    let whole = exact(1e5);
                    for i in 0..=90 {
                        let u = 1e-5 * 10f64.powf(i as f64 / 10.0);
                        let (m, a) = leg.columns(u);
                        let (m0, a0) = exact(u);
                        // Optical depths are coefficient × column: what counts is the error
                        // against the whole leg's column (and at short range against the column).
                        let ok = |got: f64, want: f64, whole: f64| {
                            (got - want).abs() <= 1e-10 * whole.min(1e3 * want) + 1e-300
                        };
                        assert!(
                            ok(m, m0, whole.0) && ok(a, a0, whole.1),
                            "K {k}, z {zenith_deg}, u {u}: ({m}, {a}) against ({m0}, {a0})"
                        );
                    }
                }
            }
        }
        // A flat Earth has closed-form columns and no leg.
        let flat = Scene::default();
        let c = PreparedCity::new(
            &flat,
            &flat.cities[0],
            Effects {
                earth_curvature: false,
                ..effects
            },
            false,
        );
        assert!(c.observer_leg(1.0).is_none());
    }
}
