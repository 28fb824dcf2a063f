//! `skyglow bench --far-sites`: what each method's accuracy costs for a site lit by one far city.
//! One city of 10,000,000 people due north at 50 to 1000 km (curved Earth, K = 1, every effect
//! on), 55 directions from the zenith to the horizon toward, across and away from it; every
//! method against the reference at 1e-9, per direction (the tables: built once, then looked up).

use crate::out::say;
use anyhow::{Context, Result};
use rayon::prelude::*;
use skyglow_core::render::Evaluator;
use skyglow_core::scene::{City, EffectSetting};
use skyglow_core::{Direction, Method, RenderPlan, Scene, Sky};
use skyglow_model::methods::{FastParams, PaperParams, ReferenceParams};
use std::fmt::Write as _;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// Distances of the far city, km.
const DISTANCES_KM: [f64; 6] = [50.0, 100.0, 200.0, 300.0, 600.0, 1000.0];
/// Below this a direction is not held to a relative error, cd/m² (1e-8 of the natural sky).
const FLOOR_CD_M2: f64 = 1e-12;

fn far_scene(distance_km: f64) -> Scene {
    let mut scene = Scene {
        cities: vec![City::point("far", 0.0, distance_km, 1e7)],
        ..Scene::default()
    };
    scene.effects.earth_curvature = EffectSetting::On;
    scene.effects.double_scattering = EffectSetting::On;
    scene
}

fn directions() -> Vec<Direction> {
    let zeniths = [
        0.0, 30.0, 45.0, 60.0, 75.0, 85.0, 88.0, 89.0, 89.5, 89.9, 89.99,
    ];
    zeniths
        .iter()
        .flat_map(|&z| [0.0, 2.0, 30.0, 90.0, 180.0].map(move |az| Direction::from_degrees(z, az)))
        .collect()
}

/// The settings compared: label and method (None: `fast` with its tables).
fn settings() -> Vec<(String, Method, bool)> {
    let mut out = vec![
        (
            "paper, 30% test, horizon rule (the paper's setting)".to_string(),
            Method::from_name("paper").expect("paper"),
            false,
        ),
        (
            "paper, unsplit midpoints dropped (literal reading)".to_string(),
            Method::Paper(PaperParams {
                midpoint_kept: false,
                ..PaperParams::default()
            }),
            false,
        ),
        (
            "uniform, 30 samples, D/20".to_string(),
            Method::from_name("uniform").expect("uniform"),
            false,
        ),
        (
            "reference, rel_tol 1e-4".to_string(),
            Method::Reference(ReferenceParams { rel_tol: 1e-4 }),
            false,
        ),
    ];
    for t in [1e-2, 1e-3, 1e-4] {
        let m = Method::Fast(FastParams { tolerance: t });
        out.push((format!("fast direct rule, tolerance {t}"), m.clone(), false));
        out.push((format!("fast tables, tolerance {t}"), m, true));
    }
    out
}

struct Row {
    distance_km: f64,
    label: String,
    seconds_per_direction: f64,
    build_seconds: f64,
    evaluations_per_direction: f64,
    max_error: f64,
    mean_error: f64,
}

/// Run the far-site table, print it and write `far_sites.csv` and `far_sites.md` under `output`.
pub fn run(output: &Path) -> Result<()> {
    std::fs::create_dir_all(output).with_context(|| format!("creating {}", output.display()))?;
    let dirs = directions();
    let mut rows = Vec::new();
    for &d in &DISTANCES_KM {
        let scene = far_scene(d);
        let sky = Arc::new(Sky::prepare(&scene, &RenderPlan::fixed(&scene)));
        let truth = Method::Reference(ReferenceParams { rel_tol: 1e-9 });
        let reference: Vec<f64> = dirs
            .par_iter()
            .map(|&dir| sky.eval(dir, &truth).luminance_cd_m2)
            .collect();
        for (label, method, tables) in settings() {
            let start = Instant::now();
            let evaluator = if tables {
                Evaluator::new(sky.clone(), &method)
            } else {
                Evaluator::Direct(sky.clone(), method.clone())
            };
            let build_seconds = if tables {
                start.elapsed().as_secs_f64()
            } else {
                0.0
            };
            let looked: Vec<(f64, u64)> =
                dirs.iter().map(|&dir| evaluator.luminance(dir)).collect();
            let values: Vec<f64> = looked.iter().map(|l| l.0).collect();
            let evaluations =
                evaluator.setup_evaluations() + looked.iter().map(|l| l.1).sum::<u64>();
            let seconds = start.elapsed().as_secs_f64() - build_seconds;
            let errors: Vec<f64> = values
                .iter()
                .zip(&reference)
                .map(|(&v, &r)| (v - r).abs() / r.max(FLOOR_CD_M2))
                .collect();
            let row = Row {
                distance_km: d,
                label,
                seconds_per_direction: seconds / dirs.len() as f64,
                build_seconds,
                evaluations_per_direction: evaluations as f64 / dirs.len() as f64,
                max_error: errors.iter().copied().fold(0.0, f64::max),
                mean_error: errors.iter().sum::<f64>() / errors.len() as f64,
            };
            say!(
                "{:6} km  {:55} max {:.2e}  {:.1} evaluations a direction",
                d,
                row.label,
                row.max_error,
                row.evaluations_per_direction
            );
            rows.push(row);
        }
    }
    let mut csv = String::from(
        "distance_km,setting,seconds_per_direction,table_build_seconds,evaluations_per_direction,max_rel_error,mean_rel_error\n",
    );
    let mut md = String::from(
        "| distance | method | s / direction | table build s | evals / direction | max err | mean err |\n|---:|---|---:|---:|---:|---:|---:|\n",
    );
    for r in &rows {
        writeln!(
            csv,
            "{},\"{}\",{:.3e},{:.3},{:.1},{:.3e},{:.3e}",
            r.distance_km,
            r.label,
            r.seconds_per_direction,
            r.build_seconds,
            r.evaluations_per_direction,
            r.max_error,
            r.mean_error
        )?;
        writeln!(
            md,
            "| {} km | {} | {:.2e} | {} | {:.0} | {:.2e} | {:.2e} |",
            r.distance_km,
            r.label,
            r.seconds_per_direction,
            if r.build_seconds > 0.0 {
                format!("{:.2}", r.build_seconds)
            } else {
                "-".into()
            },
            r.evaluations_per_direction,
            r.max_error,
            r.mean_error
        )?;
    }
    for (name, text) in [("far_sites.csv", &csv), ("far_sites.md", &md)] {
        skyglow_core::render::output::write_atomically(&output.join(name), |w| {
            std::io::Write::write_all(w, text.as_bytes()).map_err(|e| e.to_string())
        })?;
    }
    crate::out::stdout(&md)?;
    Ok(())
}
