//! Many point towns as one field (`aggregate`): the field against the sum of the towns' direct
//! rule, the plan's shared-kernel probes against direct probes, and the towns generator.

use skyglow_core::fast::field::{
    BandRule, TownField, convolved_probe_sums, height_fields, kernel_groups, kernel_key,
    probe_values, town_fields,
};
use skyglow_core::render::compare::ERROR_FLOOR_CD_M2;
use skyglow_core::scene::{RANDOM_TOWNS_FARTHEST_KM, RANDOM_TOWNS_NEAREST_KM};
use skyglow_core::{Direction, Method, RenderPlan, Scene, Sky};
use skyglow_model::methods::FastParams;
use skyglow_model::units::CD_M2_PER_CD_KM2;
use std::f64::consts::{FRAC_PI_2, TAU};

/// Directions that stress a field: low over the horizon (0.05 to 3 degrees), towards towns'
/// azimuths (within a fraction of a degree), and the open sky.
fn hard_directions(scene: &Scene, count: usize) -> Vec<Direction> {
    let elevations = [0.05, 0.12, 0.3, 0.7, 1.5, 3.0, 8.0, 20.0, 45.0, 89.0];
    (0..count)
        .map(|i| {
            let e = elevations[i % elevations.len()];
            let azimuth_deg = if i % 3 == 0 {
                // Next to a town's own azimuth.
                let town = &scene.cities[(i * 7) % scene.cities.len()];
                scene.bearing(town).azimuth_rad.to_degrees() + 0.2 * ((i % 5) as f64 - 2.0)
            } else {
                360.0 * ((i as f64 + 0.5) * 0.618_033_988_749_895).fract()
            };
            Direction::from_degrees(90.0 - e, azimuth_deg)
        })
        .collect()
}

#[test]
fn a_field_of_towns_keeps_its_tolerance_against_the_towns_direct_sum() {
    let tolerance = 0.02;
    // 25 towns: a field from AGGREGATE_MIN_CITIES (20) on.
    for (count, seed) in [(80, 3), (25, 11)] {
        let scene = Scene::random_towns(count, seed);
        let plan = RenderPlan::for_method(
            &scene,
            &skyglow_core::plan::Views::hemisphere(),
            &Method::Fast(FastParams { tolerance }),
        );
        let sky = Sky::prepare(&scene, &plan);
        let direct = Method::Fast(FastParams { tolerance });
        let members: Vec<usize> = (0..scene.cities.len()).collect();
        assert!(
            members
                .iter()
                .all(|&i| kernel_key(&sky.cities[i]) == kernel_key(&sky.cities[0])),
            "towns of one kind share a kernel"
        );
        let field = TownField::build(&sky.cities, members, tolerance, &direct);
        assert!(
            field.estimated_error <= tolerance,
            "seed {seed}: the field's own estimate {:.2e} misses {tolerance}",
            field.estimated_error
        );
        let mut worst: f64 = 0.0;
        for dir in hard_directions(&scene, 60) {
            let exact = direct_sum(&sky, dir, &direct);
            let (got, _) = field.luminance_integral(dir, &direct);
            assert!(got.is_finite() && got >= 0.0);
            let error = (got - exact).abs() / exact;
            worst = worst.max(error);
            assert!(
                error <= tolerance,
                "seed {seed}: {dir:?}: field {got:.4e}, direct {exact:.4e} ({:.2} %)",
                100.0 * error
            );
        }
        println!(
            "seed {seed}: worst {worst:.2e} over 60 directions, estimate {:.2e}, {} evaluations",
            field.estimated_error, field.build_evaluations
        );
    }
}

/// The sum of every city's integral by `method` in `dir` (cd km⁻²): what a field is held to.
fn direct_sum(sky: &Sky, dir: Direction, method: &Method) -> f64 {
    sky.cities
        .iter()
        .map(|c| c.integral(dir, method).value)
        .sum()
}

/// The worst error of `field` against its towns' direct sum by `method` over `directions`,
/// relative to the larger of that sum and the comparisons' floor; each within `tolerance`.
fn worst_field_error(
    field: &TownField,
    sky: &Sky,
    directions: &[Direction],
    method: &Method,
    tolerance: f64,
) -> f64 {
    let floor = ERROR_FLOOR_CD_M2 / CD_M2_PER_CD_KM2;
    let mut worst: f64 = 0.0;
    for &dir in directions {
        let exact = direct_sum(sky, dir, method);
        let (got, _) = field.luminance_integral(dir, method);
        assert!(got.is_finite() && got >= 0.0);
        let error = (got - exact).abs() / exact.max(floor);
        worst = worst.max(error);
        assert!(
            error <= tolerance,
            "{dir:?}: field {got:.4e}, direct {exact:.4e} cd/km² ({:.2} % of the larger of it \
             and the floor)",
            100.0 * error
        );
    }
    worst
}

