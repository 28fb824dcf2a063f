//! The render plan as data: which effects and which cities a render simulates, each decision
//! with its reason and an estimated error. The probing that makes the decisions is the planner's
//! (`crate::planner`); a `Sky` is prepared from a plan, and the EXR and `skyglow plan` show one.

use crate::scene::{EffectSetting, Scene};
use serde::Serialize;
use skyglow_model::Direction;

/// The share of the tolerance the plan's decisions may use together; the method gets the rest.
pub const PLAN_SHARE: f64 = 0.5;

/// The decision on one effect.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectDecision {
    /// Whether the effect is simulated.
    pub enabled: bool,
    /// Whether the scene forced it (true / false) rather than leaving it to the plan ("auto").
    pub forced: bool,
    /// Why.
    pub reason: String,
    /// Estimated relative error of the decision: the largest relative change of the total
    /// luminance over the probes that leaving the effect out makes (0 when it is simulated).
    pub estimated_error: f64,
}

/// How one city is simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum CityModel {
    /// A point source at the city's centre.
    Point,
    /// A uniform disk.
    Disk,
    /// Not simulated: its contribution is below its share of the tolerance.
    Culled,
}

/// The decision on one city.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CityDecision {
    /// The city's name.
    pub name: String,
    /// How it is simulated.
    pub model: CityModel,
    /// Why.
    pub reason: String,
    /// Estimated relative error of the decision on the total luminance (0 when simulated in full).
    pub estimated_error: f64,
}

/// Effects by name, in the order of the plan's JSON.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PlanEffects {
    /// Aerosol scattering and extinction.
    pub aerosol_scattering: EffectDecision,
    /// Garstang's double-scattering factor.
    pub double_scattering: EffectDecision,
    /// Curved-Earth geometry and optical depths.
    pub earth_curvature: EffectDecision,
    /// Disk integration of cities with a radius.
    pub extended_cities: EffectDecision,
}

/// The plan of a render.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RenderPlan {
    /// The target relative error the plan keeps to.
    pub tolerance: f64,
    /// The effects.
    pub effects: PlanEffects,
    /// One decision per city, in the scene's order.
    pub cities: Vec<CityDecision>,
    /// The relative change of the sky from the cities culled and the disks taken as points,
    /// together: the joint change the plan holds to its shares (at the probes), not the sum of the
    /// cities' own estimates, which over-counts it (3,000 towns at 200 to 1000 km: 1.03e-2 summed
    /// at a tolerance of 1e-2).
    pub cities_error: f64,
}

/// The directions a plan is made for.
#[derive(Debug, Clone, PartialEq)]
pub enum Views {
    /// The whole sky down to this zenith angle (radians): the pixel centres nearest the horizon.
    Hemisphere {
        /// Largest zenith angle rendered, radians.
        max_zenith_rad: f64,
    },
    /// These directions only (for example the one direction of `eval`).
    Directions(Vec<Direction>),
}

impl Views {
    /// The whole sky down to 89.9°.
    pub fn hemisphere() -> Self {
        Views::Hemisphere {
            max_zenith_rad: 89.9f64.to_radians(),
        }
    }
}

impl RenderPlan {
    /// The plan that takes the scene's effects literally, "auto" as on, every city simulated (disk
    /// cities as disks unless extended cities are off). Reference renders and the plan's own probes
    /// use it.
    pub fn fixed(scene: &Scene) -> Self {
        let fx = &scene.effects;
        let on = |s: EffectSetting, what: &str| EffectDecision {
            enabled: s != EffectSetting::Off,
            forced: s != EffectSetting::Auto,
            reason: format!(
                "{what}: {}",
                if s == EffectSetting::Off { "off" } else { "on" }
            ),
            estimated_error: 0.0,
        };
        let effects = PlanEffects {
            aerosol_scattering: on(fx.aerosol_scattering, "aerosols"),
            double_scattering: on(fx.double_scattering, "double scattering"),
            earth_curvature: on(fx.earth_curvature, "curvature"),
            extended_cities: on(fx.extended_cities, "extended cities"),
        };
        let cities = scene
            .cities
            .iter()
            .map(|c| {
                let disk = c.radius_km > 0.0 && effects.extended_cities.enabled;
                CityDecision {
                    name: c.name.clone(),
                    model: if disk {
                        CityModel::Disk
                    } else {
                        CityModel::Point
                    },
                    reason: if disk {
                        "integrated as a disk".into()
                    } else {
                        "a point".into()
                    },
                    estimated_error: 0.0,
                }
            })
            .collect();
        RenderPlan {
            tolerance: scene.render.tolerance,
            effects,
            cities,
            cities_error: 0.0,
        }
    }

