//! Far cities and grazing lines of sight: `fast`'s direct rule against the reference.

mod common;

use skyglow_core::scene::{City, EffectSetting, Scene};
use skyglow_core::{Direction, Method, RenderPlan, Sky};
use skyglow_model::methods::{FastParams, ReferenceParams};

fn far_scene(distance_km: f64, population: f64, k: f64, curved: bool) -> Scene {
    let mut scene = Scene {
        cities: vec![City::point("far", 0.0, distance_km, population)],
        ..Scene::default()
    };
    scene.atmosphere.k = k;
    scene.effects.earth_curvature = if curved {
        EffectSetting::On
    } else {
        EffectSetting::Off
    };
    scene.effects.double_scattering = EffectSetting::On;
    scene.effects.extended_cities = EffectSetting::On;
    scene
}

fn fixed_sky(scene: &Scene) -> Sky {
    Sky::prepare(scene, &RenderPlan::fixed(scene))
}

/// Below this luminance (cd/m²; 1e-8 of the natural sky's 1.7e-4) a direction is not held to a
/// relative error: there the light has crossed tens of optical depths (a city above the observer
/// seen through the ground's shadow) and only an absolute bound of t times this is kept.
const FLOOR_CD_M2: f64 = 1e-12;

/// The relative error of `value` against `reference`, or its absolute error in units of the floor
/// where the reference is below it.
fn error(value: f64, reference: f64) -> f64 {
    (value - reference).abs() / reference.max(FLOOR_CD_M2)
}

const TOLERANCES: [f64; 3] = [1e-2, 1e-3, 1e-4];

fn reference() -> Method {
    Method::Reference(ReferenceParams { rel_tol: 1e-9 })
}

/// Directions of the table and around them: every distance, toward, across and away,
/// from the zenith to the horizon.
fn far_directions() -> Vec<(f64, f64)> {
    let zeniths = [
        0.0, 30.0, 45.0, 60.0, 75.0, 85.0, 88.0, 89.0, 89.5, 89.9, 89.99, 89.999, 90.0,
    ];
    zeniths
        .iter()
        .flat_map(|&z| [0.0, 2.0, 30.0, 90.0, 180.0].map(move |az| (z, az)))
        .collect()
}

#[test]
fn far_cities_keep_the_tolerance_of_the_direct_rule_at_every_distance() {
    use rayon::prelude::*;
    let mut failures = Vec::new();
    for &d in &[
        50.0, 100.0, 200.0, 250.0, 300.0, 400.0, 600.0, 800.0, 1000.0,
    ] {
        for (k, curved) in [(1.0, true), (1.0, false), (0.0, true), (3.0, true)] {
            let sky = &fixed_sky(&far_scene(d, 1e7, k, curved));
            let found: Vec<String> = far_directions()
                .par_iter()
                .flat_map_iter(|&(z, az)| {
                    let dir = Direction::from_degrees(z, az);
                    let r = sky.eval(dir, &reference()).luminance_cd_m2;
                    TOLERANCES.iter().filter_map(move |&t| {
                        let f = sky.eval(dir, &Method::Fast(FastParams { tolerance: t }));
                        let e = error(f.luminance_cd_m2, r);
                        (e > t).then(|| format!("D {d} K {k} curved {curved} z {z} az {az}: t {t} off by {e:.2e}"))
                    }).collect::<Vec<_>>()
                })
                .collect();
            failures.extend(found);
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A small deterministic generator (xorshift64*), so that a failure names a case that replays.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.next()
    }
    fn log_range(&mut self, lo: f64, hi: f64) -> f64 {
        (self.range(lo.ln(), hi.ln())).exp()
    }
}

/// One random point city and direction of the suite.
#[derive(Debug, Clone)]
struct RandomCase {
    scene: Scene,
    zenith_deg: f64,
    azimuth_deg: f64,
}

fn random_case(seed: u64) -> RandomCase {
    let mut rng = Rng(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) | 1);
    let distance = rng.log_range(0.1, 1000.0);
    let mut scene = far_scene(distance, 1e7, rng.range(0.0, 5.0), rng.next() < 0.7);
    if rng.next() < 0.3 {
        scene.atmosphere.k = 0.0;
    }
    if rng.next() < 0.5 {
        scene.atmosphere.aerosol_phase = skyglow_core::AerosolPhase::Garstang1991;
    }
    if rng.next() < 0.4 {
        scene.observer.altitude_km = rng.range(0.0, 4.0);
    }
    if rng.next() < 0.4 {
        scene.cities[0].altitude_km = rng.range(0.0, 3.0);
    }
    // Towards the city half the time, grazing the horizon a third of the time.
    let zenith_deg = match rng.next() {
        x if x < 0.33 => 90.0 - rng.log_range(1e-4, 3.0),
        _ => rng.range(0.0, 90.0),
    };
    let azimuth_deg = if rng.next() < 0.5 {
        rng.range(-5.0, 5.0)
    } else {
        rng.range(0.0, 360.0)
    };
    RandomCase {
        scene,
        zenith_deg,
        azimuth_deg,
    }
}