/// Every pair of an elevation and an azimuth (degrees).
fn grid(elevations_deg: &[f64], azimuths_deg: &[f64]) -> Vec<Direction> {
    elevations_deg
        .iter()
        .flat_map(|&e| {
            azimuths_deg
                .iter()
                .map(move |&a| Direction::from_degrees(90.0 - e, a))
        })
        .collect()
}

#[test]
fn a_lone_cluster_of_towns_keeps_its_tolerance_all_round() {
    // Away from a cluster, low in the sky, its light comes through the Earth's shadow (1e-12
    // cd/m² and less): there the field is held to the comparisons' floor in absolute terms.
    let tolerance = 0.01;
    let direct = Method::Fast(FastParams { tolerance });
    for (centre_km, spread_km) in [(150.0, 25.0), (600.0, 60.0)] {
        let scene = Scene::town_cluster(300, centre_km, 60.0, spread_km);
        let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
        let field = TownField::build(
            &sky.cities,
            (0..scene.cities.len()).collect(),
            tolerance,
            &direct,
        );
        assert!(
            field.estimated_error <= tolerance,
            "{centre_km} km: the field's estimate {:.2e} misses {tolerance}: its towns would be \
             tabulated one by one",
            field.estimated_error
        );
        let directions = grid(
            &[0.05, 0.15, 0.5, 2.0, 10.0, 45.0],
            &[60.0, 63.0, 90.0, 150.0, 240.0],
        );
        let worst = worst_field_error(&field, &sky, &directions, &direct, tolerance);
        println!("cluster at {centre_km} km: worst {worst:.2e}");
    }
}

#[test]
fn clustered_towns_keep_one_field_within_the_tolerance() {
    // 1,800 towns in five clusters of 10 km, 20 to 131 km away in five directions: a region of
    // towns, not towns all round. With two refinements of everything its field missed a little
    // (the aggregation and the band's window), and every town got a table (1,729 tables, 147 s
    // for the 2,000-town scene); the aggregation and the window now refine on their own.
    let tolerance = 0.01;
    let direct = Method::Fast(FastParams { tolerance });
    let mut scene = Scene::town_cluster(360, 20.0, 60.0, 10.0);
    for j in 1..5 {
        let centre_km = 20.0 * 1.6f64.powi(j);
        let more = Scene::town_cluster(360, centre_km, 60.0 + 72.0 * j as f64, 10.0);
        scene.cities.extend(more.cities);
    }
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let all: Vec<usize> = (0..scene.cities.len()).collect();
    let fields = town_fields(&sky.cities, all, tolerance, &direct);
    assert_eq!(fields.len(), 1);
    let field = &fields[0];
    assert!(
        field.estimated_error <= tolerance && field.members.len() == scene.cities.len(),
        "{} of {} towns, estimate {:.2e}",
        field.members.len(),
        scene.cities.len(),
        field.estimated_error
    );
    let mut directions = hard_directions(&scene, 40);
    for j in 0..5 {
        // Along each cluster and past its edges, low over the horizon.
        for (e, da) in [
            (0.03, 0.0),
            (0.1, 5.0),
            (0.15, -9.0),
            (0.3, 12.0),
            (1.0, 20.0),
        ] {
            directions.push(Direction::from_degrees(
                90.0 - e,
                60.0 + 72.0 * j as f64 + da,
            ));
        }
    }
    let worst = worst_field_error(field, &sky, &directions, &direct, tolerance);
    println!(
        "five clusters: worst {worst:.2e}, estimate {:.2e}",
        field.estimated_error
    );
}

