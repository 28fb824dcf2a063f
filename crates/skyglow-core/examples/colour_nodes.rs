//! Measures the colour node sets' error against the dense spectral reference (81 nodes) on the
//! test scenes, for each lamp and band: `cargo run --release -p skyglow-core --example colour_nodes`.

use skyglow_core::Method;
use skyglow_core::products::colour::{
    ALL_BANDS, ColourPlan, Nodes, node_errors, node_test_directions, node_test_scenes,
};
use skyglow_model::spectrum::{BUILTIN_LAMPS, Lamp};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let method = Method::from_name("reference").expect("reference");
    let dirs = node_test_directions();
    // Candidates: `-:COUNT:LO-HI` (Chebyshev in ln λ) or `-:λ1,λ2,...`.
    let specs: Vec<String> = if args.len() > 1 {
        args[1..].to_vec()
    } else {
        ["-:3:400-700", "-:4:400-700", "-:4:390-720", "-:5:380-780"]
            .map(String::from)
            .to_vec()
    };
    let candidates: Vec<(String, Nodes)> = specs
        .iter()
        .map(|spec| {
            let parts: Vec<&str> = spec.split(':').collect();
            let q: f64 = parts[0].parse().unwrap_or(0.0);
            let mut nodes = if parts.len() == 3 {
                let (lo, hi) = parts[2].split_once('-').expect("LO-HI");
                Nodes::chebyshev(
                    parts[1].parse().expect("count"),
                    lo.parse().expect("lo"),
                    hi.parse().expect("hi"),
                )
            } else {
                Nodes {
                    wavelengths_nm: parts[1]
                        .split(',')
                        .map(|v| v.parse().expect("nm"))
                        .collect(),
                    ..Nodes::default()
                }
            };
            nodes.coordinate_exponent = q;
            (spec.clone(), nodes)
        })
        .collect();
    let only: Option<String> = std::env::var("SCENES").ok();
    let lamps: Vec<Lamp> = BUILTIN_LAMPS
        .iter()
        .map(|(n, _, _)| Lamp::builtin(n).expect("lamp"))
        .collect();
    for (name, scene) in node_test_scenes() {
        if let Some(o) = &only
            && !o.split(',').any(|n| n == name)
        {
            continue;
        }
        for (cname, nodes) in &candidates {
            let errors = node_errors(&scene, nodes, &lamps, &dirs, &method);
            let gain = ColourPlan::new(&scene, nodes.clone()).error_gain();
            for (lamp, worst) in lamps.iter().zip(errors) {
                let cells: Vec<String> = ALL_BANDS
                    .iter()
                    .zip(worst)
                    .map(|(b, e)| format!("{} {:.4}%", b.name(), 100.0 * e))
                    .collect();
                println!(
                    "{name:14} {:10} {cname:16} {:?} gain {gain:.3}: {}",
                    lamp.name,
                    nodes.wavelengths_nm,
                    cells.join("  ")
                );
            }
        }
    }
}
