//! The hard cases of docs/hard-cases.md over every method: the catalogue, random scenes across the
//! whole domain, continuity sweeps, and whole images. A failure prints the scene and the direction
//! as a `skyglow eval` command that replays it.

use proptest::prelude::*;
use rayon::prelude::*;
use skyglow_core::plan::Views;
use skyglow_core::render::{
    CpuRenderer, Evaluator, PreparedRenderer, never_cancelled, no_progress,
};
use skyglow_core::scene::{City, EffectSetting, Scene};
use skyglow_core::{Camera, Direction, Frame, Method, RenderPlan, Sky};
use skyglow_model::methods::{FastParams, ReferenceParams};
use skyglow_tests::{literal_sky, luminance, replay};
use std::sync::Arc;

/// Pixels dimmer than this are not held to relative tolerances, cd/m² (as in the bench).
const FLOOR: f64 = skyglow_core::render::compare::ERROR_FLOOR_CD_M2;

fn reference() -> Method {
    Method::Reference(ReferenceParams { rel_tol: 1e-6 })
}

fn methods() -> Vec<Method> {
    // The reference at 1e-5: finiteness does not depend on how tight it is, and a disk costs it
    // millions of evaluations per direction at 1e-6.
    let mut methods = vec![Method::Reference(ReferenceParams { rel_tol: 1e-5 })];
    methods.extend(
        ["paper", "uniform", "fast"]
            .iter()
            .map(|n| Method::from_name(n).expect("method")),
    );
    methods
}

fn one_city(d: f64, curved: bool) -> Scene {
    let mut s = Scene {
        cities: vec![City::point("city", 0.0, d, 1e6)],
        ..Scene::default()
    };
    s.effects.earth_curvature = if curved {
        EffectSetting::On
    } else {
        EffectSetting::Off
    };
    s
}

/// One hard case: a scene and the directions (zenith, azimuth in degrees) that make it hard.
struct Case {
    name: &'static str,
    scene: Scene,
    directions: Vec<(f64, f64)>,
}

