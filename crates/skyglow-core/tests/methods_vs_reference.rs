//! The `paper`, `uniform` and `fast` methods against `reference` on the default scene, over a grid
//! of directions from the zenith to the horizon: each method's error is printed, and bounded.

use skyglow_core::{Direction, Method, Scene, Sky};

struct Stats {
    max: f64,
    mean: f64,
    worst: (f64, f64),
    evaluations: f64,
}

fn compare(sky: &Sky, method: &Method, directions: &[(f64, f64)], truth: &[f64]) -> Stats {
    let mut max: f64 = 0.0;
    let mut sum = 0.0;
    let mut worst = (0.0, 0.0);
    let mut evaluations = 0u64;
    for (&(z, az), &want) in directions.iter().zip(truth) {
        let e = sky.eval(Direction::from_degrees(z, az), method);
        assert!(e.luminance_cd_m2.is_finite() && e.luminance_cd_m2 >= 0.0);
        let rel = (e.luminance_cd_m2 - want).abs() / want;
        if rel > max {
            max = rel;
            worst = (z, az);
        }
        sum += rel;
        evaluations += e.evaluations;
    }
    Stats {
        max,
        mean: sum / truth.len() as f64,
        worst,
        evaluations: evaluations as f64 / truth.len() as f64,
    }
}

#[test]
fn paper_uniform_and_fast_against_reference_on_the_default_scene() {
    let scene = Scene::default();
    let sky = Sky::prepare(&scene, &skyglow_core::RenderPlan::fixed(&scene));
    let mut directions = Vec::new();
    for z in [0.0, 20.0, 40.0, 60.0, 75.0, 85.0, 88.0, 89.5] {
        for az in (0..12).map(|i| i as f64 * 30.0 + 7.0) {
            directions.push((z, az));
        }
    }
    // Over each city too (azimuths 45°, 11.3°, 0°), near the horizon.
    for az in [45.0, 11.31, 0.0] {
        for z in [80.0, 87.5, 89.0, 89.9] {
            directions.push((z, az));
        }
    }
    let reference = Method::from_name("reference").expect("reference");
    let truth: Vec<f64> = directions
        .iter()
        .map(|&(z, az)| {
            sky.eval(Direction::from_degrees(z, az), &reference)
                .luminance_cd_m2
        })
        .collect();
    println!(
        "{:8} {:>10} {:>10} {:>12} {:>14}",
        "method", "max err", "mean err", "worst (z,az)", "evals/dir"
    );
    // Bounds: fast keeps to its tolerance. The paper's sampler and the uniform baseline measure
    // (2026-12) max 1.17 (117 %, over city B at z = 89.9°, where trapezoids on D/16 intervals meet a
    // peak 18 m wide) and 0.33; they are bounded at about twice that, so a regression shows.
    for (name, bound) in [("fast", 0.01), ("paper", 2.5), ("uniform", 0.7)] {
        let method = Method::from_name(name).expect("method");
        let s = compare(&sky, &method, &directions, &truth);
        println!(
            "{name:8} {:>10.3e} {:>10.3e} {:>12} {:>14.1}",
            s.max,
            s.mean,
            format!("({:.1},{:.0})", s.worst.0, s.worst.1),
            s.evaluations
        );
        assert!(
            s.max <= bound,
            "{name}: max relative error {} above {bound}",
            s.max
        );
    }
}