    /// Every effect on and every city simulated in full, whatever the scene says ("auto" included).
    pub fn everything(scene: &Scene) -> Self {
        let mut all = scene.clone();
        all.effects.aerosol_scattering = EffectSetting::On;
        all.effects.double_scattering = EffectSetting::On;
        all.effects.earth_curvature = EffectSetting::On;
        all.effects.extended_cities = EffectSetting::On;
        RenderPlan::fixed(&all)
    }

    /// What the plan's decisions leave of its tolerance for the method that renders under it
    /// (at least half of it: the plan uses at most [`PLAN_SHARE`]).
    pub fn method_tolerance(&self) -> f64 {
        (self.tolerance - self.estimated_error()).max((1.0 - PLAN_SHARE) * self.tolerance)
    }

    /// The plan that simulates whatever any of `plans` simulates (plans of one scene's cities,
    /// such as a colour render's at its wavelength nodes), so that one geometry serves them all:
    /// each decision the most complete one made (an effect on before off; a disk before a point
    /// before culled), of equal ones that with the largest estimate. Each plan's error is then
    /// at most the union's estimate. `None` when `plans` is empty.
    pub fn union(plans: &[RenderPlan]) -> Option<RenderPlan> {
        let mut out = plans.first()?.clone();
        let effect = |mine: &mut EffectDecision, other: &EffectDecision| {
            let rank = |d: &EffectDecision| (d.enabled, d.estimated_error);
            if rank(other).partial_cmp(&rank(mine)) == Some(std::cmp::Ordering::Greater) {
                *mine = other.clone();
            }
        };
        let complete = |m: CityModel| match m {
            CityModel::Culled => 0,
            CityModel::Point => 1,
            CityModel::Disk => 2,
        };
        for plan in &plans[1..] {
            out.tolerance = out.tolerance.min(plan.tolerance);
            let (e, o) = (&mut out.effects, &plan.effects);
            effect(&mut e.aerosol_scattering, &o.aerosol_scattering);
            effect(&mut e.double_scattering, &o.double_scattering);
            effect(&mut e.earth_curvature, &o.earth_curvature);
            effect(&mut e.extended_cities, &o.extended_cities);
            for (mine, other) in out.cities.iter_mut().zip(&plan.cities) {
                let rank = |d: &CityDecision| (complete(d.model), d.estimated_error);
                if rank(other).partial_cmp(&rank(mine)) == Some(std::cmp::Ordering::Greater) {
                    *mine = other.clone();
                }
            }
        }
        // The union's simplified cities were not probed together: the sum of their own changes
        // bounds their joint one.
        if plans.len() > 1 {
            out.cities_error = out.cities.iter().map(|c| c.estimated_error).sum();
        }
        Some(out)
    }

    /// The plan's total estimated error: the effects' estimates plus the cities' joint one.
    pub fn estimated_error(&self) -> f64 {
        let e = &self.effects;
        let effects: f64 = [
            &e.aerosol_scattering,
            &e.double_scattering,
            &e.earth_curvature,
        ]
        .iter()
        .map(|d| if d.enabled { 0.0 } else { d.estimated_error })
        .filter(|v| v.is_finite())
        .sum();
        effects + self.cities_error
    }
}
