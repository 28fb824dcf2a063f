//! `skyglow bench --scale`: how a render's time grows with the number of towns. For n = 10 to
//! 100,000 point towns ([`Scene::random_towns`], seed 1, or with `--region` [`Scene::towns`]) an
//! all-sky frame with `fast` at one
//! tolerance: the plan's time, the frame's time (the field or the tables built, every pixel),
//! and the error against the reference on a stratified sample of the frame's pixels.

use crate::out::say;
use crate::plot::time_vs_count;
use anyhow::Result;
use rayon::prelude::*;
use skyglow_core::job::render_sky;
use skyglow_core::render::camera::Camera;
use skyglow_core::render::{never_cancelled, no_progress};
use skyglow_core::{Cpu, Direction, Method, RenderJob, RenderPlan, Scene, Sky};
use skyglow_model::methods::{FastParams, ReferenceParams};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// The fast method's tolerance for every row.
const TOLERANCE: f64 = 0.01;
/// The reference's tolerance: 1e-5 keeps it within 1e-3 of the tolerance and affordable for
/// 100,000 towns a pixel.
const REFERENCE_TOLERANCE: f64 = 1e-5;

/// One measured count.
struct Row {
    towns: usize,
    plan_seconds: f64,
    frame_seconds: f64,
    evaluations_per_pixel: f64,
    max_error: f64,
    compared: usize,
}

/// Stratified sample of the frame's sky pixels: a √k × √k grid of cells, the pixel at a fixed
/// low-discrepancy offset inside each, plus the pixels just inside the horizon.
fn sample_pixels(camera: &Camera, size: usize, count: usize) -> Vec<(usize, usize, Direction)> {
    let side = (count as f64).sqrt().ceil() as usize;
    let cell = size as f64 / side as f64;
    let mut out = Vec::new();
    for j in 0..side {
        for i in 0..side {
            let k = (j * side + i) as f64;
            let x = ((i as f64 + (k * 0.618_034).fract()) * cell) as usize;
            let y = ((j as f64 + (k * 0.754_878).fract()) * cell) as usize;
            if let Some(d) = camera.direction(x.min(size - 1), y.min(size - 1), size, size) {
                out.push((x, y, d));
            }
        }
    }
    // The horizon ring: the grazing lines of sight, where the fields work hardest.
    for k in 0..side {
        let x = size / 2 + ((size as f64 / 2.0 - 1.0) * (k as f64 * 0.7).cos()) as usize;
        let y = size / 2 + ((size as f64 / 2.0 - 1.0) * (k as f64 * 0.7).sin()) as usize;
        if let Some(d) = camera.direction(x.min(size - 1), y.min(size - 1), size, size) {
            out.push((x, y, d));
        }
    }
    out
}

/// The towns of a row: log-uniform in distance from 3 to 500 km (a third of them within 20 km),
/// or with `region` area-uniform from 5 to 200 km (1 % within 20 km).
fn towns_scene(towns: usize, region: bool) -> Scene {
    if region {
        Scene::towns(towns)
    } else {
        Scene::random_towns(towns, 1)
    }
}

/// The name of [`towns_scene`]'s generator, for the table.
fn towns_scene_name(region: bool) -> &'static str {
    if region {
        "Scene::towns(n)"
    } else {
        "Scene::random_towns(n, 1)"
    }
}

