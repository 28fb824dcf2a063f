//! End-to-end renders on the GPU against the CPU (the core's per-direction evaluation, which for
//! `fast` is its direct rule), on the default scene and the hard scenes, with mean, p99 and max
//! relative error over the pixels above the floor, against a tolerance table with a reason on
//! every row. Run with `--nocapture` to see the numbers.
//!
//! The asserted reference is the core with each line's first sample taken at the right limit of
//! u0 (`common::core_render_right_limit`): the core's own sample there is a coin flip of f64
//! rounding (see the README). The comparison with the unmodified core is printed beside it.

mod common;

use common::{core_render_right_limit, gpu};
use skyglow_core::plan::RenderPlan;
use skyglow_core::render::compare::{ImageErrors, compare_images};
use skyglow_core::render::{
    CpuRenderer, Evaluator, PreparedRenderer, never_cancelled, no_progress,
};
use skyglow_core::scene::City;
use skyglow_core::{Camera, EffectSetting, Method, Scene, Sky};
use skyglow_gpu::scenes::{hard_flat_scene, hard_method, hard_scene, horizon_camera};
use skyglow_gpu::{Frame, GpuRenderer, RendererOptions};
use std::sync::Arc;

/// Pixels whose CPU luminance is below this fraction of the image's brightest are not compared
/// (the dark side of a far city's horizon, 1e-6 of the peak, where neither number is seen).
const FLOOR: f64 = 1e-6;

/// One row of the tolerance table.
struct Tolerance {
    scene: &'static str,
    method: &'static str,
    p99: f64,
    max: f64,
    reason: &'static str,
}

const TOLERANCES: [Tolerance; 10] = [
    Tolerance {
        scene: "default",
        method: "uniform",
        p99: 5e-5,
        max: 5e-4,
        reason: "f32 geometry, columns and sums (~1e-5); the GPU's exp and atan2 differ from \
                 Rust's by an ulp or two",
    },
    Tolerance {
        scene: "default",
        method: "paper",
        p99: 5e-5,
        max: 5e-4,
        reason: "as uniform; a midpoint test decided by a hair would split on one side only \
                 (none seen at this size)",
    },
    Tolerance {
        scene: "default",
        method: "fast",
        p99: 5e-5,
        max: 5e-4,
        reason: "as uniform: fixed sinh-substituted panels",
    },
    Tolerance {
        scene: "hard",
        method: "uniform",
        p99: 5e-5,
        max: 5e-4,
        reason: "horizon lines with f32 zenith angles (6e-8 rad near 90°), elements 0.1 km from \
                 the observer inside the disk city, a city 1.5 km away",
    },
    Tolerance {
        scene: "hard",
        method: "paper",
        p99: 5e-5,
        max: 5e-4,
        reason: "as uniform, plus midpoint tests decided by a hair",
    },
    Tolerance {
        scene: "hard",
        method: "fast",
        p99: 5e-5,
        max: 5e-4,
        reason: "as uniform",
    },
    Tolerance {
        scene: "hard-flat",
        method: "uniform",
        p99: 5e-5,
        max: 5e-4,
        reason: "flat columns g(x) along 1000 km grazing paths at K = 3 (series/exp switch)",
    },
    Tolerance {
        scene: "hard-flat",
        method: "paper",
        p99: 5e-5,
        max: 5e-4,
        reason: "as uniform, plus midpoint tests decided by a hair",
    },
    Tolerance {
        scene: "hard-flat",
        method: "fast",
        p99: 5e-5,
        max: 5e-4,
        reason: "as uniform",
    },
    Tolerance {
        scene: "far-city",
        method: "fast",
        p99: 5e-5,
        max: 5e-4,
        reason: "as the default scene's fast: the ladder's panels from u0, grazing columns split \
                 at their branch point, 600 km lines of sight in f32",
    },
];

fn tolerance(scene: &str, method: &str) -> &'static Tolerance {
    TOLERANCES
        .iter()
        .find(|t| t.scene == scene && t.method == method)
        .unwrap_or_else(|| panic!("no tolerance row for {scene} / {method}"))
}

/// The scene, its camera and its size for `method` (`paper` takes ten times the evaluations of
/// the others, so it gets a smaller image to keep the tests to minutes on lavapipe).
fn scene(name: &str, method: &str) -> (Scene, Camera, usize, usize) {
    let paper = method == "paper";
    match name {
        "default" if paper => (Scene::default(), Camera::AllSky, 48, 48),
        "default" => (Scene::default(), Camera::AllSky, 64, 64),
        "hard" if paper => (hard_scene(), horizon_camera(), 24, 12),
        "hard" => (hard_scene(), horizon_camera(), 32, 16),
        "hard-flat" if paper => (hard_flat_scene(), horizon_camera(), 24, 12),
        "hard-flat" => (hard_flat_scene(), horizon_camera(), 32, 16),
        "far-city" => (far_city_scene(), horizon_camera(), 48, 16),
        other => panic!("no scene {other}"),
    }
}

