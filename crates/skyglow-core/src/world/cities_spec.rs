//! A scene's `[cities]` table resolved: the cities of a file and of the bundled dataset around
//! the observer.

use crate::error::{Problem, SceneError};
use crate::scene::City;
use crate::world::cities_file::{RadiusLaw, read_cities_file};
use skyglow_model::geo::{self, GeoPoint};
use std::path::Path;

/// The `[cities]` table of a scene file: where more cities come from.
#[derive(Debug, Clone, PartialEq)]
pub struct CitiesSpec {
    /// A cities file, relative to the scene file's folder.
    pub file: Option<String>,
    /// A built-in dataset by name ([`crate::world::dataset::DATASET_NAME`]).
    pub dataset: Option<String>,
    /// Only cities within this great-circle distance of the observer, km (the dataset's default
    /// is [`crate::world::sites::DEFAULT_SITE_RADIUS_KM`]; a file's, every row).
    pub radius_km: Option<f64>,
    /// The radius of cities without a `radius_km`.
    pub law: RadiusLaw,
}

/// The cities `spec` names for `scene`'s observer (who must have a latitude and longitude).
/// `scene_file` and `line` place a problem with the table itself; `base_dir` is where a relative
/// file name starts.
pub(crate) fn load_spec(
    spec: &CitiesSpec,
    scene: &crate::scene::Scene,
    base_dir: Option<&Path>,
    scene_file: &str,
    line: usize,
) -> Result<Vec<City>, SceneError> {
    let o = &scene.observer;
    let (Some(lat), Some(lon)) = (o.latitude_deg, o.longitude_deg) else {
        return Err(SceneError::Invalid {
            file: scene_file.to_string(),
            problems: vec![Problem::new(
                scene_file,
                Some(line),
                "cities",
                "cities from a file or a dataset need the observer's position: observer.site, or observer.latitude_deg and observer.longitude_deg",
            )],
        });
    };
    let centre = GeoPoint::new(lat, lon);
    let earth_radius_km = scene.atmosphere.earth_radius_km;
    let within = |limit: Option<f64>| {
        move |at: GeoPoint| {
            limit.is_none_or(|r| geo::great_circle_km(centre, at, earth_radius_km) <= r)
        }
    };
    let mut cities = Vec::new();
    if let Some(file) = &spec.file {
        let path = match base_dir {
            Some(dir) => dir.join(file),
            None => Path::new(file).to_path_buf(),
        };
        cities.extend(read_cities_file(&path, spec.law, &within(spec.radius_km))?);
    }
    if spec.dataset.is_some() {
        let radius = spec
            .radius_km
            .unwrap_or(crate::world::sites::DEFAULT_SITE_RADIUS_KM);
        let mut around = crate::scene::Scene {
            cities: crate::world::dataset::read_dataset(spec.law, &within(Some(radius)))?,
            ..scene.clone()
        };
        crate::world::sites::far_cities_as_points(&mut around);
        cities.extend(around.cities);
    }
    Ok(cities)
}
