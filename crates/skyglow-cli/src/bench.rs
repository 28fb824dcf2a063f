//! `skyglow bench`: what accuracy costs in time. Every method at a ladder of its settings, timed on
//! whole frames and compared pixel by pixel with a tight-tolerance reference render; a CSV, a
//! log-log plot of error against time, and a table.

use crate::args::BenchArgs;
use crate::ladder::{Measurement, PixelSet, Setting, Target, ladder, render_pixels};
use crate::out::say;
use crate::render::parse_size;
use crate::scene_arg;
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use skyglow_core::plan::{CityModel, Views};
use skyglow_core::render::compare::{ERROR_FLOOR_CD_M2, ErrorStats};
use skyglow_core::render::no_progress;
use skyglow_core::{Camera, Frame, Method, RenderPlan, Sky};
use skyglow_model::methods::{FastParams, ReferenceParams, UniformParams, UpperEnd};
use std::fmt::Write as _;
use std::sync::Arc;
use std::time::Instant;

/// One row of the results.
struct Row {
    measurement: Measurement,
    /// "frame" (whole frames timed) or "extrapolated" (from the compared pixels).
    timing: &'static str,
    /// Which plan the row was rendered with.
    plan: &'static str,
    /// What it ran on: `cpu` or the GPU adapter's label.
    device: String,
}

