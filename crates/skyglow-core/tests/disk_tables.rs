//! A disk city's table seen from inside the disk: it reaches the horizon, and keeps the tolerance
//! there, where the grazing lines of sight run over lit ground; and the direct disk rule it is
//! built from keeps its tolerance at the horizon itself.

use rayon::prelude::*;
use skyglow_core::fast::sky::FastSky;
use skyglow_core::plan::Views;
use skyglow_core::scene::{City, Scene};
use skyglow_core::{Direction, Method, RenderPlan, Sky};
use skyglow_model::methods::FastParams;
use skyglow_model::wrap_angle;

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

/// The direct disk rule (what a table is built from, and what the band below it evaluates) at the
/// horizon and just above it, from inside a town and from beside one, against the nested adaptive
/// disk integral: the elements under the ground track peak sharply there, and the rule must still
/// keep every tolerance it is chosen for. The truth's elements come from the fast rule at 1e-4
/// (which `hard_cases` holds to the reference's elements; at 1e-3 they change this truth by
/// 5e-6): at the horizon from the ground inside a disk the reference's own elements, with no
/// floor to stop at, cost it many minutes a direction.
#[test]
fn the_direct_disk_rule_keeps_its_tolerance_at_the_horizon_inside_and_beside_a_disk() {
    let towns = [
        City::point("home", 0.8, -0.6, 40_000.0).with_radius(3.0),
        City::point("beside", 3.0, 4.0, 40_000.0).with_radius(3.0),
    ];
    let mut cases = Vec::new();
    for town in towns {
        let scene = Scene {
            cities: vec![town],
            ..Scene::default()
        };
        let method = Method::Fast(FastParams { tolerance: 0.01 });
        let sky = Sky::prepare(
            &scene,
            &RenderPlan::for_method(&scene, &Views::hemisphere(), &method),
        );
        let azimuth = sky.cities[0].azimuth_rad.to_degrees();
        // At the horizon the ridge has no width of its own (only the ladder beside it); 0.001°
        // above it has both.
        for (elevation, beta) in [(0.0, 0.0), (0.0, 20.0), (0.001, 20.0)] {
            let dir = Direction::from_degrees(90.0 - elevation, azimuth + beta);
            cases.push((sky.clone(), dir));
        }
    }
    let exact_elements = Method::Fast(FastParams { tolerance: 1e-4 });
    let failures: Vec<String> = cases
        .par_iter()
        .flat_map(|(sky, dir)| {
            let city = &sky.cities[0];
            let beta = wrap_angle(dir.azimuth_rad - city.azimuth_rad);
            let element = |rho: f64, alpha: f64| {
                city.element_integral(
                    dir.zenith_rad,
                    wrap_angle(beta - alpha),
                    rho,
                    &exact_elements,
                )
            };
            let disk = city.disk().expect("a disk");
            let truth = disk
                .integrate_adaptive(beta, dir.zenith_rad, 1e-4, None, &element)
                .value;
            [0.01, 1e-3]
                .into_iter()
                .filter_map(|tolerance| {
                    let fast = city.integral(*dir, &Method::Fast(FastParams { tolerance }));
                    let error = (fast.value - truth).abs() / truth;
                    (error > tolerance).then(|| {
                        format!(
                            "{}, {dir:?}, tolerance {tolerance}: off by {error:.2e}",
                            city.name
                        )
                    })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A disk's sky has a limit without any floor under the miss distance (docs/model.md 12.7), and its
/// elements' floor is far enough below it: at the horizon from the ground inside a town, where the
/// line of sight runs through the elements along its ground track, the disk rule gives the same
/// sky with the floor 1000x lower, while the point sources' 1 mm floor would take most of a
/// percent off.
#[test]
fn a_disks_horizon_sky_from_inside_does_not_depend_on_its_elements_miss_distance_floor() {
    let sky = inside_a_town();
    let town = &sky.cities[0];
    assert_eq!(
        town.optics.min_miss_distance_km,
        skyglow_model::integrand::DISK_ELEMENT_MIN_MISS_DISTANCE_KM
    );
    let method = Method::Fast(FastParams { tolerance: 1e-4 });
    let horizon = Direction::from_degrees(90.0, town.azimuth_rad.to_degrees() + 20.0);
    let with_floor = |floor_km: f64| {
        let mut city = town.clone();
        city.optics.min_miss_distance_km = floor_km;
        city.integral(horizon, &method).value
    };
    let ours = with_floor(skyglow_model::integrand::DISK_ELEMENT_MIN_MISS_DISTANCE_KM);
    let lower = with_floor(1e-3 * skyglow_model::integrand::DISK_ELEMENT_MIN_MISS_DISTANCE_KM);
    let point_floor = with_floor(skyglow_model::integrand::MIN_MISS_DISTANCE_KM);
    assert!(
        (ours - lower).abs() < 3e-5 * lower,
        "{ours} against {lower}"
    );
    assert!(
        point_floor < (1.0 - 3e-3) * lower,
        "{point_floor} against {lower}"
    );
}

/// A disk city whose ground is above the observer (on a hillside beside it, or a ridge far off):
/// the line of sight rises through the city's ground, and the elements there are missed by next
/// to nothing, a point peak inside the disk. The direct disk rule (what `fast` integrates near a
/// disk, and builds its tables from) against the nested reference, at every tolerance. The first
/// two towns are those of seeds 94 and 43 of `far_cities::random_scene`, which found it (−13.8 %
/// at 1 % and −3.3 % at 0.1 % before the rule followed the crossing).
#[test]
fn the_direct_disk_rule_follows_a_line_of_sight_through_the_ground_of_a_city_above() {
    use skyglow_core::AerosolPhase;
    use skyglow_model::methods::ReferenceParams;
    let scene = |k: f64, town: City| {
        let mut scene = Scene {
            cities: vec![town],
            ..Scene::default()
        };
        scene.atmosphere.k = k;
        scene.atmosphere.aerosol_phase = AerosolPhase::Garstang1991;
        Sky::prepare(&scene, &RenderPlan::everything(&scene))
    };
    let cases = [
        (
            scene(
                3.7953,
                City::point("seed 94", 0.15106, 0.12434, 163_177.0)
                    .with_radius(0.15652)
                    .with_altitude(0.59093),
            ),
            vec![(23.3934, 28.0729), (35.0, 20.0)],
        ),
        (
            scene(
                4.969,
                City::point("seed 43", 0.89849, 1.01997, 2_595_244.0)
                    .with_radius(0.8364)
                    .with_altitude(0.97888),
            ),
            vec![(45.0, 31.0), (35.7, 61.6)],
        ),
        // The hard scene's ridge town, 41 km off and 0.4 km up: on a curved Earth the line of
        // sight crosses its ground inside it near 89.63°.
        (
            scene(
                1.0,
                City::point("ridge", 40.0, -10.0, 60_000.0)
                    .with_radius(2.5)
                    .with_altitude(0.4),
            ),
            vec![(89.63, 104.04), (89.66, 103.0)],
        ),
    ];
    let runs: Vec<(&Sky, Direction)> = cases
        .iter()
        .flat_map(|(sky, dirs)| {
            dirs.iter()
                .map(move |&(z, az)| (sky, Direction::from_degrees(z, az)))
        })
        .collect();
    // The nested reference at 1e-5: at the ridge town at 89.66° it agrees with 1e-7 to 1e-8 (1e-6
    // costs two minutes there).
    let reference = Method::Reference(ReferenceParams { rel_tol: 1e-5 });
    let failures: Vec<String> = runs
        .par_iter()
        .flat_map(|&(sky, dir)| {
            let city = &sky.cities[0];
            let truth = city.integral(dir, &reference).value;
            [0.01, 1e-3, 1e-4]
                .into_iter()
                .filter_map(|tolerance| {
                    let fast = city.integral(dir, &Method::Fast(FastParams { tolerance }));
                    let error = (fast.value - truth).abs() / truth;
                    (error > tolerance || !error.is_finite()).then(|| {
                        format!(
                            "{} {dir:?}, tolerance {tolerance}: {:e} against {truth:e}",
                            city.name, fast.value
                        )
                    })
                })
                .collect::<Vec<_>>()
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
