//! The render plan: on scenes that call for different effects, the auto plan's image differs from
//! the all-effects-on image by no more than the tolerance (measured), its decisions are the
//! documented ones, a forced effect is honoured, and what it drops is not computed.

use rayon::prelude::*;
use skyglow_core::plan::{CityModel, Views};
use skyglow_core::render::compare::{ERROR_FLOOR_CD_M2, ErrorStats};
use skyglow_core::scene::{City, EffectSetting, Scene};
use skyglow_core::{Camera, Evaluation, Method, RenderPlan, Sky};
use skyglow_model::methods::FastParams;

const SIZE: usize = 32;

/// The largest relative difference between the auto plan's image and the everything-on image, over
/// sky pixels above the floor, both with the fast method at a tenth of the plan's tolerance; and the
/// evaluations each took.
fn plan_error(scene: &Scene, camera: &Camera) -> (f64, u64, u64, RenderPlan) {
    let views = Views::of_camera(camera, SIZE, SIZE);
    let plan = RenderPlan::new(scene, &views);
    let auto = Sky::prepare(scene, &plan);
    let all = Sky::prepare(scene, &RenderPlan::everything(scene));
    let method = Method::Fast(FastParams {
        tolerance: 0.1 * scene.render.tolerance,
    });
    let pixels: Vec<(usize, usize)> = (0..SIZE)
        .flat_map(|y| (0..SIZE).map(move |x| (x, y)))
        .collect();
    let rows: Vec<(Evaluation, Evaluation)> = pixels
        .par_iter()
        .filter_map(|&(x, y)| {
            let d = camera.direction(x, y, SIZE, SIZE)?;
            if !d.is_above_horizon() {
                return None;
            }
            let a = auto.eval(d, &method);
            let b = all.eval(d, &method);
            Some((a, b))
        })
        .collect();
    let (auto_image, all_image): (Vec<f64>, Vec<f64>) = rows
        .iter()
        .map(|(a, b)| (a.luminance_cd_m2, b.luminance_cd_m2))
        .unzip();
    let worst = ErrorStats::compare(&auto_image, &all_image, ERROR_FLOOR_CD_M2).max;
    let (ea, eb) = rows.iter().fold((0, 0), |acc, (a, b)| {
        (acc.0 + a.evaluations, acc.1 + b.evaluations)
    });
    (worst, ea, eb, plan)
}

fn check(name: &str, scene: &Scene, camera: &Camera) -> RenderPlan {
    let (err, auto_evals, all_evals, plan) = plan_error(scene, camera);
    println!(
        "{name}: auto plan differs by at most {err:.2e} (tolerance {}), {auto_evals} evaluations against {all_evals} with every effect on; plan:\n{}",
        scene.render.tolerance,
        serde_json_like(&plan)
    );
    assert!(
        err <= scene.render.tolerance,
        "{name}: the auto plan's image is off by {err} > {}",
        scene.render.tolerance
    );
    assert!(
        auto_evals <= all_evals,
        "{name}: the plan must not cost more than every effect on"
    );
    plan
}

fn serde_json_like(plan: &RenderPlan) -> String {
    let e = &plan.effects;
    let mut out = String::new();
    for (n, d) in [
        ("aerosols", &e.aerosol_scattering),
        ("DS", &e.double_scattering),
        ("curvature", &e.earth_curvature),
        ("disks", &e.extended_cities),
    ] {
        out.push_str(&format!(
            "  {n}: {} ({}), est. {:.2e}\n",
            d.enabled, d.reason, d.estimated_error
        ));
    }
    for c in &plan.cities {
        out.push_str(&format!(
            "  {}: {:?} ({}), est. {:.2e}\n",
            c.name, c.model, c.reason, c.estimated_error
        ));
    }
    out
}

fn zenith_view() -> Camera {
    Camera::Perspective {
        yaw_deg: 0.0,
        pitch_deg: 70.0,
        fov_deg: 30.0,
    }
}

#[test]
fn near_cities_only_keep_double_scattering_and_drop_curvature_away_from_the_horizon() {
    let scene = Scene::default();
    let plan = check("near cities, all-sky", &scene, &Camera::AllSky);
    assert!(
        plan.effects.double_scattering.enabled,
        "DS changes the sky by tens of per cent"
    );
    assert!(
        plan.effects.earth_curvature.enabled,
        "an all-sky image reaches the horizon, where curvature matters"
    );
    // Looking up, curvature changes this sky by about 0.6 % (measured): kept at 1 % (its share
    // is a quarter, 0.25 %), dropped at 5 %.
    let plan = check("near cities, looking up", &scene, &zenith_view());
    assert!(plan.effects.earth_curvature.enabled);
    let e = plan.effects.earth_curvature.reason.clone();
    let mut loose = scene.clone();
    loose.render.tolerance = 0.05;
    let plan = check("near cities, looking up, 5 %", &loose, &zenith_view());
    assert!(
        !plan.effects.earth_curvature.enabled,
        "cities within 15 km, views above 35° elevation: the Earth is flat enough at 5 % ({e})"
    );
}

