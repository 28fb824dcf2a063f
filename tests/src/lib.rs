//! Helpers for skyglow's cross-crate tests: scenes that replay with `skyglow eval`, and comparisons
//! that say what failed and how to reproduce it.

use skyglow_core::{Direction, Method, RenderPlan, Scene, Sky};

/// A sky with the scene's effects taken literally ("auto" as on): the model, no plan.
pub fn literal_sky(scene: &Scene) -> Sky {
    Sky::prepare(scene, &RenderPlan::fixed(scene))
}

/// The command that replays one direction of a scene: the scene as TOML, then `skyglow eval`.
pub fn replay(scene: &Scene, zenith_deg: f64, azimuth_deg: f64, method: &Method) -> String {
    let mut forced = scene.clone();
    // The literal sky: force every "auto" effect on so that `skyglow eval` evaluates the same model.
    for e in [
        &mut forced.effects.aerosol_scattering,
        &mut forced.effects.double_scattering,
        &mut forced.effects.earth_curvature,
        &mut forced.effects.extended_cities,
    ] {
        if *e == skyglow_core::EffectSetting::Auto {
            *e = skyglow_core::EffectSetting::On;
        }
    }
    format!(
        "cat > replay.toml <<'TOML'\n{}TOML\nskyglow eval replay.toml --zenith {zenith_deg} --azimuth {azimuth_deg} --method {} --json",
        forced.to_toml(),
        method.name()
    )
}

/// Luminance (cd/m²) of the literal sky in one direction.
pub fn luminance(sky: &Sky, zenith_deg: f64, azimuth_deg: f64, method: &Method) -> f64 {
    sky.eval(Direction::from_degrees(zenith_deg, azimuth_deg), method)
        .luminance_cd_m2
}