/// Lines of sight over the whole domain (cities 0.1 to 1000 km, K 0 to 5, both Earths, both phase
/// functions, cities and observers up to 3 and 4 km high, a third of them within 3° of the
/// horizon, half toward the city): the direct rule keeps every tolerance against the reference.
#[test]
fn a_random_suite_of_lines_of_sight_keeps_every_tolerance() {
    use rayon::prelude::*;
    let results: Vec<(u64, usize, f64, u64)> = (0..4000u64)
        .into_par_iter()
        .flat_map_iter(|seed| {
            let case = random_case(seed);
            let sky = fixed_sky(&case.scene);
            let dir = Direction::from_degrees(case.zenith_deg, case.azimuth_deg);
            let r = sky.eval(dir, &reference()).luminance_cd_m2;
            TOLERANCES
                .iter()
                .enumerate()
                .map(|(i, &t)| {
                    let f = sky.eval(dir, &Method::Fast(FastParams { tolerance: t }));
                    (seed, i, error(f.luminance_cd_m2, r), f.evaluations)
                })
                .collect::<Vec<_>>()
        })
        .collect();
    for (i, t) in TOLERANCES.iter().enumerate() {
        let of_t = results.iter().filter(|r| r.1 == i);
        let worst = of_t.clone().map(|r| r.2).fold(0.0, f64::max);
        let evaluations: u64 = of_t.map(|r| r.3).sum();
        eprintln!(
            "tolerance {t}: worst {worst:.2e}, {:.1} evaluations a line",
            evaluations as f64 / 4000.0
        );
    }
    let failures: Vec<String> = results
        .iter()
        .filter(|r| r.2 > TOLERANCES[r.1])
        .map(|r| {
            format!(
                "seed {} ({:?}): t {} off by {:.2e}",
                r.0,
                random_case(r.0),
                TOLERANCES[r.1],
                r.2
            )
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Directions over the whole sky for an image method: zenith angles denser toward the horizon,
/// azimuths denser toward the city (due north).
fn sky_directions() -> Vec<(f64, f64)> {
    let mut zeniths: Vec<f64> = (0..18).map(|i| 5.0 * i as f64).collect();
    zeniths.extend([
        87.0, 88.5, 89.3, 89.75, 89.8, 89.83, 89.87, 89.95, 89.99, 90.0,
    ]);
    let mut azimuths: Vec<f64> = (0..12).map(|i| 30.0 * i as f64 + 7.0).collect();
    azimuths.extend([0.0, 0.3, 1.0, 3.0, -2.0]);
    zeniths
        .iter()
        .flat_map(|&z| azimuths.iter().map(move |&az| (z, az)))
        .collect()
}

#[test]
fn far_city_tables_keep_the_tolerance() {
    use rayon::prelude::*;
    use skyglow_core::fast::sky::FastSky;
    let mut failures = Vec::new();
    for &d in &[100.0, 300.0, 600.0, 1000.0] {
        let sky = fixed_sky(&far_scene(d, 1e7, 1.0, true));
        let directions = sky_directions();
        let references: Vec<f64> = directions
            .par_iter()
            .map(|&(z, az)| {
                sky.eval(Direction::from_degrees(z, az), &reference())
                    .luminance_cd_m2
            })
            .collect();
        for t in [1e-2, 1e-3] {
            let fast = FastSky::build(&sky, &FastParams { tolerance: t });
            let mut worst = 0.0f64;
            for (&(z, az), &r) in directions.iter().zip(&references) {
                let (v, _) = fast.luminance(Direction::from_degrees(z, az));
                let e = error(v, r);
                worst = worst.max(e);
                if e > t {
                    failures.push(format!("D {d} z {z} az {az}: tables at {t} off by {e:.2e}"));
                }
            }
            let bypassed = fast.tables().iter().flatten().filter(|t| t.bypass).count();
            eprintln!(
                "D {d} tolerance {t}: worst {worst:.2e}, estimate {:.2e}, {bypassed} table(s) bypassed",
                fast.estimated_error()
            );
            // A bypassed table is still right (its city is integrated directly), but 10 to 20
            // times slower: a far city's table must hold its tolerance.
            if bypassed > 0 {
                failures.push(format!("D {d}: the table at {t} was bypassed"));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A random scene of several cities over the whole domain, planned at `tolerance` like any render.
fn random_scene(seed: u64, tolerance: f64) -> Scene {
    let mut rng = Rng(seed.wrapping_mul(0xD1B5_4A32_D192_ED03) | 1);
    let mut scene = Scene::default();
    scene.atmosphere.k = if rng.next() < 0.2 {
        0.0
    } else {
        rng.range(0.0, 5.0)
    };
    if rng.next() < 0.5 {
        scene.atmosphere.aerosol_phase = skyglow_core::AerosolPhase::Garstang1991;
    }
    if rng.next() < 0.3 {
        scene.observer.altitude_km = rng.range(0.0, 3.0);
    }
    scene.render.tolerance = tolerance;
    let count = 1 + (rng.next() * 6.0) as usize;
    scene.cities = (0..count)
        .map(|i| {
            let d = rng.log_range(0.1, 1000.0);
            let az = rng.range(0.0, std::f64::consts::TAU);
            let mut city = City::point(
                &format!("c{i}"),
                d * az.sin(),
                d * az.cos(),
                rng.log_range(1e2, 1e7),
            );
            if rng.next() < 0.3 {
                city.altitude_km = rng.range(0.0, 2.0);
            }
            // A few small disks: the nested reference costs seconds a direction for each.
            if rng.next() < 0.15 {
                city.radius_km = rng.range(0.2, 3.0).min(0.8 * d);
            }
            city
        })
        .collect();
    scene
}

/// The whole of `fast` (the auto plan at the tolerance, the tables, the faint bands, the direct
/// zones) against the reference with every effect on, on random scenes of several cities.
#[test]
fn random_scenes_keep_the_tolerance_through_the_plan_and_the_tables() {
    use rayon::prelude::*;
    use skyglow_core::fast::sky::FastSky;
    use skyglow_core::plan::Views;
    let mut failures = Vec::new();
    for seed in 0..16u64 {
        let started = std::time::Instant::now();
        let t = if seed % 4 == 3 { 1e-3 } else { 1e-2 };
        let scene = random_scene(seed, t);
        // Planned for the views checked, down to the horizon (`Views::hemisphere()` stops at
        // 89.9°: a render plans for its own pixels, and a city culled for views down to 89.9° may
        // matter at 89.95°, as seed 108's 372 km town does where a near town's light ends).
        let views = Views::Hemisphere {
            max_zenith_rad: std::f64::consts::FRAC_PI_2,
        };
        let sky = Sky::prepare(&scene, &RenderPlan::new(&scene, &views));
        let truth = Sky::prepare(&scene, &RenderPlan::everything(&scene));
        let fast = FastSky::build(&sky, &FastParams { tolerance: t });
        let mut rng = Rng(seed + 77);
        let mut directions: Vec<(f64, f64)> = (0..24)
            .map(|_| (rng.range(0.0, 90.0), rng.range(0.0, 360.0)))
            .collect();
        for city in &scene.cities {
            let az = scene.bearing(city).azimuth_rad.to_degrees();
            for z in [45.0, 85.0, 89.5, 89.95] {
                directions.push((z, az + rng.range(-1.0, 1.0)));
            }
        }
        // The nested disk reference at 1e-5 is within about 1e-6 of tighter runs (hard_cases.rs)
        // and six times cheaper than at 1e-6.
        let disk_tol = if scene.cities.iter().any(|c| c.radius_km > 0.0) {
            1e-5
        } else {
            1e-9
        };
        let found: Vec<String> = directions
            .par_iter()
            .filter_map(|&(z, az)| {
                let dir = Direction::from_degrees(z, az);
                let r = truth
                    .eval(
                        dir,
                        &Method::Reference(ReferenceParams { rel_tol: disk_tol }),
                    )
                    .luminance_cd_m2;
                let (v, _) = fast.luminance(dir);
                let e = error(v, r);
                (e > t).then(|| {
                    format!(
                        "seed {seed} t {t} z {z:.4} az {az:.4}: off by {e:.2e} ({v:e} vs {r:e})"
                    )
                })
            })
            .collect();
        eprintln!(
            "seed {seed}: {} cities ({} disks), t {t}, {:.1} s",
            scene.cities.len(),
            scene.cities.iter().filter(|c| c.radius_km > 0.0).count(),
            started.elapsed().as_secs_f64()
        );
        failures.extend(found);
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// A table's faint band (below 1e-3 of its open-sky peak) is known to the bound its self-check
/// measured there (`CityTable::faint_bound`, which a render's faint-band rule sums): it holds at
/// every faint lookup of a dense grid of directions, far more than the check's points, for far
/// towns, a town above the observer and an observer high above the towns, at 1 % and 0.1 %.
#[test]
fn a_tables_faint_band_keeps_its_measured_bound() {
    use rayon::prelude::*;
    use skyglow_core::fast::sky::FastSky;
    let cases: Vec<(&str, Scene)> = vec![
        ("50 km", far_scene(50.0, 1e5, 1.0, true)),
        ("300 km", far_scene(300.0, 1e6, 1.0, true)),
        ("800 km, K = 3", far_scene(800.0, 1e7, 3.0, true)),
        ("above the observer", {
            let mut s = far_scene(40.0, 1e5, 1.0, true);
            s.cities[0] = s.cities[0].clone().with_altitude(1.5);
            s
        }),
        ("observer at 2 km", {
            let mut s = far_scene(120.0, 1e5, 1.0, true);
            s.observer.altitude_km = 2.0;
            s
        }),
    ];
    let mut directions: Vec<Direction> = Vec::new();
    for e in [
        0.21, 0.25, 0.3, 0.4, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 4.0, 6.0, 9.0, 14.0, 20.0, 30.0, 45.0,
        60.0, 75.0, 90.0,
    ] {
        for a in 0..144 {
            directions.push(Direction::from_degrees(90.0 - e, 2.5 * a as f64 + 0.3));
        }
    }
    let mut failures = Vec::new();
    let mut measured = 0;
    for (name, scene) in &cases {
        let sky = fixed_sky(scene);
        for t in [1e-2, 1e-3] {
            let fast = FastSky::build(&sky, &FastParams { tolerance: t });
            let table = fast.tables()[0].as_ref().expect("a table");
            let most = 2e-3 * table.export().open_peak;
            if table.faint_bound() < most {
                measured += 1;
            }
            let direct = Method::Fast(FastParams { tolerance: 1e-5 });
            let (faint, worst) = directions
                .par_iter()
                .filter_map(|&dir| {
                    let v = table.value(dir).filter(|&v| table.is_faint(v))?;
                    let exact = sky.cities[0].integral(dir, &direct).value.max(0.0);
                    Some((v - exact).abs() / table.faint_bound())
                })
                .fold(|| (0, 0.0f64), |(n, w), e| (n + 1, w.max(e)))
                .reduce(|| (0, 0.0), |a, b| (a.0 + b.0, a.1.max(b.1)));
            eprintln!(
                "{name} at {t}: {faint} faint lookups, worst miss {worst:.3} of the bound ({:.2e} of the peak)",
                table.faint_bound() / table.export().open_peak
            );
            if worst > 1.0 {
                failures.push(format!(
                    "{name} at {t}: a faint miss {worst:.3} times its bound"
                ));
            }
        }
    }
    // The bound is the check's, not the band's ceiling, for most of them.
    assert!(
        measured >= 5,
        "only {measured} tables bounded by their checks"
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}
