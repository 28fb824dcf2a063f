//! A scene prepared for evaluation under a render plan decided first: each city's bearing,
//! emission, coefficients and optics, as the plan decided them. Evaluating a direction sums the cities' line (or disk) integrals.

use crate::plan::{CityModel, RenderPlan};
use skyglow_model::methods::Method;
pub mod prepared;

use crate::scene::Scene;
pub use prepared::{Effects, PreparedCity};
use skyglow_model::units::CD_M2_PER_CD_KM2;
pub use skyglow_model::{Direction, wrap_angle};

/// The luminance of one direction.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    /// Total artificial luminance, cd/m².
    pub luminance_cd_m2: f64,
    /// Each city's share, cd/m², in the scene's order (0 for culled cities).
    pub per_city_cd_m2: Vec<f64>,
    /// Integrand evaluations used.
    pub evaluations: u64,
    /// Estimated absolute error, cd/m² (NaN for methods that give no estimate).
    pub error_estimate_cd_m2: f64,
}

/// A scene prepared for evaluation under a render plan.
#[derive(Debug, Clone, PartialEq)]
pub struct Sky {
    /// The cities, in the scene's order, culled ones included (with `None` optics use).
    pub cities: Vec<PreparedCity>,
    /// Which cities are simulated (index-aligned with `cities`).
    pub simulated: Vec<bool>,
    /// The plan the sky was prepared with.
    pub plan: RenderPlan,
}

/// The effects a city is prepared with under `plan`.
pub(crate) fn effects_of(plan: &RenderPlan) -> Effects {
    let fx = &plan.effects;
    Effects {
        aerosol_scattering: fx.aerosol_scattering.enabled,
        double_scattering: fx.double_scattering.enabled,
        earth_curvature: fx.earth_curvature.enabled,
    }
}

impl Sky {
    /// The scene prepared under `plan` (decided first, e.g. by [`RenderPlan::for_method`]).
    pub fn prepare(scene: &Scene, plan: &RenderPlan) -> Sky {
        let effects = effects_of(plan);
        let models: Vec<CityModel> = (0..scene.cities.len())
            .map(|i| {
                plan.cities
                    .get(i)
                    .map(|d| d.model)
                    .unwrap_or(CityModel::Point)
            })
            .collect();
        Sky {
            cities: scene
                .cities
                .iter()
                .zip(&models)
                .map(|(city, &model)| {
                    PreparedCity::new(scene, city, effects, model == CityModel::Disk)
                })
                .collect(),
            simulated: models.iter().map(|&m| m != CityModel::Culled).collect(),
            plan: plan.clone(),
        }
    }

    /// The luminance in direction `dir` with `method`.
    pub fn eval(&self, dir: Direction, method: &Method) -> Evaluation {
        let mut total = 0.0;
        let mut error = 0.0;
        let mut evaluations = 0;
        let mut per_city = Vec::with_capacity(self.cities.len());
        for (city, &on) in self.cities.iter().zip(&self.simulated) {
            if !on {
                per_city.push(0.0);
                continue;
            }
            let r = city.integral(dir, method);
            let luminance = r.value * CD_M2_PER_CD_KM2;
            per_city.push(luminance);
            total += luminance;
            error += r.error * CD_M2_PER_CD_KM2;
            evaluations += r.evaluations;
        }
        Evaluation {
            luminance_cd_m2: total,
            per_city_cd_m2: per_city,
            evaluations,
            error_estimate_cd_m2: error,
        }
    }
}