fn catalogue() -> Vec<Case> {
    let mut cases = Vec::new();
    let horizon: Vec<(f64, f64)> = [85.0, 87.0, 88.5, 89.5, 89.9, 89.99, 90.0]
        .iter()
        .flat_map(|&z| [0.0, 1.0, 30.0, 90.0, 180.0].map(move |b| (z, b)))
        .collect();
    cases.push(Case {
        name: "horizon, flat Earth",
        scene: one_city(20.0, false),
        directions: horizon.clone(),
    });
    cases.push(Case {
        name: "horizon, curved Earth",
        scene: one_city(20.0, true),
        directions: horizon,
    });
    let straight: Vec<(f64, f64)> = [87.0, 88.0, 89.0, 89.5, 89.9, 89.99]
        .iter()
        .flat_map(|&z| [0.0, 0.01, 0.1, 0.5, 1.0, 2.0].map(move |b| (z, b)))
        .collect();
    cases.push(Case {
        name: "straight at a city, low",
        scene: one_city(10.0, true),
        directions: straight,
    });
    for d in [0.011, 0.05, 0.3] {
        cases.push(Case {
            name: "a point city very close",
            scene: one_city(d, false),
            directions: vec![
                (0.0, 0.0),
                (45.0, 0.0),
                (89.0, 0.0),
                (89.0, 180.0),
                (60.0, 90.0),
            ],
        });
    }
    for (d, name) in [
        (0.0f64, "observer at a disk's centre"),
        (2.5, "observer inside a disk"),
        (4.999, "observer just inside a disk's edge"),
        (5.0, "observer on a disk's edge"),
        (5.001, "observer just outside a disk"),
    ] {
        let mut s = one_city(d.max(1e-9), false);
        s.cities[0].radius_km = 5.0;
        cases.push(Case {
            name,
            scene: s,
            directions: vec![
                (0.0, 0.0),
                (70.0, 0.0),
                (89.5, 0.0),
                (89.5, 180.0),
                (85.0, 90.0),
            ],
        });
    }
    for d in [100.0, 300.0, 1000.0] {
        cases.push(Case {
            name: "a very far city, curved Earth",
            scene: one_city(d, true),
            directions: vec![
                (0.0, 0.0),
                (60.0, 0.0),
                (85.0, 0.0),
                (89.9, 0.0),
                (89.9, 90.0),
                (89.9, 180.0),
                (80.0, 180.0),
            ],
        });
    }
    for k in [0.0, 5.0] {
        let mut s = one_city(15.0, true);
        s.atmosphere.k = k;
        cases.push(Case {
            name: "K at the ends of its range",
            scene: s,
            directions: vec![(0.0, 0.0), (80.0, 0.0), (89.9, 0.0), (89.9, 180.0)],
        });
    }
    let mut high = one_city(10.0, true);
    high.observer.altitude_km = 5.0;
    cases.push(Case {
        name: "observer 5 km above the city",
        scene: high,
        directions: vec![
            (0.0, 0.0),
            (60.0, 0.0),
            (89.0, 0.0),
            (90.0, 0.0),
            (90.0, 180.0),
        ],
    });
    let mut above = one_city(10.0, true);
    above.cities[0].altitude_km = 2.0;
    cases.push(Case {
        name: "city 2 km above the observer",
        scene: above,
        directions: vec![
            (0.0, 0.0),
            (78.0, 0.0),
            (78.7, 0.0),
            (79.0, 0.5),
            (85.0, 0.0),
            (89.0, 180.0),
        ],
    });
    for p in [1.0, 1e8] {
        let mut s = one_city(8.0, true);
        s.cities[0].output = skyglow_core::scene::CityOutput::Population { population: p };
        cases.push(Case {
            name: "population at the ends of its range",
            scene: s,
            directions: vec![(0.0, 0.0), (85.0, 0.0), (89.9, 90.0)],
        });
    }
    // Scattering-angle kinks: θ (angle from the city's direction) near 10°, 90° and 124°.
    // Towards the city at elevation θ for θ ≤ 90°; away from it at elevation 180° − θ beyond.
    let kinks: Vec<(f64, f64)> = [9.9, 10.0, 10.1, 89.9, 90.0, 90.1, 123.9, 124.0, 124.1]
        .iter()
        .map(|&t: &f64| {
            if t <= 90.0 {
                (90.0 - t, 0.0)
            } else {
                (t - 90.0, 180.0)
            }
        })
        .collect();
    for phase in [
        skyglow_core::AerosolPhase::Garstang1986,
        skyglow_core::AerosolPhase::Garstang1991,
    ] {
        let mut s = one_city(12.0, false);
        s.atmosphere.aerosol_phase = phase;
        cases.push(Case {
            name: "aerosol phase kinks",
            scene: s,
            directions: kinks.clone(),
        });
    }
    // Long optical paths where exp underflows: K = 5, a city 600 km away, at the horizon.
    let mut murky = one_city(600.0, true);
    murky.atmosphere.k = 5.0;
    cases.push(Case {
        name: "long optical paths",
        scene: murky,
        directions: vec![(89.5, 0.0), (89.99, 0.0), (70.0, 0.0), (89.99, 180.0)],
    });
    cases
}

fn check_finite(case: &Case, method: &Method) {
    let sky = literal_sky(&case.scene);
    for &(z, az) in &case.directions {
        let v = luminance(&sky, z, az, method);
        assert!(
            v.is_finite() && v >= 0.0,
            "{}: {} gave {v} at z={z} az={az}; replay:\n{}",
            case.name,
            method.name(),
            replay(&case.scene, z, az, method)
        );
    }
}

#[test]
fn every_method_is_finite_and_not_negative_on_every_hard_case() {
    let cases = catalogue();
    cases.par_iter().for_each(|case| {
        for m in methods() {
            check_finite(case, &m);
        }
    });
}

