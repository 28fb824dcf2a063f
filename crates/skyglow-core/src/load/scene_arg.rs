//! The scene argument, taken the same way by every command and the viewer: a scene file, the name
//! of a built-in scene, or nothing (the default scene); with a site (`--site`), the dataset's
//! cities around it under that scene's settings.

use crate::error::SceneError;
use crate::scene::{Scene, builtin_scenes};
use crate::world::cities_file::{DEFAULT_PEOPLE_PER_KM2, RadiusLaw};
use crate::world::dataset::ATTRIBUTION;
use crate::world::sites::{DEFAULT_SITE_RADIUS_KM, check_site_radius, parse_site, site_scene};
use std::path::{Path, PathBuf};

/// What a user named: a scene, and a site to observe it from.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SceneArg<'a> {
    /// A scene file, or a built-in scene's name; the default scene when `None`.
    pub scene: Option<&'a str>,
    /// A built-in observatory by name, or `LAT,LON[,ALT_KM]`.
    pub site: Option<&'a str>,
    /// With a site: the dataset's cities within this great-circle distance, km.
    pub radius_km: Option<f64>,
    /// With a site: the urban density that gives each city its radius, people per km².
    pub people_per_km2: Option<f64>,
}

/// A scene and what it is called.
#[derive(Debug, Clone)]
pub struct NamedScene {
    /// The scene, validated.
    pub scene: Scene,
    /// The file, the built-in scene or the site it came from, for people.
    pub name: String,
    /// The scene file, when it came from one.
    pub path: Option<PathBuf>,
    /// Lines to show the user (a site's cities, the dataset's attribution).
    pub notes: Vec<String>,
}

/// Why a scene argument names no scene.
#[derive(Debug, thiserror::Error)]
pub enum SceneArgError {
    /// The scene file is unreadable or invalid.
    #[error(transparent)]
    Scene(#[from] SceneError),
    /// The argument or a site option is wrong, in words a person can act on.
    #[error("{0}")]
    Argument(String),
}

impl SceneArg<'_> {
    /// The scene this argument names.
    pub fn resolve(&self) -> Result<NamedScene, SceneArgError> {
        let base = scene_of(self.scene)?;
        let Some(text) = self.site else {
            if self.radius_km.is_some() || self.people_per_km2.is_some() {
                return Err(SceneArgError::Argument(
                    "--radius-km and --people-per-km2 go with --site".to_string(),
                ));
            }
            return Ok(base);
        };
        let position = parse_site(text).map_err(SceneArgError::Argument)?;
        let radius_km = self.radius_km.unwrap_or(DEFAULT_SITE_RADIUS_KM);
        if let Some(why) = check_site_radius(radius_km) {
            return Err(SceneArgError::Argument(format!("--radius-km: {why}")));
        }
        let law = RadiusLaw {
            people_per_km2: self.people_per_km2.unwrap_or(DEFAULT_PEOPLE_PER_KM2),
        };
        if !(law.people_per_km2 > 0.0 && law.people_per_km2 <= 1.0e6) {
            return Err(SceneArgError::Argument(format!(
                "--people-per-km2 must be above 0 and at most 1000000, got {}",
                law.people_per_km2
            )));
        }
        let at = site_scene(&position, radius_km, law, &base.scene)?;
        let name = format!(
            "site {} ({} GeoNames cities within {radius_km} km; settings of {})",
            position.name,
            at.scene.cities.len(),
            base.name
        );
        Ok(NamedScene {
            notes: vec![at.describe(&position), ATTRIBUTION.to_string()],
            scene: at.scene,
            name,
            path: None,
        })
    }
}

/// A scene file, a built-in scene, or the default scene.
fn scene_of(arg: Option<&str>) -> Result<NamedScene, SceneArgError> {
    let named = |scene: Scene, name: String, path: Option<PathBuf>| NamedScene {
        scene,
        name,
        path,
        notes: Vec::new(),
    };
    let Some(arg) = arg else {
        return Ok(named(
            Scene::default(),
            Scene::DEFAULT_NAME.to_string(),
            None,
        ));
    };
    let path = Path::new(arg);
    if path.exists() {
        let scene = Scene::load(path)?;
        return Ok(named(scene, arg.to_string(), Some(path.to_path_buf())));
    }
    let builtins = builtin_scenes();
    if let Some(scene) = builtins.get(arg) {
        return Ok(named(
            scene.clone(),
            format!("built-in scene `{arg}`"),
            None,
        ));
    }
    let names: Vec<&str> = builtins.keys().copied().collect();
    Err(SceneArgError::Argument(format!(
        "no scene file `{arg}`, and no built-in scene of that name (built-in scenes: {})",
        names.join(", ")
    )))
}
