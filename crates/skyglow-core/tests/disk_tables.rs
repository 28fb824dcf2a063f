//! A disk city's table seen from inside the disk: it reaches the horizon, and keeps the tolerance
//! there, where the grazing lines of sight run over lit ground.

use rayon::prelude::*;
use skyglow_core::methods::FastParams;
use skyglow_core::plan::Views;
use skyglow_core::scene::{City, Scene};
use skyglow_core::tables::FastSky;
use skyglow_core::{Direction, Method, RenderPlan, Sky};

/// The observer 1 km from the centre of a town of 3 km radius (the hard scene's home town), planned
/// as a render plans it.
fn inside_a_town() -> Sky {
    let scene = Scene {
        cities: vec![City::point("home", 0.8, -0.6, 40_000.0).with_radius(3.0)],
        ..Scene::default()
    };
    let method = Method::Fast(FastParams { tolerance: 0.01 });
    Sky::prepare(
        &scene,
        &RenderPlan::for_method(&scene, &Views::hemisphere(), &method),
    )
}

#[test]
fn a_disks_table_seen_from_inside_reaches_the_horizon_and_keeps_the_tolerance_there() {
    let sky = inside_a_town();
    let tolerance = 0.01;
    let fast = FastSky::build(&sky, &FastParams { tolerance });
    let table = fast.tables()[0].as_ref().expect("the town has a table");
    assert!(!table.bypass, "the table was bypassed");
    let town_azimuth = sky.cities[0].azimuth_rad.to_degrees();
    // From 0.012° above the horizon (the band below is evaluated directly) to the open sky,
    // toward the near edge of the town, across, and toward its far side.
    let directions: Vec<Direction> = [0.012, 0.03, 0.1, 0.5]
        .iter()
        .flat_map(|&elevation| {
            [0.0, 37.0, 95.0, 172.0]
                .map(|beta| Direction::from_degrees(90.0 - elevation, town_azimuth + beta))
        })
        .collect();
    // The direct rule at 1e-4: the nested adaptive reference takes seconds a direction here.
    let independent = Method::Fast(FastParams { tolerance: 1e-4 });
    let failures: Vec<String> = directions
        .par_iter()
        .filter_map(|&dir| {
            let Some(looked_up) = table.value(dir) else {
                return Some(format!("{dir:?}: evaluated directly, not looked up"));
            };
            let truth = sky.cities[0].integral(dir, &independent).value;
            let error = (looked_up - truth).abs() / truth;
            (error > tolerance).then(|| format!("{dir:?}: off by {error:.2e}"))
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