#[test]
fn fast_keeps_its_tolerance_and_the_reference_agrees_with_an_independent_rule_on_every_hard_case() {
    let independent = Method::Fast(FastParams { tolerance: 1e-9 });
    let cases = catalogue();
    let failures: Vec<String> = cases
        .par_iter()
        .flat_map(|case| {
            let sky = literal_sky(&case.scene);
            let mut out = Vec::new();
            for &(z, az) in &case.directions {
                let r = luminance(&sky, z, az, &reference());
                if r <= FLOOR {
                    continue;
                }
                // The fixed disk rule at its finest (24 x 16 nodes a piece) agrees with the nested
                // adaptive reference to 1.5e-4 (the reference itself moves by 1e-9 from 1e-7 to
                // 1e-9 there): disks are held to 3e-4, lines of sight to 1e-5.
                let independent_tol = if case.scene.cities[0].radius_km > 0.0 {
                    3e-4
                } else {
                    1e-5
                };
                for (method, tol) in [
                    (Method::from_name("fast").expect("fast"), 0.01),
                    (independent.clone(), independent_tol),
                ] {
                    let v = luminance(&sky, z, az, &method);
                    let rel = (v - r).abs() / r;
                    if rel > tol {
                        out.push(format!(
                            "{}: {} off by {rel:.2e} (> {tol}) at z={z} az={az}; replay:\n{}",
                            case.name,
                            method.describe(),
                            replay(&case.scene, z, az, &method)
                        ));
                    }
                }
            }
            out
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
}

#[test]
fn a_city_below_the_horizon_gives_exactly_zero() {
    // 1000 km away on a curved Earth, looking horizontally away from it: the line of sight never
    // rises above the city's horizon plane.
    let scene = one_city(1000.0, true);
    let sky = literal_sky(&scene);
    for m in methods() {
        for az in [120.0, 180.0, 240.0] {
            assert_eq!(
                luminance(&sky, 90.0, az, &m),
                0.0,
                "{}",
                replay(&scene, 90.0, az, &m)
            );
        }
    }
}

/// The values of `method` along a sweep (the fast tables for `fast`, as a render uses them).
fn sweep_values(scene: &Scene, method: &Method, points: &[(f64, f64)]) -> Vec<f64> {
    let sky = Arc::new(literal_sky(scene));
    let evaluator = match method {
        Method::Fast(p) if p.tolerance >= 1e-4 => Evaluator::new(sky, method),
        other => Evaluator::Direct(sky, other.clone()),
    };
    points
        .par_iter()
        .map(|&(z, az)| evaluator.luminance(Direction::from_degrees(z, az)).0)
        .collect()
}

/// Relative change between neighbouring values.
fn relative_changes(values: &[f64]) -> Vec<f64> {
    let mut changes = vec![0.0];
    changes.extend(
        values
            .windows(2)
            .map(|w| (w[0] - w[1]).abs() / w[0].min(w[1]).max(FLOOR)),
    );
    changes
}

/// Neighbouring values of a sweep may differ by no more than the physics allows. Near a point city
/// the sky varies as 1/θ and just above the horizon as 1/e, so over a step Δ the relative change
/// is at most 3Δ/min(θ, e) (θ the angle to the city's direction, e the elevation). Where the light
/// switches off (a line of sight sinking into a city's shadow on a curved Earth) the change is
/// steeper than that, and the allowance is then 1.5x what an independent evaluation (`witness`)
/// changes over the same or the neighbouring steps. Either way, 2x the method's tolerance and 1e-3
/// are added. A spike or a step in one method shows as a change its witness does not have.
fn check_sweep(
    scene: &Scene,
    method: &Method,
    tolerance: f64,
    points: &[(f64, f64)],
    witness: Option<&[f64]>,
) {
    let values = sweep_values(scene, method, points);
    let changes = relative_changes(&values);
    let witness_changes = witness.map(relative_changes);
    let bearing = scene.bearing(&scene.cities[0]);
    for i in 1..points.len() {
        let (z, az) = points[i];
        let step = ((points[i].0 - points[i - 1].0).abs() + (points[i].1 - points[i - 1].1).abs())
            .to_radians();
        let e = (90.0 - z).to_radians().max(1e-6);
        let rel_az = (az.to_radians() - bearing.azimuth_rad).abs();
        let theta = ((90.0 - z).to_radians().powi(2) + rel_az.powi(2))
            .sqrt()
            .max(1e-6);
        let mut physics = 3.0 * step / theta.min(e);
        if let Some(w) = &witness_changes {
            let near = w[i.saturating_sub(1).max(1)..=(i + 1).min(w.len() - 1)]
                .iter()
                .fold(0.0f64, |a, &b| a.max(b));
            physics = physics.max(1.5 * near);
        }
        let bound = physics + 2.0 * tolerance + 1e-3;
        assert!(
            changes[i] <= bound,
            "{}: jump of {:.3e} (bound {bound:.3e}) between {:?} and {:?}; replay:\n{}",
            method.describe(),
            changes[i],
            points[i - 1],
            points[i],
            replay(scene, z, az, method)
        );
    }
}

#[test]
fn sweeps_in_zenith_and_azimuth_across_the_hard_regions_have_no_spikes_or_steps() {
    let scene = one_city(10.0, true);
    let zenith: Vec<(f64, f64)> = (0..=500).map(|i| (85.0 + 0.01 * i as f64, 0.5)).collect();
    let azimuth: Vec<(f64, f64)> = (0..=400).map(|i| (89.0, -2.0 + 0.01 * i as f64)).collect();
    let away: Vec<(f64, f64)> = (0..=300).map(|i| (87.0 + 0.01 * i as f64, 150.0)).collect();
    let independent = Method::Fast(FastParams { tolerance: 1e-9 });
    for points in [&zenith, &azimuth, &away] {
        let reference_values = sweep_values(&scene, &reference(), points);
        let independent_values = sweep_values(&scene, &independent, points);
        check_sweep(
            &scene,
            &Method::from_name("fast").expect("fast"),
            0.01,
            points,
            Some(&reference_values),
        );
        check_sweep(
            &scene,
            &reference(),
            1e-6,
            points,
            Some(&independent_values),
        );
    }
    // A disk with the observer on its edge: the azimuth sweep crosses the disk's kinks.
    let mut edge = one_city(5.0, false);
    edge.cities[0].radius_km = 5.0;
    let around: Vec<(f64, f64)> = (0..=180).map(|i| (80.0, 80.0 + 0.1 * i as f64)).collect();
    check_sweep(
        &edge,
        &Method::from_name("fast").expect("fast"),
        0.01,
        &around,
        None,
    );
}

/// The pixels of a w×h all-sky image that a per-direction method is run on: every `band_stride`-th
/// pixel within 3° of the horizon (where the hard cases are) and a `grid`-pixel grid elsewhere.
fn sampled_pixels(
    camera: &Camera,
    w: usize,
    h: usize,
    band_stride: usize,
    grid: usize,
) -> Vec<(usize, usize)> {
    (0..h)
        .flat_map(|y| (0..w).map(move |x| (x, y)))
        .filter(|&(x, y)| match camera.direction(x, y, w, h) {
            Some(d) if d.zenith_rad.to_degrees() > 87.0 => (x + w * y).is_multiple_of(band_stride),
            Some(_) => x.is_multiple_of(grid) && y.is_multiple_of(grid),
            None => false,
        })
        .collect()
}

fn assert_all_good(values: &[f64], what: &str) {
    let bad: Vec<String> = values
        .iter()
        .enumerate()
        .filter(|(_, v)| !(v.is_finite() && **v >= 0.0))
        .take(10)
        .map(|(i, v)| format!("#{i} = {v}"))
        .collect();
    assert!(bad.is_empty(), "{what}: bad pixels {bad:?}");
}

#[test]
fn whole_1024_images_of_hard_scenes_have_no_nan_inf_or_negative_pixel() {
    // The fast tables render every pixel of the 1024×1024 image under the scene's plan, as
    // `skyglow render` does (the hard scene's 12 km metropolis 150 km away is then a point; as a
    // disk its outline's direct zone was half this test's time). The per-direction methods cost
    // seconds (reference) to milliseconds (uniform) per pixel of the hard scene, whose observer
    // stands inside a disk city, so they run on a sample of the same image, of the literal sky
    // (every disk a disk): the horizon band densely, a grid elsewhere.
    let mut scenes = vec![Scene::hard()];
    let mut murky = Scene::hard();
    murky.atmosphere.k = 5.0;
    murky.cities.retain(|c| c.radius_km == 0.0);
    murky.cities.push(City::point("far", 400.0, 300.0, 5e6));
    scenes.push(murky);
    let (w, h) = (1024usize, 1024usize);
    let camera = Camera::AllSky;
    for scene in &scenes {
        let fast = Method::Fast(FastParams { tolerance: 0.01 });
        let plan = RenderPlan::for_method(scene, &Views::of_camera(&camera, w, h), &fast);
        let tables = CpuRenderer::new(Evaluator::new(Arc::new(Sky::prepare(scene, &plan)), &fast));
        let image = tables
            .render(&Frame::whole(camera, w, h), &no_progress, &never_cancelled)
            .expect("never cancelled")
            .image;
        let pixels: Vec<f64> = image
            .luminance_cd_m2
            .iter()
            .map(|&v| f64::from(v))
            .collect();
        assert_all_good(&pixels, "fast tables");
        let sky = literal_sky(scene);
        for (method, band_stride, grid) in [
            (Method::from_name("uniform").expect("uniform"), 64, 64),
            // The paper's sampler spends seconds a pixel inside the disk: a sparser sample
            // (about 25 pixels a scene) keeps this test to a few minutes on two cores.
            (Method::from_name("paper").expect("paper"), 4096, 256),
            (
                Method::Reference(ReferenceParams { rel_tol: 1e-4 }),
                8192,
                512,
            ),
        ] {
            let pixels = sampled_pixels(&camera, w, h, band_stride, grid);
            let values: Vec<f64> = pixels
                .par_iter()
                .map(|&(x, y)| {
                    camera
                        .direction(x, y, w, h)
                        .map_or(0.0, |d| sky.eval(d, &method).luminance_cd_m2)
                })
                .collect();
            assert_all_good(
                &values,
                &format!("{} on {} pixels", method.name(), pixels.len()),
            );
        }
    }
}

fn scene_strategy() -> impl Strategy<Value = Scene> {
    let city = (
        0.02f64..800.0,
        0.0f64..360.0,
        0.0f64..8.0,
        0.0f64..1.0,
        0.0f64..2.0,
        prop::bool::weighted(0.3),
    );
    (
        prop::collection::vec(city, 1..4),
        0.0f64..5.0,
        any::<bool>(),
        any::<bool>(),
        0.0f64..3.0,
    )
        .prop_map(|(cities, k, curved, phase91, observer_alt)| {
            let mut s = Scene::default();
            s.atmosphere.k = k;
            s.atmosphere.aerosol_phase = if phase91 {
                skyglow_core::AerosolPhase::Garstang1991
            } else {
                skyglow_core::AerosolPhase::Garstang1986
            };
            s.effects.earth_curvature = if curved {
                EffectSetting::On
            } else {
                EffectSetting::Off
            };
            s.observer.altitude_km = observer_alt;
            s.cities = cities
                .into_iter()
                .enumerate()
                .map(|(i, (d, az, logp, alt, r, disk))| {
                    let (e, n) = (d * az.to_radians().sin(), d * az.to_radians().cos());
                    let c =
                        City::point(&format!("c{i}"), e, n, 10f64.powf(logp)).with_altitude(alt);
                    if disk {
                        c.with_radius(r.min(0.5 * d).max(0.01))
                    } else {
                        c
                    }
                })
                .collect();
            s
        })
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 24, .. ProptestConfig::default() })]

    #[test]
    fn random_scenes_are_finite_and_every_method_keeps_its_tolerance(
        scene in scene_strategy(),
        z in prop_oneof![0.0f64..80.0, 80.0f64..90.0],
        az in 0.0f64..360.0,
    ) {
        prop_assume!(scene.validate().is_ok());
        let sky = literal_sky(&scene);
        let r = luminance(&sky, z, az, &reference());
        let tight = sky.eval(Direction::from_degrees(z, az), &Method::Reference(ReferenceParams { rel_tol: 1e-9 }));
        let loose = sky.eval(Direction::from_degrees(z, az), &Method::Reference(ReferenceParams { rel_tol: 1e-5 }));
        prop_assert!(r.is_finite() && r >= 0.0);
        // The reference's error estimate is honest against a tighter run.
        let actual = (loose.luminance_cd_m2 - tight.luminance_cd_m2).abs();
        prop_assert!(actual <= loose.error_estimate_cd_m2 + tight.error_estimate_cd_m2.max(0.0) + 1e-300,
            "estimate {} < actual {actual}; replay:\n{}", loose.error_estimate_cd_m2, replay(&scene, z, az, &reference()));
        for m in methods() {
            let v = luminance(&sky, z, az, &m);
            prop_assert!(v.is_finite() && v >= 0.0, "{} gave {v}; replay:\n{}", m.name(), replay(&scene, z, az, &m));
            if let Method::Fast(p) = &m
                && r > FLOOR
            {
                prop_assert!((v - r).abs() <= p.tolerance * r, "fast off by {:.3e}; replay:\n{}", (v - r).abs() / r, replay(&scene, z, az, &m));
            }
        }
    }
}
