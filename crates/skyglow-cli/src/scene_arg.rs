//! Resolving the SCENE argument and the method options into validated values.

use crate::args::{MethodArgs, SiteArgs};
use crate::out::say;
use anyhow::{Context, Result, bail};
use skyglow_core::Scene;
use skyglow_core::scene::builtin_scenes;
use skyglow_model::methods::Method;
use std::path::Path;

/// A scene and the name it is reported under.
pub struct NamedScene {
    /// The scene.
    pub scene: Scene,
    /// A file path or a built-in name.
    pub name: String,
}

/// The scene named by the argument: a TOML file, or a built-in scene, or the default scene.
pub fn resolve(arg: Option<&str>) -> Result<NamedScene> {
    let Some(arg) = arg else {
        return Ok(NamedScene {
            scene: Scene::default(),
            name: Scene::DEFAULT_NAME.to_string(),
        });
    };
    let path = Path::new(arg);
    if path.exists() {
        let scene = Scene::load(path).map_err(anyhow::Error::new)?;
        return Ok(NamedScene {
            scene,
            name: arg.to_string(),
        });
    }
    let builtins = builtin_scenes();
    if let Some(scene) = builtins.get(arg) {
        return Ok(NamedScene {
            scene: scene.clone(),
            name: format!("built-in scene `{arg}`"),
        });
    }
    let names: Vec<&str> = builtins.keys().copied().collect();
    bail!(
        "no scene file `{arg}`, and no built-in scene of that name (built-in scenes: {})",
        names.join(", ")
    )
}

/// The scene named by the argument, or, with `--site`, the scene at that site: the dataset's
/// cities within the radius, under the argument's atmosphere and settings (the default's when no
/// scene is named). One line on stderr says how many cities it holds.
pub fn resolve_with_site(arg: Option<&str>, site: &SiteArgs) -> Result<NamedScene> {
    let Some(text) = site.site.as_deref() else {
        return resolve(arg);
    };
    let position = skyglow_core::world::sites::parse_site(text).map_err(anyhow::Error::msg)?;
    let base = resolve(arg)?;
    let radius_km = site
        .radius_km
        .unwrap_or(skyglow_core::world::sites::DEFAULT_SITE_RADIUS_KM);
    if let Some(why) = skyglow_core::world::sites::check_site_radius(radius_km) {
        bail!("--radius-km: {why}");
    }
    let law = skyglow_core::world::cities_file::RadiusLaw {
        people_per_km2: site
            .people_per_km2
            .unwrap_or(skyglow_core::world::cities_file::DEFAULT_PEOPLE_PER_KM2),
    };
    if !(law.people_per_km2 > 0.0 && law.people_per_km2 <= 1.0e6) {
        bail!(
            "--people-per-km2 must be above 0 and at most 1000000, got {}",
            law.people_per_km2
        );
    }
    let at = skyglow_core::world::sites::site_scene(&position, radius_km, law, &base.scene)
        .map_err(anyhow::Error::new)?;
    say!("{}", at.describe(&position));
    say!("{}", skyglow_core::world::dataset::ATTRIBUTION);
    let name = format!(
        "site {} ({} GeoNames cities within {radius_km} km; settings of {})",
        position.name,
        at.scene.cities.len(),
        base.name
    );
    Ok(NamedScene {
        scene: at.scene,
        name,
    })
}

/// The method and its settings from the command line; rejects options that the method has not.
/// `fast` has one knob for the plan and the method: `--tolerance` sets the scene's `[render]
/// tolerance` (which the render plan keeps to), and without it the method takes the scene's.
pub fn method(args: &MethodArgs, scene: &mut Scene) -> Result<Method> {
    let mut method = Method::from_name(&args.method).with_context(|| {
        format!(
            "unknown method `{}` (methods: {})",
            args.method,
            skyglow_model::methods::METHOD_NAMES.join(", ")
        )
    })?;
    let name = method.name();
    let refuse =
        |option: &str| -> Result<()> { bail!("--{option} does not apply to the `{name}` method") };
    if let Some(t) = args.tolerance {
        if !(t > 0.0 && t < 1.0) {
            bail!("--tolerance must be above 0 and below 1, got {t}");
        }
        match &mut method {
            Method::Reference(p) => p.rel_tol = t,
            Method::Fast(p) => {
                p.tolerance = t;
                scene.render.tolerance = t;
            }
            _ => refuse("tolerance")?,
        }
    } else if let Method::Fast(p) = &mut method {
        p.tolerance = scene.render.tolerance;
    }
    if let Some(n) = args.samples {
        match &mut method {
            Method::Uniform(p) if (2..=1_000_000).contains(&n) => p.samples = n,
            Method::Uniform(_) => bail!("--samples must be between 2 and 1000000, got {n}"),
            _ => refuse("samples")?,
        }
    }
    if let Some(t) = args.threshold {
        match &mut method {
            Method::Paper(p) if t > 0.0 && t.is_finite() => p.threshold = t,
            Method::Paper(_) => bail!("--threshold must be a positive fraction, got {t}"),
            _ => refuse("threshold")?,
        }
    }
    if args.no_horizon_rule {
        match &mut method {
            Method::Paper(p) => p.horizon_rule = false,
            _ => refuse("no-horizon-rule")?,
        }
    }
    Ok(method)
}