#[test]
fn far_cities_only_keep_curvature() {
    let mut scene = Scene {
        cities: vec![
            City::point("far", 120.0, 40.0, 2e6),
            City::point("farther", -200.0, -90.0, 5e6),
        ],
        ..Scene::default()
    };
    scene.render.tolerance = 0.02;
    let plan = check("far cities", &scene, &Camera::AllSky);
    assert!(plan.effects.earth_curvature.enabled);
}

#[test]
fn k_zero_switches_the_aerosols_off_exactly() {
    let mut scene = Scene::default();
    scene.atmosphere.k = 0.0;
    let plan = check("K = 0", &scene, &Camera::AllSky);
    assert!(!plan.effects.aerosol_scattering.enabled);
    assert!(!plan.effects.aerosol_scattering.forced);
    assert_eq!(plan.effects.aerosol_scattering.estimated_error, 0.0);
    let mut k1 = scene.clone();
    k1.atmosphere.k = 1.0;
    assert!(
        RenderPlan::for_scene(&k1)
            .effects
            .aerosol_scattering
            .enabled
    );
}

#[test]
fn an_observer_inside_a_city_keeps_it_a_disk_and_small_far_disks_become_points() {
    let scene = Scene {
        cities: vec![
            City::point("home", 0.5, 0.3, 30_000.0).with_radius(2.0),
            City::point("small far town", 60.0, 10.0, 8_000.0).with_radius(0.8),
        ],
        ..Scene::default()
    };
    let plan = check("observer inside a city", &scene, &Camera::AllSky);
    assert_eq!(
        plan.cities[0].model,
        CityModel::Disk,
        "{:?}",
        plan.cities[0]
    );
    assert_ne!(
        plan.cities[1].model,
        CityModel::Disk,
        "{:?}",
        plan.cities[1]
    );
    assert!(plan.effects.extended_cities.enabled);
}

#[test]
fn many_small_far_towns_are_culled_below_their_share_of_the_tolerance() {
    let mut cities = vec![City::point("big city", 15.0, 5.0, 2e6)];
    for i in 0..30 {
        let a = i as f64 * 12.0f64.to_radians();
        let d = 150.0 + 10.0 * i as f64;
        cities.push(City::point(
            &format!("village {i}"),
            d * a.sin(),
            d * a.cos(),
            300.0,
        ));
    }
    let scene = Scene {
        cities,
        ..Scene::default()
    };
    let plan = check("many small far towns", &scene, &Camera::AllSky);
    let culled = plan
        .cities
        .iter()
        .filter(|c| c.model == CityModel::Culled)
        .count();
    assert!(culled >= 20, "only {culled} of 30 villages culled");
    assert_eq!(plan.cities[0].model, CityModel::Point);
}

#[test]
fn a_forced_effect_is_honoured_even_where_auto_would_drop_it() {
    let mut scene = Scene::default();
    scene.atmosphere.k = 0.0;
    scene.effects.aerosol_scattering = EffectSetting::On;
    scene.effects.earth_curvature = EffectSetting::On;
    scene.effects.double_scattering = EffectSetting::Off;
    let plan = RenderPlan::new(&scene, &Views::of_camera(&zenith_view(), SIZE, SIZE));
    assert!(plan.effects.aerosol_scattering.enabled && plan.effects.aerosol_scattering.forced);
    assert!(plan.effects.earth_curvature.enabled && plan.effects.earth_curvature.forced);
    assert!(!plan.effects.double_scattering.enabled && plan.effects.double_scattering.forced);
    assert!(
        plan.effects.double_scattering.estimated_error > 1e-3,
        "the plan still says what forcing DS off costs: {}",
        plan.effects.double_scattering.reason
    );
    let mut disk = Scene {
        cities: vec![City::point("far disk", 80.0, 0.0, 1e4).with_radius(0.5)],
        ..Scene::default()
    };
    disk.effects.extended_cities = EffectSetting::On;
    let plan = RenderPlan::for_scene(&disk);
    assert_eq!(plan.cities[0].model, CityModel::Disk);
    let sky = Sky::prepare(&disk, &plan);
    assert!(sky.cities[0].disk_radius_km.is_some());
}

#[test]
fn what_the_plan_drops_is_not_computed() {
    let mut cities = vec![City::point("big city", 15.0, 5.0, 2e6)];
    for i in 0..10 {
        cities.push(City::point(
            &format!("village {i}"),
            300.0 + i as f64,
            -200.0,
            100.0,
        ));
    }
    let scene = Scene {
        cities,
        ..Scene::default()
    };
    let plan = RenderPlan::for_scene(&scene);
    let auto = Sky::prepare(&scene, &plan);
    let all = Sky::prepare(&scene, &RenderPlan::everything(&scene));
    let method = Method::from_name("reference").expect("reference");
    let dir = skyglow_core::Direction::from_degrees(60.0, 30.0);
    let (a, b) = (auto.eval(dir, &method), all.eval(dir, &method));
    assert!(
        a.evaluations < b.evaluations / 2,
        "{} evaluations with the plan against {} without",
        a.evaluations,
        b.evaluations
    );
    assert!((a.luminance_cd_m2 - b.luminance_cd_m2).abs() <= 0.01 * b.luminance_cd_m2);
}
