//! GPU against CPU on the parity scenes and on random towns: time per frame (GPU timestamps where
//! the adapter has them, labelled with the adapter, which says when it is a software one) and the
//! relative error of the GPU image against the CPU's image of the same method: per direction for
//! `uniform`, `paper` and `fast`'s direct rule, and for `fast` from its tables the CPU's lookups
//! of the same tables (`FastSky`, built once on the CPU and timed apart).
//!
//! `cargo run --release -p skyglow-gpu --example gpu_bench -- [WIDTHxHEIGHT] [--tables-only]
//! [scene ...]` (scenes: default, hard, hard-flat, towns-N for N random towns; default size
//! 64x64; towns time only `fast`). `--tables-only` times only fast from its tables on the GPU
//! (for frames whose CPU and direct-rule renders would take minutes: 1920x1080 of 10,000 towns).

use skyglow_core::fast::sky::FastSky;
use skyglow_core::plan::RenderPlan;
use skyglow_core::render::compare::compare_images;
use skyglow_core::render::{
    CpuRenderer, Evaluator, PreparedRenderer, never_cancelled, no_progress,
};
use skyglow_core::{Camera, Frame, Method, Scene, Sky};
use skyglow_gpu::scenes::{hard_flat_scene, hard_method, hard_scene, horizon_camera};
use skyglow_gpu::{GpuContext, GpuRenderer, GpuTiming};
use skyglow_model::methods::FastParams;
use std::sync::Arc;
use std::time::Instant;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // Kernels kept between runs as the command line keeps them (SKYGLOW_CACHE_DIR=off: none).
    skyglow_core::fast::cache::KernelCache::user().install();
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mut width, mut height) = (64usize, 64usize);
    let mut names = Vec::new();
    let tables_only = args.iter().any(|a| a == "--tables-only");
    for a in args.iter().filter(|a| *a != "--tables-only") {
        if let Some((w, h)) = a.split_once('x')
            && let (Ok(w), Ok(h)) = (w.parse(), h.parse())
        {
            (width, height) = (w, h);
        } else {
            names.push(a.as_str());
        }
    }
    if names.is_empty() {
        names = vec!["default", "hard", "hard-flat"];
    }
    let ctx = GpuContext::global()?;
    println!("adapter: {}", ctx.summary().label());
    let mut renderer = GpuRenderer::new(ctx)?;
    for name in names {
        let towns = name.strip_prefix("towns-").and_then(|n| n.parse().ok());
        let (scene, camera): (Scene, Camera) = match (name, towns) {
            ("default", _) => (Scene::default(), Camera::AllSky),
            ("hard", _) => (hard_scene(), horizon_camera()),
            ("hard-flat", _) => (hard_flat_scene(), horizon_camera()),
            (_, Some(n)) => (Scene::random_towns(n, 1), Camera::AllSky),
            (other, None) => return Err(format!("unknown scene {other}").into()),
        };
        let sky = Arc::new(Sky::prepare(&scene, &RenderPlan::everything(&scene)));
        let frame = Frame::whole(camera, width, height);
        fast_tables(&mut renderer, name, &sky, &frame, tables_only)?;
        if tables_only {
            continue;
        }
        // Towns: fast's direct rule only (the other samplers cost as much per town, and paper ten
        // times that).
        let methods: &[&str] = match towns {
            Some(_) => &["fast"],
            None => &["uniform", "paper", "fast"],
        };
        for &method_name in methods {
            let method = if name == "hard" || name == "hard-flat" {
                hard_method(method_name)
            } else {
                Method::from_name(method_name)
            }
            .ok_or("no such method")?;
            let t = Instant::now();
            let cpu = CpuRenderer::new(Evaluator::Direct(sky.clone(), method.clone())).render(
                &frame,
                &no_progress,
                &never_cancelled,
            )?;
            let cpu_s = t.elapsed().as_secs_f64();
            renderer.prepare(&sky, &method)?;
            let (gpu, timing) = second_frame(&mut renderer, &frame)?;
            let stats = compare_images(&gpu.image, &cpu.image, 1e-6);
            println!(
                "{name:9} {method_name:7} {width}x{height} {:?} per direction: CPU {:8.1} ms ({} evals, {} threads) | GPU {} | evals GPU/CPU {:.6} | {}",
                camera.name(),
                1e3 * cpu_s,
                cpu.evaluations,
                rayon_threads(),
                timing.describe(),
                gpu.evaluations as f64 / cpu.evaluations.max(1) as f64,
                stats.describe()
            );
        }
    }
    Ok(())
}

/// The first frame after prepare compiles lazily on some drivers: the second is timed.
fn second_frame(
    renderer: &mut GpuRenderer,
    frame: &Frame,
) -> Result<(skyglow_core::Rendered, GpuTiming), skyglow_gpu::GpuError> {
    renderer.render_to_end(frame, &no_progress)?;
    renderer.render_to_end(frame, &no_progress)
}

/// Fast from its tables (1 %): the tables built once on the CPU, the frame on the CPU and on the
/// GPU from them.
fn fast_tables(
    renderer: &mut GpuRenderer,
    name: &str,
    sky: &Arc<Sky>,
    frame: &Frame,
    tables_only: bool,
) -> Result<(), Box<dyn std::error::Error>> {
    let t = Instant::now();
    let fast = FastSky::build(sky, &FastParams { tolerance: 0.01 });
    let build_s = t.elapsed().as_secs_f64();
    renderer.prepare_tables(sky, &fast)?;
    let (gpu, timing) = second_frame(renderer, frame)?;
    let label = format!(
        "{name:9} fast    {}x{} {:?} from tables (built in {:.1} s on the CPU, {} fields)",
        frame.width,
        frame.height,
        frame.camera.name(),
        build_s,
        fast.fields().len()
    );
    if tables_only {
        println!(
            "{label}: GPU {} | {} evaluations",
            timing.describe(),
            gpu.evaluations
        );
        return Ok(());
    }
    let t = Instant::now();
    let cpu = CpuRenderer::new(Evaluator::Tables(std::sync::Arc::new(fast))).render(
        frame,
        &no_progress,
        &never_cancelled,
    )?;
    let cpu_s = t.elapsed().as_secs_f64();
    let stats = compare_images(&gpu.image, &cpu.image, 1e-6);
    println!(
        "{label}: CPU {:8.1} ms ({} evals, {} threads) | GPU {} | evals GPU/CPU {:.6} | {}",
        1e3 * cpu_s,
        cpu.evaluations,
        rayon_threads(),
        timing.describe(),
        gpu.evaluations as f64 / cpu.evaluations.max(1) as f64,
        stats.describe()
    );
    Ok(())
}

fn rayon_threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