/// One city of 10,000,000 people 600 km north of the observer, on a curved Earth at K = 1: its
/// light comes from hundreds of km before the closest approach of each line of sight (the hump
/// that the direct rule's ladder resolves) along grazing paths (the columns' branch point).
fn far_city_scene() -> Scene {
    let mut scene = Scene {
        cities: vec![City::point("far", 0.0, 600.0, 1.0e7)],
        ..Scene::default()
    };
    scene.atmosphere.k = 1.0;
    scene.effects.earth_curvature = EffectSetting::On;
    scene
}

fn method(scene: &str, name: &str) -> Method {
    if scene == "default" || scene == "far-city" {
        Method::from_name(name).expect("a method")
    } else {
        hard_method(name).expect("a method")
    }
}

/// The CPU image: every pixel by the core's per-direction evaluation.
fn cpu_render(
    sky: &Sky,
    method: &Method,
    camera: &Camera,
    w: usize,
    h: usize,
) -> skyglow_core::Rendered {
    let frame = Frame::whole(*camera, w, h);
    CpuRenderer::new(Evaluator::Direct(Arc::new(sky.clone()), method.clone()))
        .render(&frame, &no_progress, &never_cancelled)
        .expect("never cancelled")
}

fn parity(scene_name: &str, method_name: &str) -> Result<String, String> {
    let Some(ctx) = gpu() else {
        return Ok(String::new());
    };
    let (scene, camera, w, h) = scene(scene_name, method_name);
    // Every effect on and every city simulated: parity of the whole model, not of a plan.
    let sky = Sky::prepare(&scene, &RenderPlan::everything(&scene));
    let method = method(scene_name, method_name);
    let raw = cpu_render(&sky, &method, &camera, w, h);
    let cpu = core_render_right_limit(&sky, &method, &camera, w, h);
    let mut renderer = GpuRenderer::new(ctx).map_err(|e| e.to_string())?;
    let (gpu, timing) = renderer
        .render_timed(&sky, &camera, w, h, &method)
        .map_err(|e| format!("{scene_name}/{method_name}: {e}"))?;
    let stats = compare_images(&gpu.image, &cpu.image, FLOOR);
    let raw_stats = compare_images(&gpu.image, &raw.image, FLOOR);
    let t = tolerance(scene_name, method_name);
    let line = format!(
        "| {scene_name:9} | {method_name:7} | {w}x{h} {:9} | {:>9.2e} | {:>9.2e} | {:>9.2e} | {:>5} px | evals GPU/CPU {:.5} | {:.0} ms GPU | against the unmodified core: mean {:.2e} p99 {:.2e} max {:.2e}",
        camera.name(),
        stats.mean,
        stats.p99,
        stats.max,
        stats.compared,
        gpu.evaluations as f64 / cpu.evaluations.max(1) as f64,
        1e3 * timing.gpu_seconds,
        raw_stats.mean,
        raw_stats.p99,
        raw_stats.max,
    );
    check(&stats, t).map_err(|e| format!("{scene_name}/{method_name}: {e}\n{line}"))?;
    if method_name == "fast" {
        // The direct rule never samples u0, so the unmodified core (`Sky::eval` per direction)
        // is held to the same row.
        check(&raw_stats, t).map_err(|e| {
            format!("{scene_name}/{method_name} against the unmodified core: {e}\n{line}")
        })?;
    }
    Ok(line)
}

fn check(stats: &ImageErrors, t: &Tolerance) -> Result<(), String> {
    if stats.mask_mismatches > 0 {
        return Err(format!(
            "{} pixels differ in the sky mask",
            stats.mask_mismatches
        ));
    }
    if stats.compared == 0 {
        return Err("no pixel was compared".to_string());
    }
    if stats.p99 > t.p99 || stats.max > t.max {
        return Err(format!(
            "{} exceeds p99 {:.0e} / max {:.0e} ({})",
            stats.describe(),
            t.p99,
            t.max,
            t.reason
        ));
    }
    Ok(())
}

