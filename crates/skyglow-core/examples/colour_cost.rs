//! The cost of a colour render against the V-band render (fast method, all-sky, the default
//! scene): the nodes rendered together (`colour::render_bands_cpu`, what `render --colour` does
//! on the CPU), then each wavelength node's sky on its own:
//! `cargo run --release -p skyglow-core --example colour_cost -- [SIZE] [TOLERANCE]`.

use skyglow_core::plan::Views;
use skyglow_core::products::colour::{ColourPlan, Nodes, node_tolerance};
use skyglow_core::render::{no_progress, render_frame};
use skyglow_core::{Camera, Frame, Method, RenderPlan, Scene, Sky};
use std::sync::Arc;

/// `scene` and the fast method, both at tolerance `t`.
fn at_tolerance(scene: &Scene, t: f64) -> (Scene, Method) {
    let mut s = scene.clone();
    s.render.tolerance = t;
    (
        s,
        Method::Fast(skyglow_model::methods::FastParams { tolerance: t }),
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let size: usize = args.get(1).and_then(|a| a.parse().ok()).unwrap_or(256);
    let tolerance: f64 = args.get(2).and_then(|a| a.parse().ok()).unwrap_or(0.01);
    let scene = Scene::default();
    let frame = Frame::whole(Camera::AllSky, size, size);
    let views = Views::of_camera(&Camera::AllSky, size, size);
    let run = |s: &Scene, t: f64| {
        let (s, method) = at_tolerance(s, t);
        let start = std::time::Instant::now();
        let sky = Arc::new(Sky::prepare(
            &s,
            &RenderPlan::for_method(&s, &views, &method),
        ));
        let r = render_frame(sky, &method, &frame, &no_progress);
        (start.elapsed().as_secs_f64(), r.evaluations)
    };
    let (v_s, v_e) = run(&scene, tolerance);
    println!("V band at {tolerance}: {v_s:.3} s, {v_e} evaluations");
    let (s, method) = at_tolerance(&scene, tolerance);
    let start = std::time::Instant::now();
    let together = skyglow_core::products::colour::render_bands_cpu(
        &s,
        &frame,
        &method,
        &no_progress,
        &skyglow_core::render::never_cancelled,
    )
    .expect("never cancelled");
    let secs = start.elapsed().as_secs_f64();
    println!(
        "colour, the nodes together: {secs:.3} s ({:.2}x), {} evaluations ({:.2}x; a walk for all nodes counts once)",
        secs / v_s,
        together.evaluations,
        together.evaluations as f64 / v_e as f64
    );
    let nodes = match std::env::var("NODES") {
        Ok(list) => Nodes {
            wavelengths_nm: list.split(',').map(|v| v.parse().expect("nm")).collect(),
            ..Nodes::default()
        },
        Err(_) => Nodes::default(),
    };
    let plan = ColourPlan::new(&scene, nodes);
    for (s, w) in plan
        .node_scenes(&scene)
        .iter()
        .zip(&plan.nodes.wavelengths_nm)
    {
        for t in [tolerance, node_tolerance(tolerance)] {
            let (secs, e) = run(s, t);
            println!(
                "node {w} nm at {t}: {secs:.3} s ({:.2}x), {e} evaluations ({:.2}x)",
                secs / v_s,
                e as f64 / v_e as f64
            );
        }
    }
}
