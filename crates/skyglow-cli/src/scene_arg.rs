//! Resolving the SCENE argument and the method options into validated values.

use crate::args::{MethodArgs, SiteArgs};
use crate::out::say;
use anyhow::{Context, Result, bail};
use skyglow_core::Scene;
use skyglow_core::load::scene_arg::SceneArg;
use skyglow_model::methods::Method;

pub use skyglow_core::load::scene_arg::NamedScene;

/// The scene named by the argument: a TOML file, or a built-in scene, or the default scene.
pub fn resolve(arg: Option<&str>) -> Result<NamedScene> {
    resolve_with_site(arg, &SiteArgs::default())
}

/// The scene named by the argument, or, with `--site`, the scene at that site: the dataset's
/// cities within the radius, under the argument's atmosphere and settings (the default's when no
/// scene is named). Lines on stderr say how many cities it holds, and whose data they are.
pub fn resolve_with_site(arg: Option<&str>, site: &SiteArgs) -> Result<NamedScene> {
    let named = SceneArg {
        scene: arg,
        site: site.site.as_deref(),
        radius_km: site.radius_km,
        people_per_km2: site.people_per_km2,
    }
    .resolve()?;
    for note in &named.notes {
        say!("{note}");
    }
    Ok(named)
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
