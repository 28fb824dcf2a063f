//! Time one 512x512 all-sky frame of `fast` at 1 % for n of the benchmark's random towns
//! (`Scene::random_towns(n, 1)`, default a million): the plan, then the fields and the frame.
//! `skyglow bench --scale` stops at 100,000 towns, where its reference comparison still fits in
//! minutes; this is the #13 target's million, without the comparison.
//!
//!     cargo run --release -p skyglow-core --example million_towns -- [N]
//!
//! `SKYGLOW_CACHE_DIR=off` builds every kernel afresh (a first run); run it under
//! `/usr/bin/time -v` for the peak memory.

use skyglow_core::job::render_sky;
use skyglow_core::render::{never_cancelled, no_progress};
use skyglow_core::{Camera, Cpu, Method, RenderJob, Scene, Sky};
use std::sync::Arc;
use std::time::Instant;

fn main() {
    // Kernels kept between runs as the command line keeps them (SKYGLOW_CACHE_DIR=off: none).
    skyglow_core::fast::cache::KernelCache::user().install();
    let towns: usize = match std::env::args().nth(1) {
        Some(n) => n.parse().expect("N: a number of towns"),
        None => 1_000_000,
    };
    let (width, height) = (512, 512);
    let start = Instant::now();
    let scene = Scene::random_towns(towns, 1);
    let method = Method::from_name("fast").expect("the fast method");
    let job = RenderJob::new(scene.clone(), method.clone(), Camera::AllSky, width, height);
    let plan = job.plan();
    let planned_s = start.elapsed().as_secs_f64();
    let sky = Arc::new(Sky::prepare(&scene, &plan));
    let simulated = sky.simulated.iter().filter(|&&s| s).count();
    let frame_start = Instant::now();
    let cpu = Cpu::because("the example renders on the CPU");
    let (rendered, _) = render_sky(
        &cpu,
        &sky,
        &method,
        &job.frame,
        &no_progress,
        &never_cancelled,
    )
    .expect("a CPU render that is never cancelled ends");
    let frame_s = frame_start.elapsed().as_secs_f64();
    println!(
        "{towns} towns ({simulated} simulated), {}x{} all-sky: scene and plan {planned_s:.1} s, \
         fields and frame {frame_s:.1} s, {:.1} s in all",
        rendered.image.width,
        rendered.image.height,
        start.elapsed().as_secs_f64()
    );
}
