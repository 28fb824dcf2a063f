//! A colour render's node skies on the GPU against the CPU: the wavelength only changes the
//! coefficients the shaders are given (`GpuOptics`), so the bluest and the reddest default node
//! must render as the V band does, within the render parity test's tolerance (p99 5e-5, max 5e-4).
//! Run with `--nocapture` to see the numbers.

mod common;

use common::{core_render_right_limit, gpu};
use skyglow_core::plan::RenderPlan;
use skyglow_core::products::colour::DEFAULT_NODES_NM;
use skyglow_core::render::compare::compare_images;
use skyglow_core::scene::City;
use skyglow_core::{Camera, EffectSetting, Method, Scene, Sky};
use skyglow_gpu::GpuRenderer;
use skyglow_gpu::scenes::horizon_camera;

const FLOOR: f64 = 1e-6;
const P99: f64 = 5e-5;
const MAX: f64 = 5e-4;

fn parity(name: &str, scene: &Scene, camera: Camera, w: usize, h: usize) -> Result<String, String> {
    let Some(ctx) = gpu() else {
        return Ok(String::new());
    };
    let sky = Sky::prepare(scene, &RenderPlan::everything(scene));
    let method = Method::from_name("fast").expect("fast");
    let cpu = core_render_right_limit(&sky, &method, &camera, w, h);
    let mut renderer = GpuRenderer::new(ctx).map_err(|e| e.to_string())?;
    let (gpu, _) = renderer
        .render_timed(&sky, &camera, w, h, &method)
        .map_err(|e| format!("{name}: {e}"))?;
    let s = compare_images(&gpu.image, &cpu.image, FLOOR);
    let line = format!("{name}: {}", s.describe());
    if s.mask_mismatches > 0 || s.compared == 0 || s.p99 > P99 || s.max > MAX {
        return Err(format!("{line} exceeds p99 {P99:e} / max {MAX:e}"));
    }
    Ok(line)
}

#[test]
fn the_colour_nodes_render_on_the_gpu_as_on_the_cpu() {
    let blue = DEFAULT_NODES_NM[0];
    let red = DEFAULT_NODES_NM[DEFAULT_NODES_NM.len() - 1];
    let mut default = Scene::default();
    default.atmosphere = default.atmosphere.at_wavelength(blue);
    let mut far = Scene {
        cities: vec![City::point("far", 0.0, 300.0, 1.0e7)],
        ..Scene::default()
    };
    far.effects.earth_curvature = EffectSetting::On;
    far.atmosphere = far.atmosphere.at_wavelength(red);
    let lines = [
        parity(
            &format!("default at {blue} nm"),
            &default,
            Camera::AllSky,
            64,
            64,
        ),
        parity(
            &format!("far city at {red} nm"),
            &far,
            horizon_camera(),
            48,
            16,
        ),
    ];
    for l in &lines {
        match l {
            Ok(s) if !s.is_empty() => eprintln!("{s}"),
            _ => {}
        }
    }
    let failures: Vec<&String> = lines.iter().filter_map(|l| l.as_ref().err()).collect();
    assert!(failures.is_empty(), "{failures:?}");
}