#[test]
fn a_compact_cluster_near_the_observer_keeps_one_field_past_its_towns_horizon_edges() {
    // 1,000 towns within 15 km of a point 40 km away. Away from them, low in the sky, each town's
    // light rises from nothing at its horizon edge (0.2° to 0.45° here) by decades within a tenth
    // of a degree. With the kernel's rows from the horizon and the field's rows on the kernel's,
    // no field kept its tolerance and every town got a table (2,000 such towns: 1,764 tables,
    // 147 s); with the edges, these 1,000 still missed until a missing field could spend half its
    // towns' tables on its kernel (MISSING_KERNEL_SHARE_OF_TABLES), not a quarter.
    let tolerance = 0.01;
    let direct = Method::Fast(FastParams { tolerance });
    let scene = Scene::town_cluster(1_000, 40.0, 60.0, 15.0);
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let all: Vec<usize> = (0..scene.cities.len()).collect();
    let fields = town_fields(&sky.cities, all, tolerance, &direct);
    let members: usize = fields.iter().map(|f| f.members.len()).sum();
    assert!(
        fields.iter().all(|f| f.estimated_error <= tolerance) && members == scene.cities.len(),
        "{members} of {} towns in fields, estimates {:?}",
        scene.cities.len(),
        fields.iter().map(|f| f.estimated_error).collect::<Vec<_>>()
    );
    // Through the edges away from the cluster, and the hard directions of its towns.
    let mut directions = grid(
        &[0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.55, 0.7, 1.0],
        &[180.0, 210.0, 240.0, 270.0, 300.0],
    );
    directions.extend(hard_directions(&scene, 30));
    // Across drawn towns' own edges: the worst of all is there (5.6e-3 as measured on 2026-12-24, underestimates
    // where the sky is near the floor), above the field's estimate (2.3e-3), whose check points
    // fall there seldom.
    directions.extend(edge_directions(&scene, &sky, 96));
    for field in &fields {
        let worst = worst_field_error(field, &sky, &directions, &direct, tolerance);
        println!(
            "compact cluster: {} towns, worst {worst:.2e} over {} directions, estimate {:.2e}",
            field.members.len(),
            directions.len(),
            field.estimated_error
        );
    }
}

/// `count` directions across the horizon edges of towns drawn from `scene` (0.05° below to 0.1°
/// above), on their far side (relative azimuth 110° to 250°), where a town's light rises from
/// nothing: tan e = −cos β tan(d/R), the observer at the towns' ground.
fn edge_directions(scene: &Scene, sky: &Sky, count: usize) -> Vec<Direction> {
    let n = sky.cities.len();
    (0..count)
        .filter_map(|m| {
            let k = ((m as f64 + 0.5) * 0.618_033_988_749_895).fract() * n as f64;
            let town = &sky.cities[(k as usize).min(n - 1)];
            let tan_chi = (town.distance_km / scene.atmosphere.earth_radius_km).tan();
            let beta =
                (110.0 + 140.0 * ((m as f64 + 0.5) * 0.754_877_666_246_693).fract()).to_radians();
            let from_edge_deg: f64 = [-0.05, -0.03, -0.01, 0.0, 0.01, 0.03, 0.06, 0.1][m % 8];
            let elevation = (-beta.cos() * tan_chi).atan() + from_edge_deg.to_radians();
            (elevation > 0.0).then(|| Direction {
                zenith_rad: FRAC_PI_2 - elevation,
                azimuth_rad: (town.azimuth_rad + beta).rem_euclid(TAU),
            })
        })
        .collect()
}

