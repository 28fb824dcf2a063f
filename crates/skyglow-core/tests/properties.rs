//! Properties the model has by construction: linear in population, additive over cities, invariant
//! to the order of the cities and to rotating the whole scene with the view, symmetric in β and −β.

use proptest::prelude::*;
use skyglow_core::scene::{City, EffectSetting, Scene};
use skyglow_core::{Direction, Method, Sky};

fn reference() -> Method {
    Method::from_name("reference").expect("reference")
}

fn luminance(scene: &Scene, zenith_deg: f64, azimuth_deg: f64) -> f64 {
    Sky::prepare(scene, &skyglow_core::RenderPlan::fixed(scene))
        .eval(
            Direction::from_degrees(zenith_deg, azimuth_deg),
            &reference(),
        )
        .luminance_cd_m2
}

fn close(a: f64, b: f64, rel: f64) -> bool {
    (a - b).abs() <= rel * a.abs().max(b.abs()) + 1e-300
}

/// A random city: position within 80 km, population 1 to 1e7, sometimes a disk.
fn city() -> impl Strategy<Value = City> {
    (
        -80.0..80.0f64,
        -80.0..80.0f64,
        0.0..7.0f64,
        prop::bool::weighted(0.25),
        0.5..3.0f64,
        0.0..0.8f64,
    )
        .prop_filter("not on the observer", |(e, n, ..)| e.hypot(*n) > 0.5)
        .prop_map(|(e, n, log_pop, disk, radius, alt)| {
            let c = City::point("c", e, n, 10f64.powf(log_pop)).with_altitude(alt);
            if disk { c.with_radius(radius) } else { c }
        })
}

fn scene(cities: Vec<City>, curved: bool, k: f64) -> Scene {
    let mut s = Scene {
        cities,
        ..Scene::default()
    };
    s.atmosphere.k = k;
    s.effects.earth_curvature = if curved {
        EffectSetting::On
    } else {
        EffectSetting::Off
    };
    for (i, c) in s.cities.iter_mut().enumerate() {
        c.name = format!("city{i}");
    }
    s
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, .. ProptestConfig::default() })]

    #[test]
    fn luminance_is_linear_in_population(c in city(), factor in 0.01..100.0f64, z in 0.0..89.0f64, az in 0.0..360.0f64, curved in any::<bool>()) {
        let base = scene(vec![c.clone()], curved, 1.0);
        let mut scaled = base.clone();
        if let skyglow_core::scene::CityOutput::Population { population } = &mut scaled.cities[0].output {
            *population *= factor;
        }
        let (a, b) = (luminance(&base, z, az), luminance(&scaled, z, az));
        prop_assert!(close(b, a * factor, 1e-9), "{b} vs {a} x {factor}");
    }

    #[test]
    fn luminance_is_additive_over_cities(a in city(), b in city(), z in 0.0..89.0f64, az in 0.0..360.0f64, k in 0.0..3.0f64) {
        let both = luminance(&scene(vec![a.clone(), b.clone()], false, k), z, az);
        let sum = luminance(&scene(vec![a], false, k), z, az) + luminance(&scene(vec![b], false, k), z, az);
        prop_assert!(close(both, sum, 1e-12), "{both} vs {sum}");
    }

    #[test]
    fn luminance_does_not_depend_on_the_order_of_cities(cs in prop::collection::vec(city(), 2..5), z in 0.0..89.0f64, az in 0.0..360.0f64) {
        let forward = scene(cs.clone(), true, 1.0);
        let mut backward = forward.clone();
        backward.cities.reverse();
        prop_assert!(close(luminance(&forward, z, az), luminance(&backward, z, az), 1e-12));
    }

    #[test]
    fn rotating_every_city_and_the_view_together_changes_nothing(cs in prop::collection::vec(city(), 1..4), rot in 0.0..360.0f64, z in 0.0..89.0f64, az in 0.0..360.0f64, curved in any::<bool>()) {
        let base = scene(cs, curved, 1.0);
        let mut turned = base.clone();
        let r = rot.to_radians();
        for c in &mut turned.cities {
            if let skyglow_core::scene::CityPosition::Local { east_km, north_km } = &mut c.position {
                // Azimuth is clockwise from north: rotate (north, east) by +r.
                let (e, n) = (*east_km, *north_km);
                *east_km = e * r.cos() + n * r.sin();
                *north_km = n * r.cos() - e * r.sin();
            }
        }
        let (a, b) = (luminance(&base, z, az), luminance(&turned, z, az + rot));
        prop_assert!(close(a, b, 1e-8), "{a} vs {b}");
    }

    #[test]
    fn luminance_is_symmetric_in_beta_and_minus_beta(c in city(), beta in 0.0..180.0f64, z in 0.0..90.0f64, curved in any::<bool>()) {
        let s = scene(vec![c.clone()], curved, 1.0);
        let b = s.bearing(&s.cities[0]);
        let azimuth = b.azimuth_rad.to_degrees();
        let (p, m) = (luminance(&s, z, azimuth + beta), luminance(&s, z, azimuth - beta));
        prop_assert!(close(p, m, 1e-9), "{p} vs {m}");
    }
}
