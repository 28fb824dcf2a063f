//! An edit of a few cities rendered from the old tables (`edit::EditedSky`): against the edited
//! scene's own direct sum, and refused where the edit is more than a few cities.

use skyglow_core::fast::edit::{EditedSky, MAX_EDITED_CITIES};
use skyglow_core::fast::sky::FastSky;
use skyglow_core::{City, Direction, Method, RenderPlan, Scene, Sky};
use skyglow_model::methods::FastParams;
use std::sync::Arc;

const TOLERANCE: f64 = 0.01;

fn fast() -> Method {
    Method::Fast(FastParams {
        tolerance: TOLERANCE,
    })
}

fn tables(scene: &Scene) -> Arc<FastSky> {
    let sky = Sky::prepare(scene, &RenderPlan::for_scene(scene));
    Arc::new(FastSky::build(
        &sky,
        &FastParams {
            tolerance: TOLERANCE,
        },
    ))
}

/// Low over the horizon to the zenith, all round, and towards `towards_deg`.
fn directions(towards_deg: f64) -> Vec<Direction> {
    let mut dirs = Vec::new();
    for elevation in [0.1, 0.5, 2.0, 10.0, 30.0, 70.0] {
        for k in 0..8 {
            dirs.push(Direction::from_degrees(
                90.0 - elevation,
                45.0 * k as f64 + 10.0,
            ));
        }
        dirs.push(Direction::from_degrees(90.0 - elevation, towards_deg));
    }
    dirs
}

/// The worst relative error of `edited` against the edited scene's every city integrated
/// directly.
fn worst_error(edited: &EditedSky, scene: &Scene, towards_deg: f64) -> f64 {
    let truth = Sky::prepare(scene, &RenderPlan::for_scene(scene));
    directions(towards_deg)
        .into_iter()
        .map(|dir| {
            let want = truth.eval(dir, &fast()).luminance_cd_m2;
            let (got, _) = edited.luminance(dir);
            assert!(got.is_finite() && got >= 0.0, "{dir:?}: {got}");
            (got - want).abs() / want
        })
        .fold(0.0, f64::max)
}

#[test]
fn moving_adding_and_removing_towns_of_a_tabulated_field_keeps_about_the_tolerance() {
    let base_scene = Scene::random_towns(400, 5);
    let base = tables(&base_scene);
    assert!(!base.fields().is_empty(), "400 towns make a field");
    // The nearest town (the brightest, or nearly), made a city of 100,000 on the other side.
    let distance = |i: usize| base_scene.bearing(&base_scene.cities[i]).distance_km;
    let nearest = (0..base_scene.cities.len())
        .min_by(|&a, &b| distance(a).total_cmp(&distance(b)))
        .expect("towns");
    let bearing = base_scene.bearing(&base_scene.cities[nearest]);
    let (d, az) = (1.5 * bearing.distance_km, bearing.azimuth_rad + 2.5);
    let mut moved = base_scene.clone();
    moved.cities[nearest] = City::point("moved", d * az.sin(), d * az.cos(), 1e5);
    let towards = az.to_degrees().rem_euclid(360.0);
    // And a new city, and the last town gone.
    let mut grown = moved.clone();
    // A disk has no field: it gets tables of its own.
    grown
        .cities
        .push(City::point("new", 30.0, -40.0, 2e5).with_radius(3.0));
    let mut shrunk = base_scene.clone();
    shrunk.cities.pop();
    for (what, scene, towards, looked_up) in [
        ("moved", &moved, towards, Some(2)),
        ("moved and added", &grown, 323.0, Some(2)),
        // The last town: culled or not, in the kernel's distances or not.
        ("removed", &shrunk, 0.0, None),
    ] {
        let edited = EditedSky::new(base.clone(), &base_scene, scene).expect("a few cities edited");
        // The moved town, out and in, is looked up in the field's kernel; the disk is tabulated.
        if let Some(n) = looked_up {
            assert_eq!(edited.looked_up_cities(), n, "{what}");
        }
        let worst = worst_error(&edited, scene, towards);
        eprintln!("{what}: worst {worst:.2e}");
        // The tables' tolerance, plus what the removed town's table error leaves.
        assert!(worst <= 2.0 * TOLERANCE, "{what}: {worst:.2e}");
    }
}

#[test]
fn an_edit_beyond_a_few_cities_or_of_anything_but_cities_is_refused() {
    let base_scene = Scene::random_towns(60, 2);
    let base = tables(&base_scene);
    let mut many = base_scene.clone();
    for city in many.cities.iter_mut().take(MAX_EDITED_CITIES + 1) {
        city.altitude_km += 0.05;
    }
    assert!(EditedSky::new(base.clone(), &base_scene, &many).is_none());
    let mut murkier = base_scene.clone();
    murkier.atmosphere.k = 2.0;
    assert!(EditedSky::new(base.clone(), &base_scene, &murkier).is_none());
    let mut higher = base_scene.clone();
    higher.observer.altitude_km += 0.5;
    assert!(EditedSky::new(base.clone(), &base_scene, &higher).is_none());
    // No edit at all is the tables themselves.
    let same = EditedSky::new(base.clone(), &base_scene, &base_scene).expect("no edit");
    assert_eq!(same.edited_cities(), (0, 0));
    let dir = Direction::from_degrees(80.0, 100.0);
    assert_eq!(same.luminance(dir).0, base.luminance(dir).0);
}