pub fn run(args: BenchArgs) -> Result<()> {
    if args.far_sites {
        return crate::far_sites::run(&args.output);
    }
    if args.scale {
        let (width, height) = parse_size(args.size.as_deref().unwrap_or("256x256"))?;
        return crate::scale::run(&args.output, width.min(height), args.max_towns, args.region);
    }
    let named = scene_arg::resolve_with_site(args.scene.as_deref(), &args.site)?;
    if let Some(t) = args.reference_tolerance {
        anyhow::ensure!(
            t > 0.0 && t < 1.0,
            "--reference-tolerance must be between 0 and 1 (exclusive), got {t}"
        );
    }
    let default_size = if args.quick { "32x32" } else { "256x256" };
    let (width, height) = parse_size(args.size.as_deref().unwrap_or(default_size))?;
    let camera = Camera::AllSky;
    let out_dir = args.output.clone();
    std::fs::create_dir_all(&out_dir).with_context(|| format!("creating {}", out_dir.display()))?;
    let views = Views::of_camera(&camera, width, height);
    let plan = RenderPlan::new(&named.scene, &views);
    let sky = Arc::new(Sky::prepare(&named.scene, &plan));
    let all_on = Arc::new(Sky::prepare(
        &named.scene,
        &RenderPlan::everything(&named.scene),
    ));
    let disks = plan.cities.iter().any(|c| c.model == CityModel::Disk);
    let budget = if args.quick { 4.0 } else { args.frame_budget_s };
    let runs = if args.quick { 1 } else { 3 };

    // The compared pixels: all of them unless the reference is expensive (disks), then a stratified
    // grid of about --compare-pixels (200 for --quick).
    let target = if args.quick {
        200.0
    } else {
        args.compare_pixels as f64
    };
    let total_sky = PixelSet::stratified(&camera, width, height, 1)
        .indices
        .len();
    let stride = if disks {
        ((total_sky as f64 / target).sqrt().ceil() as usize).max(1)
    } else {
        1
    };
    let pixels = PixelSet::stratified(&camera, width, height, stride);
    let reference_method = Method::Reference(ReferenceParams {
        rel_tol: args
            .reference_tolerance
            .unwrap_or(if args.quick || disks { 1e-5 } else { 1e-7 }),
    });
    say!(
        "bench: {} at {width}x{height} all-sky; reference ({}) at {} of {total_sky} sky pixels (every {stride}th in x and y)",
        named.name,
        reference_method.describe(),
        pixels.indices.len()
    );
    let t0 = Instant::now();
    let (reference, _) = render_pixels(&sky, &camera, width, height, &reference_method, &pixels);
    let (reference_all_on, _) =
        render_pixels(&all_on, &camera, width, height, &reference_method, &pixels);
    say!("reference computed in {:.1} s", t0.elapsed().as_secs_f64());

    let settings = ladder(args.quick);
    let bar = ProgressBar::new(settings.len() as u64 + 1);
    bar.set_style(
        ProgressStyle::with_template("{spinner} {pos}/{len} settings [{bar:30}] {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    let frame = Frame::whole(camera, width, height);
    let target = Target {
        sky: &sky,
        frame,
        pixels: &pixels,
        reference: &reference,
    };
    let mut rows = Vec::new();
    for setting in &settings {
        bar.set_message(format!("{} {}", setting.method, setting.label));
        rows.push(bench_setting(&target, setting, runs, budget, "auto"));
        bar.inc(1);
    }
    // What the plan saves: the fast method at 1 % with every effect on, against the auto plan.
    let fast_1 = Setting {
        method: "fast",
        label: "tolerance 0.01, every effect on".into(),
        value: Method::Fast(FastParams { tolerance: 0.01 }),
        paper_setting: false,
    };
    bar.set_message("fast with every effect on");
    let all_on_target = Target {
        sky: &all_on,
        reference: &reference_all_on,
        ..target
    };
    rows.push(bench_setting(
        &all_on_target,
        &fast_1,
        runs,
        budget,
        "all effects on",
    ));
    bar.finish_and_clear();
    if args.no_gpu {
        say!("gpu: skipped (--no-gpu)");
    } else {
        // A GPU frame of a method whose CPU frame was too long to time whole is skipped too: on a
        // software adapter it would take as long.
        let too_long: Vec<&'static str> = rows
            .iter()
            .filter(|r| r.timing == "extrapolated" && r.measurement.setting.paper_setting)
            .map(|r| r.measurement.setting.method)
            .collect();
        match gpu_rows(&target, runs, &too_long) {
            Ok((adapter, gpu)) => {
                say!("gpu: timed on {adapter}");
                rows.extend(gpu);
            }
            Err(e) => say!("gpu: not timed ({e})"),
        }
    }

    let plan_error = ErrorStats::compare(&reference, &reference_all_on, ERROR_FLOOR_CD_M2);
    let csv = results_csv(&rows, &named.name, width, height, &reference_method);
    let csv_path = out_dir.join("results.csv");
    skyglow_core::render::output::write_atomically(&csv_path, |w| {
        use std::io::Write;
        w.write_all(csv.as_bytes()).map_err(|e| e.to_string())
    })?;
    let plot_path = out_dir.join("accuracy_vs_time.png");
    crate::plot::accuracy_vs_time(
        &plot_path,
        &rows_for_plot(&rows),
        &format!("{} · {width}x{height} all-sky", named.name),
    )?;
    crate::out::stdout(&(table(&rows) + &summary(&rows, &plan, plan_error)))?;
    say!("wrote {} and {}", csv_path.display(), plot_path.display());
    Ok(())
}

/// The GPU's samplers (`fast` from its tables where the CPU tabulates) at their default
/// settings, timed with the adapter's timestamps where it has them (median of `runs` after a
/// warm-up frame) and compared with the same reference. Returns the adapter's label and the rows.
fn gpu_rows(
    target: &Target,
    runs: usize,
    skip: &[&str],
) -> Result<(String, Vec<Row>), skyglow_gpu::GpuError> {
    // The `--backend gpu` policy: any usable adapter, software ones too (flagged in the label);
    // never OpenGL.
    let (_, Some(ctx)) = skyglow_gpu::Backend::Gpu.resolve(None)? else {
        return Ok((String::new(), Vec::new()));
    };
    let mut renderer = skyglow_gpu::GpuRenderer::new(ctx)?;
    let adapter = ctx.summary().label();
    let mut rows = Vec::new();
    for (method, label, value, paper_setting) in [
        (
            "gpu uniform",
            "30 samples, D/20",
            Method::from_name("uniform"),
            false,
        ),
        (
            "gpu paper",
            "threshold 30%, horizon rule",
            Method::from_name("paper"),
            true,
        ),
        (
            "gpu fast",
            "tables (as the CPU: built on the CPU, looked up on the GPU), tolerance 0.01",
            Method::from_name("fast"),
            false,
        ),
    ] {
        let Some(value) = value else { continue };
        if skip.contains(&value.name()) {
            say!("{method}: skipped (its CPU frame passed the frame budget)");
            continue;
        }
        // Every method as the CPU renders it: fast from its tables where the CPU tabulates.
        renderer.prepare_for_pixels(target.sky, &value, target.frame.sky_pixels())?;
        // Warm-up: the first frame compiles the pipeline on some drivers.
        let (first, _) = renderer.render_to_end(&target.frame, &no_progress)?;
        let mut times = Vec::new();
        for _ in 0..runs {
            let (_, timing) = renderer.render_to_end(&target.frame, &no_progress)?;
            times.push(timing.gpu_seconds);
        }
        let setting = Setting {
            method,
            label: label.to_string(),
            value,
            paper_setting,
        };
        rows.push(Row {
            measurement: target.measurement(&setting, &first.image, first.evaluations, times),
            timing: "gpu",
            plan: "auto",
            device: adapter.clone(),
        });
    }
    Ok((adapter, rows))
}

fn bench_setting(
    target: &Target,
    setting: &Setting,
    runs: usize,
    budget_s: f64,
    plan: &'static str,
) -> Row {
    let Target {
        sky,
        frame,
        pixels,
        reference,
    } = *target;
    let (camera, width, height) = (&frame.camera, frame.width, frame.height);
    let per_direction = !matches!(setting.value, Method::Fast(_));
    if per_direction {
        // Time the compared pixels first: if a whole frame would take longer than the budget, the
        // frame time is extrapolated from them (the cost of a pixel does not depend on the others).
        let start = Instant::now();
        let (values, evaluations) =
            render_pixels(sky, camera, width, height, &setting.value, pixels);
        let seconds = start.elapsed().as_secs_f64();
        let sky_pixels = PixelSet::stratified(camera, width, height, 1).indices.len();
        let predicted = seconds * sky_pixels as f64 / pixels.indices.len().max(1) as f64;
        if predicted > budget_s {
            return Row {
                measurement: Measurement {
                    setting: setting.clone(),
                    seconds: predicted,
                    runs: 1,
                    evaluations_per_pixel: evaluations as f64 / pixels.indices.len().max(1) as f64,
                    errors: ErrorStats::compare(&values, reference, ERROR_FLOOR_CD_M2),
                },
                timing: "extrapolated",
                plan,
                device: "cpu".to_string(),
            };
        }
    }
    Row {
        measurement: target.measure(setting, runs, budget_s / 4.0),
        timing: "frame",
        plan,
        device: "cpu".to_string(),
    }
}

fn results_csv(
    rows: &[Row],
    scene: &str,
    width: usize,
    height: usize,
    reference: &Method,
) -> String {
    let mut out = String::from(
        "scene,method,setting,paper_setting,plan,seconds_per_frame,timing,runs,evaluations_per_pixel,max_rel_error,p99_rel_error,mean_rel_error,max_mag_error,pixels_compared,floor_cd_m2,width,height,reference,device\n",
    );
    let quote = |s: &str| format!("\"{}\"", s.replace('"', "\"\""));
    for r in rows {
        let m = &r.measurement;
        let e = &m.errors;
        let _ = writeln!(
            out,
            "{},{},{},{},{},{:.6},{},{},{:.1},{:.4e},{:.4e},{:.4e},{:.4e},{},{:e},{width},{height},{},{}",
            quote(scene),
            m.setting.method,
            quote(&m.setting.label),
            m.setting.paper_setting,
            quote(r.plan),
            m.seconds,
            r.timing,
            m.runs,
            m.evaluations_per_pixel,
            e.max,
            e.p99,
            e.mean,
            e.max_mag,
            e.pixels,
            ERROR_FLOOR_CD_M2,
            quote(&reference.describe()),
            quote(&r.device)
        );
    }
    out
}

fn rows_for_plot(rows: &[Row]) -> Vec<crate::plot::Point> {
    rows.iter()
        .filter(|r| r.plan == "auto")
        .map(|r| crate::plot::Point {
            method: series(&r.measurement.setting),
            seconds: r.measurement.seconds,
            max_error: r.measurement.errors.max,
            paper_setting: r.measurement.setting.paper_setting,
            extrapolated: r.timing == "extrapolated",
        })
        .collect()
}

/// The plot's curve of a setting: one per method, with the uniform sampler's two spacings apart
/// (D/20, and spread to the paper's upper end), which are different methods in all but name.
fn series(setting: &Setting) -> String {
    match setting.value {
        Method::Uniform(UniformParams {
            spread_to: Some(UpperEnd::HeightKm(h)),
            ..
        }) => format!("uniform to h = {h} km"),
        Method::Uniform(UniformParams {
            spread_to: Some(UpperEnd::DistanceMultiple(m)),
            ..
        }) => format!("uniform to {m} D"),
        _ => setting.method.to_string(),
    }
}

fn table(rows: &[Row]) -> String {
    let mut out = String::new();
    let _ = writeln!(
        out,
        "{:10} {:40} {:>11} {:>6} {:>10} {:>10} {:>10} {:>10} {:>9}",
        "method",
        "setting",
        "s/frame",
        "runs",
        "evals/px",
        "max err",
        "p99 err",
        "mean err",
        "max mag"
    );
    for r in rows {
        let m = &r.measurement;
        let label = format!(
            "{}{}",
            m.setting.label,
            if m.setting.paper_setting { " *" } else { "" }
        );
        let _ = writeln!(
            out,
            "{:10} {:40} {:>10.4}{} {:>6} {:>10.1} {:>10.2e} {:>10.2e} {:>10.2e} {:>9.4}",
            m.setting.method,
            label,
            m.seconds,
            if r.timing == "extrapolated" { "~" } else { " " },
            m.runs,
            m.evaluations_per_pixel,
            m.errors.max,
            m.errors.p99,
            m.errors.mean,
            m.errors.max_mag
        );
    }
    let _ = writeln!(
        out,
        "(* the paper's own setting; ~ extrapolated from the compared pixels)"
    );
    if let Some(gpu) = rows.iter().find(|r| r.timing == "gpu") {
        let _ = writeln!(out, "(gpu rows: on {})", gpu.device);
    }
    out
}

fn summary(rows: &[Row], plan: &RenderPlan, plan_error: ErrorStats) -> String {
    let mut out = String::new();
    let auto: Vec<&Row> = rows.iter().filter(|r| r.plan == "auto").collect();
    let paper = auto
        .iter()
        .find(|r| r.measurement.setting.paper_setting && r.measurement.setting.method == "paper");
    if let Some(p) = paper {
        let _ = writeln!(
            out,
            "paper's published setting: {:.4} s per frame, max error {:.2e} (p99 {:.2e}, mean {:.2e}, {:.3} mag)",
            p.measurement.seconds,
            p.measurement.errors.max,
            p.measurement.errors.p99,
            p.measurement.errors.mean,
            p.measurement.errors.max_mag
        );
        for bound in [0.01, 0.05] {
            let best = auto
                .iter()
                .filter(|r| {
                    r.measurement.setting.method == "fast" && r.measurement.errors.max <= bound
                })
                .min_by(|a, b| a.measurement.seconds.total_cmp(&b.measurement.seconds));
            match best {
                Some(f) => {
                    let _ = writeln!(
                        out,
                        "fast at <= {:.0}% max error: {} in {:.4} s, {:.0}x faster than the paper's setting",
                        bound * 100.0,
                        f.measurement.setting.label,
                        f.measurement.seconds,
                        p.measurement.seconds / f.measurement.seconds
                    );
                }
                None => {
                    let _ = writeln!(
                        out,
                        "fast reached no setting at <= {:.0}% max error",
                        bound * 100.0
                    );
                }
            }
        }
    }
    let on = rows.iter().find(|r| r.plan == "all effects on");
    let auto_fast = auto.iter().find(|r| {
        r.measurement.setting.method == "fast" && r.measurement.setting.label == "tolerance 0.01"
    });
    if let (Some(on), Some(a)) = (on, auto_fast) {
        let _ = writeln!(
            out,
            "render plan: fast at 1% takes {:.4} s with the plan against {:.4} s with every effect on ({:.1}x); the plan's own error against everything on: max {:.2e}, within its tolerance {}",
            a.measurement.seconds,
            on.measurement.seconds,
            on.measurement.seconds / a.measurement.seconds,
            plan_error.max,
            plan.tolerance
        );
    }
    out
}