#[test]
fn the_plans_shared_kernel_probes_agree_with_direct_probes() {
    let scene = Scene::random_towns(1000, 5);
    let plan = RenderPlan::fixed(&scene);
    let sky = Sky::prepare(&scene, &plan);
    let method = Method::Fast(FastParams { tolerance: 0.01 });
    let probes: Vec<Direction> = [(0.0, 0.0), (60.0, 40.0), (85.0, 200.0), (89.5, 300.0)]
        .into_iter()
        .map(|(z, a)| Direction::from_degrees(z, a))
        .collect();
    let values = probe_values(&sky.cities, &probes, &method);
    // A large scene's effect variants' sums come from convolutions of the same kernel.
    let groups = kernel_groups(&sky.cities, |_| true);
    let sums = convolved_probe_sums(&sky.cities, &groups, &probes, &method);
    for (p, dir) in probes.iter().enumerate() {
        let looked_up: f64 = values[p].iter().sum();
        assert!(
            (sums[p] - looked_up).abs() <= 2e-3 * looked_up,
            "{dir:?}: convolved {:.4e}, looked up {looked_up:.4e} cd/km²",
            sums[p]
        );
        let direct: Vec<f64> = sky
            .cities
            .iter()
            .map(|c| c.integral(*dir, &method).value)
            .collect();
        let total: f64 = direct.iter().sum();
        let shared: f64 = values[p].iter().sum();
        // The plan decides shares of the sky: the sum and the largest town's share must agree.
        assert!(
            (shared - total).abs() <= 0.02 * total,
            "{dir:?}: shared kernel {:.4e} cd/m2, direct {:.4e}",
            shared * CD_M2_PER_CD_KM2,
            total * CD_M2_PER_CD_KM2
        );
        let (biggest, _) = direct
            .iter()
            .enumerate()
            .fold((0, 0.0), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
        assert!((values[p][biggest] - direct[biggest]).abs() <= 0.05 * direct[biggest]);
    }
}

#[test]
fn kernels_are_shared_only_by_towns_of_one_kind() {
    let scene = Scene::random_towns(3, 1);
    let plan = RenderPlan::fixed(&scene);
    let sky = Sky::prepare(&scene, &plan);
    assert_eq!(kernel_key(&sky.cities[0]), kernel_key(&sky.cities[1]));
    // A town higher up, or a different atmosphere, has a kernel of its own.
    let mut high = scene.clone();
    high.cities[1].altitude_km = 0.5;
    let sky_high = Sky::prepare(&high, &RenderPlan::fixed(&high));
    assert_ne!(
        kernel_key(&sky_high.cities[0]),
        kernel_key(&sky_high.cities[1])
    );
    let mut hazy = scene.clone();
    hazy.atmosphere.k = 2.0;
    let sky_hazy = Sky::prepare(&hazy, &RenderPlan::fixed(&hazy));
    assert_ne!(kernel_key(&sky.cities[0]), kernel_key(&sky_hazy.cities[0]));
}

#[test]
fn the_towns_generator_is_seeded_and_keeps_its_ranges() {
    let a = Scene::random_towns(2000, 7);
    assert_eq!(a, Scene::random_towns(2000, 7));
    assert_ne!(a, Scene::random_towns(2000, 8));
    let distances: Vec<f64> = a.cities.iter().map(|c| a.bearing(c).distance_km).collect();
    assert!(distances.iter().all(|&d| {
        (RANDOM_TOWNS_NEAREST_KM * 0.999..=RANDOM_TOWNS_FARTHEST_KM * 1.001).contains(&d)
    }));
    // Log-uniform: half of them within the geometric mean of the range.
    let middle = (RANDOM_TOWNS_NEAREST_KM * RANDOM_TOWNS_FARTHEST_KM).sqrt();
    let near = distances.iter().filter(|&&d| d < middle).count();
    assert!(
        (near as f64 / 2000.0 - 0.5).abs() < 0.03,
        "{near} of 2000 nearer than {middle} km"
    );
}

#[test]
fn the_horizon_band_keeps_its_tolerance_with_few_towns_evaluated_directly() {
    // Below 0.2° each town comes from the interpolated kernel with a bound from its spread; only
    // the towns whose bounds matter are integrated directly. Looking along the nearest towns'
    // azimuths (and just beside them) is the hardest: one town is most of the light there.
    use rayon::prelude::*;
    let tolerance = 0.01;
    let scene = Scene::random_towns(2_000, 5);
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let direct = Method::Fast(FastParams { tolerance });
    let field = TownField::build(
        &sky.cities,
        (0..scene.cities.len()).collect(),
        tolerance,
        &direct,
    );
    let mut nearest: Vec<&skyglow_core::scene::City> = scene.cities.iter().collect();
    nearest.sort_by(|a, b| {
        scene
            .bearing(a)
            .distance_km
            .total_cmp(&scene.bearing(b).distance_km)
    });
    let mut azimuths_deg = vec![17.0, 143.0];
    for town in &nearest[..2] {
        let azimuth = scene.bearing(town).azimuth_rad.to_degrees();
        azimuths_deg.extend([azimuth, azimuth + 0.01, azimuth + 0.05]);
    }
    let directions = grid(&[0.0, 0.004, 0.012, 0.03, 0.08, 0.16], &azimuths_deg);
    let results: Vec<(f64, f64, u64, u64)> = directions
        .par_iter()
        .map(|&dir| {
            let towns: Vec<_> = sky
                .cities
                .iter()
                .map(|c| c.integral(dir, &direct))
                .collect();
            let exact: f64 = towns.iter().map(|r| r.value).sum();
            let all_evaluations: u64 = towns.iter().map(|r| r.evaluations).sum();
            let (got, evaluations) = field.luminance_integral(dir, &direct);
            (got, exact, evaluations, all_evaluations)
        })
        .collect();
    let floor = ERROR_FLOOR_CD_M2 / CD_M2_PER_CD_KM2;
    let (mut worst, mut spent, mut all): (f64, u64, u64) = (0.0, 0, 0);
    for (dir, &(got, exact, evaluations, all_evaluations)) in directions.iter().zip(&results) {
        assert!(got.is_finite() && got >= 0.0);
        let error = (got - exact).abs() / exact.max(floor);
        worst = worst.max(error);
        assert!(
            error <= tolerance,
            "{dir:?}: band {got:.4e}, direct sum {exact:.4e} cd/km² ({:.2} %)",
            100.0 * error
        );
        spent += evaluations;
        all += all_evaluations;
    }
    println!(
        "band: worst {worst:.2e} over {} directions; {:.2} % of the direct sum's evaluations",
        directions.len(),
        100.0 * spent as f64 / all as f64
    );
    // A cost in evaluations, not time. Measured: 0.13 % (worst error 9.2e-4); the previous bound,
    // 5 % of every town's light, spent 6.3 % here (worst error 1.8e-3).
    assert!(
        spent * 100 <= all,
        "the band integrated {:.1} % of the towns' work directly",
        100.0 * spent as f64 / all as f64
    );
}

#[test]
fn a_large_fields_band_window_keeps_the_tolerance_where_towns_pass_from_it_to_its_rows() {
    // A per-town band of many towns sums only those within a few degrees of a pixel's azimuth one
    // by one; the rest come from the window's rows. The hardest directions: grazing, along the
    // nearest towns and where they pass from the window (half its width to all of it) to its rows.
    use rayon::prelude::*;
    let tolerance = 0.01;
    let scene = Scene::random_towns(N_WINDOW_TOWNS, 7);
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let direct = Method::Fast(FastParams { tolerance });
    let all = (0..scene.cities.len()).collect();
    let field = TownField::build(&sky.cities, all, tolerance, &direct);
    let (width_rad, error) = field
        .band_window()
        .expect("a field of this many towns has a band window");
    let width_deg = width_rad.to_degrees();
    // (distance km, azimuth °) of the towns, nearest first.
    let mut nearest: Vec<(f64, f64)> = (scene.cities.iter())
        .map(|c| scene.bearing(c))
        .map(|b| (b.distance_km, b.azimuth_rad.to_degrees()))
        .collect();
    nearest.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut azimuths_deg = vec![17.0, 143.0, 260.0];
    for offset in [0.0, 0.3, 0.6, 0.8, 1.0, 1.3] {
        azimuths_deg.push(nearest[0].1 + offset * width_deg);
    }
    azimuths_deg.extend([0.0, 0.7].map(|offset| nearest[1].1 - offset * width_deg));
    let directions = grid(&[0.0, 0.002, 0.01, 0.05, 0.15], &azimuths_deg);
    let floor = ERROR_FLOOR_CD_M2 / CD_M2_PER_CD_KM2;
    let worst = directions
        .par_iter()
        .map(|&dir| {
            let exact = direct_sum(&sky, dir, &direct);
            let (got, _) = field.luminance_integral(dir, &direct);
            assert!(got.is_finite() && got >= 0.0);
            let error = (got - exact).abs() / exact.max(floor);
            assert!(
                error <= tolerance,
                "{dir:?}: band {got:.4e}, direct sum {exact:.4e} cd/km² ({:.2} %)",
                100.0 * error
            );
            error
        })
        .reduce(|| 0.0, f64::max);
    println!(
        "band window {width_deg:.1}° (its rows' bound {error:.1e}): worst {worst:.2e} over {} \
         directions",
        directions.len()
    );
}

/// Towns of the band-window test: enough that the window's rows pass their check.
const N_WINDOW_TOWNS: usize = 5_000;

#[test]
fn far_towns_take_the_horizon_band_from_their_fields_rows_within_the_tolerance() {
    // A region (2,100 towns 5 to 200 km away, area-uniform): the towns from 10 km on make a field whose
    // band comes from its rows (no lookup per town, no direct integral), the few nearer ones a
    // field that sums its band per town. Looking along the azimuths of the nearest towns on either
    // side of the split is the hardest for each.
    use rayon::prelude::*;
    let tolerance = 0.01;
    let scene = Scene::towns(2_100);
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let direct = Method::Fast(FastParams { tolerance });
    let fields = town_fields(
        &sky.cities,
        (0..scene.cities.len()).collect(),
        tolerance,
        &direct,
    );
    let bands: Vec<(BandRule, usize)> = fields.iter().map(|f| (f.band, f.members.len())).collect();
    assert!(
        bands.len() == 2 && bands[0].0 == BandRule::Rows && bands[0].1 > 2_000,
        "the far towns make a field by rows: {bands:?}"
    );
    let mut by_distance: Vec<&skyglow_core::sky::PreparedCity> = sky.cities.iter().collect();
    by_distance.sort_by(|a, b| a.distance_km.total_cmp(&b.distance_km));
    let split = by_distance.partition_point(|c| c.distance_km < 10.0);
    let mut azimuths_deg = vec![17.0, 143.0];
    for town in [by_distance[0], by_distance[split], by_distance[split + 1]] {
        let azimuth = town.azimuth_rad.to_degrees();
        azimuths_deg.extend([azimuth, azimuth + 0.01, azimuth + 0.05]);
    }
    let directions = grid(&[0.0, 0.004, 0.03, 0.08, 0.16, 0.3], &azimuths_deg);
    let floor = ERROR_FLOOR_CD_M2 / CD_M2_PER_CD_KM2;
    let worst = directions
        .par_iter()
        .map(|&dir| {
            let exact = direct_sum(&sky, dir, &direct);
            let (rows, rows_evaluations) = fields[0].luminance_integral(dir, &direct);
            assert_eq!(
                rows_evaluations, 0,
                "{dir:?}: the rows field integrated a town"
            );
            let got = rows + fields[1].luminance_integral(dir, &direct).0;
            assert!(got.is_finite() && got >= 0.0);
            let error = (got - exact).abs() / exact.max(floor);
            assert!(
                error <= tolerance,
                "{dir:?}: fields {got:.4e}, direct sum {exact:.4e} cd/km² ({:.2} %)",
                100.0 * error
            );
            error
        })
        .reduce(|| 0.0, f64::max);
    println!(
        "band by rows: worst {worst:.2e} over {} directions; fields {bands:?}",
        directions.len()
    );
}

#[test]
fn the_plans_estimate_is_the_joint_change_of_its_culled_towns() {
    // Culling is held jointly to a share of the tolerance; summing each culled town's own share
    // over-counts it and would take the method's tolerance down to half for nothing.
    use skyglow_core::plan::{CityModel, PLAN_SHARE};
    let tolerance = 0.01;
    let scene = Scene::random_towns(3_000, 9);
    let plan = RenderPlan::for_method(
        &scene,
        &skyglow_core::plan::Views::hemisphere(),
        &Method::Fast(FastParams { tolerance }),
    );
    let culled = plan
        .cities
        .iter()
        .filter(|c| c.model == CityModel::Culled)
        .count();
    let summed: f64 = plan.cities.iter().map(|c| c.estimated_error).sum();
    println!(
        "{culled} culled: joint {:.2e}, summed {summed:.2e}, method tolerance {:.2e}",
        plan.cities_error,
        plan.method_tolerance()
    );
    assert!(culled > 100, "{culled} culled");
    assert!(plan.cities_error <= 0.25 * PLAN_SHARE * tolerance * (1.0 + 1e-12));
    assert!(plan.cities_error <= summed * (1.0 + 1e-12));
    assert!(plan.estimated_error() < plan.tolerance);
    assert!(plan.method_tolerance() > (1.0 - PLAN_SHARE) * tolerance);
}

#[test]
fn the_towns_culled_keep_their_share_along_the_views_lowest_row() {
    // Low over the horizon a town's own light peaks towards its azimuth, within a degree or less
    // for a far one; a plan of over 200 towns probes the horizon every 30°. Judged on its probes
    // alone, the plan of these 2,030 towns culled 1,155, and towards some of them at 0.025°
    // elevation they made 1.0e-2 of the sky, the whole tolerance (their share is 1.25e-3); held
    // to it along the view's lowest row too, 1,096 culled make at most 5.2e-4 there.
    use skyglow_core::plan::{CityModel, PLAN_SHARE};
    let tolerance = 0.01;
    let mut scene = Scene::random_towns(2_000, 5);
    for k in 0..30 {
        let distance_km = 200.0 + 800.0 * ((k as f64 + 0.5) * 0.618_034).fract();
        let azimuth = (k as f64 * 0.754_877 * 360.0).to_radians();
        let population = 1e5 * 50f64.powf(((k as f64 + 0.3) * 0.5698).fract());
        scene.cities.push(skyglow_core::City::point(
            &format!("city {k}"),
            distance_km * azimuth.sin(),
            distance_km * azimuth.cos(),
            population.round(),
        ));
    }
    let camera = skyglow_core::Camera::Panorama {
        top_zenith_deg: 86.0,
    };
    let views = skyglow_core::plan::Views::of_camera(&camera, 360, 80);
    let fast = Method::Fast(FastParams { tolerance });
    let plan = RenderPlan::for_method(&scene, &views, &fast);
    let culled: Vec<usize> = (0..scene.cities.len())
        .filter(|&i| plan.cities[i].model == CityModel::Culled)
        .collect();
    assert!(culled.len() > 100, "{} culled", culled.len());
    let share = 0.25 * PLAN_SHARE * tolerance;
    assert!(plan.cities_error <= share * (1.0 + 1e-12));
    // Along the lowest row of pixels: towards culled towns (their peaks) and every 3°.
    let lowest_zenith_deg = 86.0 + 4.0 * 79.5 / 80.0;
    let mut azimuths_deg: Vec<f64> = (culled.iter().step_by(culled.len().div_ceil(200)))
        .map(|&i| scene.bearing(&scene.cities[i]).azimuth_rad.to_degrees())
        .collect();
    azimuths_deg.extend((0..120).map(|k| 3.0 * k as f64 + 1.5));
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let worst = azimuths_deg
        .iter()
        .map(|&a| {
            let e = sky.eval(Direction::from_degrees(lowest_zenith_deg, a), &fast);
            let of_culled: f64 = culled.iter().map(|&i| e.per_city_cd_m2[i]).sum();
            of_culled / e.luminance_cd_m2.max(ERROR_FLOOR_CD_M2)
        })
        .fold(0.0, f64::max);
    println!(
        "{} of {} culled: worst share of the lowest row {worst:.2e}, the plan's estimate {:.2e}",
        culled.len(),
        scene.cities.len(),
        plan.cities_error
    );
    // The plan's coarse probe kernel is within a few per cent of the direct rule.
    assert!(
        worst <= 1.1 * share,
        "{worst:.2e} above the share {share:.2e}"
    );
}

#[test]
fn a_field_around_the_observer_with_towns_metres_away_keeps_its_tolerance() {
    // The observer among towns (1,200 within 10 km, at its own ground level), three of them
    // within 200 m. Before the field's aggregation and band window could be refined past the
    // kernel's two refinements, this field missed the tolerance and was built again without its
    // three nearest towns (`aggregate::per_town_field`), which then got tables; now it keeps it
    // with them. Either way the render's sky must keep it against every town's direct rule.
    let tolerance = 0.01;
    let golden = 0.618_033_988_749_894_9_f64;
    let spread = (0..1_200).map(|i| {
        let k = i as f64 + 0.5;
        let distance_km = 10.0 * (k / 1_200.0).sqrt();
        (
            distance_km.max(0.5),
            std::f64::consts::TAU * (k * golden).fract(),
            200.0 * 100f64.powf((k * 0.7549).fract()),
        )
    });
    let nearest = [
        (0.039, 1.6015, 20_000.0),
        (0.108, 4.5306, 5_456.0),
        (0.158, 2.0224, 15_183.0),
    ];
    let scene = Scene::of_towns(nearest.into_iter().chain(spread));
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let direct = Method::Fast(FastParams { tolerance });
    let all: Vec<usize> = (0..scene.cities.len()).collect();
    let fields = town_fields(&sky.cities, all, tolerance, &direct);
    assert_eq!(fields.len(), 1);
    let field = &fields[0];
    assert!(
        field.estimated_error <= tolerance,
        "{:.2e}",
        field.estimated_error
    );
    // Every town is in the field, or the nearest are left to tables.
    let left_out = scene.cities.len() - field.members.len();
    assert!(field.members.iter().all(|&i| i >= left_out));
    // The render's sky: the field and the left-out towns' tables, against every town's direct rule.
    let tables = skyglow_core::fast::sky::FastSky::build(&sky, &FastParams { tolerance });
    assert_eq!(tables.tables().iter().flatten().count(), left_out);
    let mut directions = hard_directions(&scene, 40);
    for &(_, azimuth, _) in &nearest {
        let a = azimuth.to_degrees();
        directions.extend(
            [(90.0, a), (89.99, a + 0.1), (89.8, a), (80.0, a + 1.0)]
                .map(|(z, a)| Direction::from_degrees(z, a)),
        );
    }
    let floor = ERROR_FLOOR_CD_M2 / CD_M2_PER_CD_KM2;
    for dir in directions {
        let exact = direct_sum(&sky, dir, &direct);
        let (got, _) = tables.luminance(dir);
        let got = got / CD_M2_PER_CD_KM2;
        assert!(got.is_finite() && got >= 0.0);
        let error = (got - exact).abs() / exact.max(floor);
        assert!(
            error <= tolerance,
            "{dir:?}: {got:.4e} against {exact:.4e} ({:.2} %)",
            100.0 * error
        );
    }
}

#[test]
fn towns_at_many_heights_share_a_field_over_heights_within_the_tolerance() {
    // A real site's towns each stand on their own ground: 200 random towns 0 to 1 km high, the
    // observer at 1.5 km. Those from 10 km on make one field whose kernel has the observer's
    // height above a town's ground as an axis; the field's sky against its towns' direct sum, low
    // over the horizon, next to towns' azimuths and in the open sky, at two tolerances.
    use rayon::prelude::*;
    let scene = Scene::random_towns_on_ground(200, 5, 1.0, 1.5);
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    let floor = ERROR_FLOOR_CD_M2 / CD_M2_PER_CD_KM2;
    let mut directions = hard_directions(&scene, 60);
    // Grazing, along the nearest town of the field and beside it.
    let nearest = (sky.cities.iter())
        .filter(|c| c.distance_km >= 10.0)
        .min_by(|a, b| a.distance_km.total_cmp(&b.distance_km))
        .expect("towns beyond 10 km");
    let azimuth = nearest.azimuth_rad.to_degrees();
    directions.extend(grid(
        &[0.0, 0.01, 0.1],
        &[azimuth, azimuth + 0.03, azimuth + 1.0],
    ));
    for tolerance in [0.02, 0.01] {
        let direct = Method::Fast(FastParams { tolerance });
        let fields = height_fields(&sky.cities, |_| true, tolerance, &direct);
        assert_eq!(fields.len(), 1, "one kind of town: one field over heights");
        let field = &fields[0];
        let members = &field.members;
        let heights = |i: &usize| (1000.0 * sky.cities[*i].observer_height_km).round() as i64;
        let mut distinct: Vec<i64> = members.iter().map(heights).collect();
        distinct.sort();
        distinct.dedup();
        assert!(
            members.len() >= 60 && distinct.len() >= 50,
            "{} members at {} heights",
            members.len(),
            distinct.len()
        );
        assert!(members.iter().all(
            |&i| sky.cities[i].distance_km >= 10.0 && sky.cities[i].observer_height_km >= 0.25
        ));
        assert_eq!(field.band, BandRule::Rows);
        assert!(
            field.estimated_error <= tolerance,
            "its own estimate {:.2e} misses {tolerance}",
            field.estimated_error
        );
        let worst = directions
            .par_iter()
            .map(|&dir| {
                let exact: f64 = (members.iter())
                    .map(|&i| sky.cities[i].integral(dir, &direct).value)
                    .sum();
                let (got, evaluations) = field.luminance_integral(dir, &direct);
                assert_eq!(evaluations, 0, "{dir:?}: a field by rows integrated a town");
                assert!(got.is_finite() && got >= 0.0);
                let error = (got - exact).abs() / exact.max(floor);
                assert!(
                    error <= tolerance,
                    "{tolerance}: {dir:?}: field {got:.4e}, direct sum {exact:.4e} cd/km² ({:.2} %)",
                    100.0 * error
                );
                error
            })
            .reduce(|| 0.0, f64::max);
        println!(
            "tolerance {tolerance}: {} towns at {} heights, worst {worst:.2e} over {} directions, \
             estimate {:.2e}, {} evaluations",
            members.len(),
            distinct.len(),
            directions.len(),
            field.estimated_error,
            field.build_evaluations
        );
    }
    // The nodes are the kind's, not the first town's: that town raised (within the others'
    // heights) builds no kernel ring again (the cache has them all).
    let tolerance = 0.02;
    let direct = Method::Fast(FastParams { tolerance });
    let first = height_fields(&sky.cities, |_| true, tolerance, &direct);
    let mut raised = scene.clone();
    raised.cities[first[0].members[0]].altitude_km = 0.5;
    let sky = Sky::prepare(&raised, &RenderPlan::fixed(&raised));
    let again = height_fields(&sky.cities, |_| true, tolerance, &direct);
    assert_eq!(again[0].members, first[0].members);
    assert_eq!(
        again[0].kernel_rings.built, 0,
        "a raised town built {} rings",
        again[0].kernel_rings.built
    );
}