fn report(lines: Vec<Result<String, String>>) {
    let mut failures = Vec::new();
    let mut rows = Vec::new();
    for l in lines {
        match l {
            Ok(s) if !s.is_empty() => rows.push(s),
            Ok(_) => {}
            Err(e) => failures.push(e),
        }
    }
    if !rows.is_empty() {
        let adapter = gpu().map(|c| c.summary().label()).unwrap_or_default();
        eprintln!(
            "\nGPU against CPU on {adapter} (relative error over pixels above {FLOOR:e} of the peak):\n\
             | scene     | method  | size, camera   |   mean    |    p99    |    max    | compared |\n{}\n",
            rows.join("\n")
        );
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_default_scene_renders_on_the_gpu_as_on_the_cpu() {
    report(
        ["uniform", "paper", "fast"]
            .map(|m| parity("default", m))
            .into(),
    );
}

#[test]
fn the_hard_scene_renders_on_the_gpu_as_on_the_cpu() {
    report(
        ["uniform", "paper", "fast"]
            .map(|m| parity("hard", m))
            .into(),
    );
}

#[test]
fn the_hard_flat_scene_renders_on_the_gpu_as_on_the_cpu() {
    report(
        ["uniform", "paper", "fast"]
            .map(|m| parity("hard-flat", m))
            .into(),
    );
}

#[test]
fn a_far_city_renders_on_the_gpu_as_on_the_cpu() {
    report(vec![parity("far-city", "fast")]);
}

#[test]
fn every_camera_renders_the_cpus_sky_mask_and_image() {
    let Some(ctx) = gpu() else { return };
    let scene = Scene::default();
    let sky = Sky::prepare(&scene, &RenderPlan::everything(&scene));
    let method = Method::from_name("fast").expect("fast");
    let mut renderer = GpuRenderer::new(ctx).expect("a renderer");
    for camera in [
        Camera::AllSky,
        Camera::Panorama {
            top_zenith_deg: 0.0,
        },
        Camera::Perspective {
            yaw_deg: 45.0,
            pitch_deg: 0.0,
            fov_deg: 60.0,
        },
        Camera::Perspective {
            yaw_deg: 200.0,
            pitch_deg: 20.0,
            fov_deg: 40.0,
        },
    ] {
        let (w, h) = (33, 17);
        let cpu = cpu_render(&sky, &method, &camera, w, h);
        let (gpu, _) = renderer
            .render_timed(&sky, &camera, w, h, &method)
            .expect("renders");
        let stats = compare_images(&gpu.image, &cpu.image, FLOOR);
        eprintln!("{camera:?}: {}", stats.describe());
        assert_eq!(
            gpu.image.in_sky, cpu.image.in_sky,
            "{camera:?}: sky masks differ"
        );
        assert!(
            stats.p99 < 1e-4 && stats.max < 1e-3,
            "{camera:?}: {}",
            stats.describe()
        );
        // Evaluation counts follow the samples: equal but for a hair-thin decision here and there.
        let ratio = gpu.evaluations as f64 / cpu.evaluations as f64;
        assert!(
            (ratio - 1.0).abs() < 1e-2,
            "{camera:?}: evaluations GPU/CPU {ratio}"
        );
    }
}

#[test]
fn the_parity_check_catches_a_one_percent_error() {
    // The comparator and the tolerance table can fail: 1 % more light everywhere is caught.
    let Some(ctx) = gpu() else { return };
    let scene = Scene::default();
    let sky = Sky::prepare(&scene, &RenderPlan::everything(&scene));
    let method = Method::from_name("fast").expect("fast");
    let cpu = cpu_render(&sky, &method, &Camera::AllSky, 16, 16);
    let (mut gpu, _) = GpuRenderer::new(ctx)
        .expect("a renderer")
        .render_timed(&sky, &Camera::AllSky, 16, 16, &method)
        .expect("renders");
    for v in &mut gpu.image.luminance_cd_m2 {
        *v *= 1.01;
    }
    let stats = compare_images(&gpu.image, &cpu.image, FLOOR);
    assert!(check(&stats, tolerance("default", "fast")).is_err());
}

#[test]
fn tiles_and_windows_give_the_same_pixels_as_one_dispatch() {
    let Some(ctx) = gpu() else { return };
    let scene = hard_scene();
    let sky = Sky::prepare(&scene, &RenderPlan::everything(&scene));
    let method = hard_method("uniform").expect("uniform");
    let camera = horizon_camera();
    let (w, h) = (20, 10);
    let mut one = GpuRenderer::new(ctx).expect("a renderer");
    let (whole, timing) = one
        .render_timed(&sky, &camera, w, h, &method)
        .expect("renders");
    assert_eq!(timing.tiles, 1);
    // Bindings capped at 7 pixels' worth of items: many tiles, some splitting rows.
    let items = 3 + 5 * 4 * 3;
    let mut tiled = GpuRenderer::with_options(
        ctx,
        RendererOptions {
            max_tile_bytes: Some(7 * items * 16),
            ..RendererOptions::default()
        },
    )
    .expect("a renderer");
    let (parts, timing) = tiled
        .render_timed(&sky, &camera, w, h, &method)
        .expect("renders");
    assert!(timing.tiles > 20, "{} tiles", timing.tiles);
    assert_eq!(parts, whole, "tiling changed the image");
    // A window of a larger virtual image is the same pixels as that part of the whole image.
    tiled.prepare(&sky, &method).expect("prepares");
    let frame = Frame {
        camera,
        virtual_width: w,
        virtual_height: h,
        x0: 5,
        y0: 3,
        width: 9,
        height: 4,
    };
    let (window, _) = tiled
        .render_frame(&frame, &|_, _| {}, &|| false)
        .expect("renders")
        .expect("not cancelled");
    for y in 0..4 {
        for x in 0..9 {
            assert_eq!(
                window.image.get(x, y),
                whole.image.get(x + 5, y + 3),
                "({x}, {y})"
            );
        }
    }
}
