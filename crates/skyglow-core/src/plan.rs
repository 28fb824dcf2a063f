//! The render plan: which effects and which cities a render simulates, each decision with its
//! reason and an estimated error. (Until the planner lands, "auto" means on.)

use crate::scene::{EffectSetting, Scene};
use serde::Serialize;

/// The decision on one effect.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct EffectDecision {
    /// Whether the effect is simulated.
    pub enabled: bool,
    /// Whether the scene forced it (true / false) rather than leaving it to the plan ("auto").
    pub forced: bool,
    /// Why.
    pub reason: String,
    /// Estimated relative error of the decision (0 when the effect is simulated).
    pub estimated_error: f64,
}

impl EffectDecision {
    fn from_setting(setting: EffectSetting, auto_reason: &str) -> Self {
        match setting {
            EffectSetting::On => EffectDecision {
                enabled: true,
                forced: true,
                reason: "forced on by the scene".into(),
                estimated_error: 0.0,
            },
            EffectSetting::Off => EffectDecision {
                enabled: false,
                forced: true,
                reason: "forced off by the scene".into(),
                estimated_error: f64::NAN,
            },
            EffectSetting::Auto => EffectDecision {
                enabled: true,
                forced: false,
                reason: auto_reason.into(),
                estimated_error: 0.0,
            },
        }
    }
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
    /// Estimated relative error of the decision on the city's own contribution.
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
}

impl RenderPlan {
    /// The plan for `scene`: forced effects as forced; "auto" effects on.
    pub fn for_scene(scene: &Scene) -> Self {
        let fx = &scene.effects;
        let auto = "auto: on (the planner is not in use)";
        let effects = PlanEffects {
            aerosol_scattering: EffectDecision::from_setting(fx.aerosol_scattering, auto),
            double_scattering: EffectDecision::from_setting(fx.double_scattering, auto),
            earth_curvature: EffectDecision::from_setting(fx.earth_curvature, auto),
            extended_cities: EffectDecision::from_setting(fx.extended_cities, auto),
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
                        "extended city integrated as a disk".into()
                    } else if c.radius_km > 0.0 {
                        "extended cities are off: a point at the centre".into()
                    } else {
                        "a point city (radius 0)".into()
                    },
                    estimated_error: 0.0,
                }
            })
            .collect();
        RenderPlan {
            tolerance: scene.render.tolerance,
            effects,
            cities,
        }
    }

    /// Every effect on and every city simulated in full: the plan that reference renders use.
    pub fn everything(scene: &Scene) -> Self {
        let mut all = scene.clone();
        all.effects.aerosol_scattering = EffectSetting::On;
        all.effects.double_scattering = EffectSetting::On;
        all.effects.earth_curvature = EffectSetting::On;
        all.effects.extended_cities = EffectSetting::On;
        RenderPlan::for_scene(&all)
    }
}