fn measure(towns: usize, region: bool, size: usize, compare: usize) -> Row {
    let scene = towns_scene(towns, region);
    let camera = Camera::AllSky;
    let fast = Method::Fast(FastParams {
        tolerance: TOLERANCE,
    });
    let job = RenderJob::new(scene.clone(), fast.clone(), camera, size, size);
    let views = job.views.clone();
    let start = Instant::now();
    let plan = job.plan();
    let plan_seconds = start.elapsed().as_secs_f64();
    let sky = Arc::new(Sky::prepare(&scene, &plan));
    let start = Instant::now();
    let (frame, _) = render_sky(
        &Cpu::because("the bench measures the CPU"),
        &sky,
        &fast,
        &job.frame,
        &no_progress,
        &never_cancelled,
    )
    .expect("a CPU render that is never cancelled ends");
    let frame_seconds = start.elapsed().as_secs_f64();
    let sky_pixels = frame.image.in_sky.iter().filter(|&&s| s).count().max(1);
    let reference = Method::Reference(ReferenceParams {
        rel_tol: REFERENCE_TOLERANCE,
    });
    let truth = Sky::prepare(&scene, &RenderPlan::for_method(&scene, &views, &reference));
    let samples = sample_pixels(&camera, size, compare);
    let max_error = samples
        .par_iter()
        .map(|&(x, y, dir)| {
            let exact = truth.eval(dir, &reference).luminance_cd_m2;
            let got = frame.image.get(x, y) as f64;
            // The image stores f32: below its rounding a difference is not an error.
            ((got - exact).abs() - 1e-7 * exact).max(0.0) / exact.max(1e-300)
        })
        .reduce(|| 0.0, f64::max);
    Row {
        towns,
        plan_seconds,
        frame_seconds,
        evaluations_per_pixel: frame.evaluations as f64 / sky_pixels as f64,
        max_error,
        compared: samples.len(),
    }
}

/// Run the scale table for n = 10 … `max_towns`, print it and write `scale.csv`, `scale.md` and
/// `scale.png` (time against n, log-log) under `output`.
pub fn run(output: &Path, size: usize, max_towns: usize, region: bool) -> Result<()> {
    std::fs::create_dir_all(output)?;
    let mut rows = Vec::new();
    let mut n = 10;
    while n <= max_towns {
        say!("{n} towns: planning, rendering {size}x{size}, comparing with the reference...");
        let compare = if n >= 10_000 { 16 } else { 64 };
        let row = measure(n, region, size, compare);
        say!(
            "  plan {:.2} s, frame {:.2} s, {:.0} evaluations a sky pixel, max error {:.2e} on {} pixels",
            row.plan_seconds,
            row.frame_seconds,
            row.evaluations_per_pixel,
            row.max_error,
            row.compared
        );
        rows.push(row);
        n *= 10;
    }
    let mut csv = String::from(
        "towns,plan_s,frame_s,total_s,evaluations_per_sky_pixel,max_error,compared_pixels\n",
    );
    let mut md = format!(
        "All-sky {size}x{size}, `fast` at tolerance {TOLERANCE}, towns of `{}`; \
         error: the worst of the compared pixels against the reference at {REFERENCE_TOLERANCE:e}.\n\n\
         | towns | plan (s) | frame (s) | total (s) | evaluations / sky pixel | max error | pixels compared |\n\
         |---:|---:|---:|---:|---:|---:|---:|\n",
        towns_scene_name(region)
    );
    for r in &rows {
        let total = r.plan_seconds + r.frame_seconds;
        writeln!(
            csv,
            "{},{:.4},{:.4},{:.4},{:.1},{:.3e},{}",
            r.towns,
            r.plan_seconds,
            r.frame_seconds,
            total,
            r.evaluations_per_pixel,
            r.max_error,
            r.compared
        )?;
        writeln!(
            md,
            "| {} | {:.2} | {:.2} | {:.2} | {:.0} | {:.2e} | {} |",
            r.towns,
            r.plan_seconds,
            r.frame_seconds,
            total,
            r.evaluations_per_pixel,
            r.max_error,
            r.compared
        )?;
    }
    for (name, text) in [("scale.csv", &csv), ("scale.md", &md)] {
        skyglow_core::render::output::write_atomically(&output.join(name), |w| {
            std::io::Write::write_all(w, text.as_bytes()).map_err(|e| e.to_string())
        })?;
    }
    let series: Vec<(f64, f64, f64)> = rows
        .iter()
        .map(|r| (r.towns as f64, r.plan_seconds, r.frame_seconds))
        .collect();
    time_vs_count(
        &output.join("scale.png"),
        &series,
        &format!("Time against the number of towns (all-sky {size}x{size}, fast at {TOLERANCE})"),
    )?;
    crate::out::stdout(&md)?;
    Ok(())
}
