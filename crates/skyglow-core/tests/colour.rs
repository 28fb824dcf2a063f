//! Colour: the spectral atmosphere leaves the V-band model unchanged at 550 nm, the lamp spectra
//! are normalised to photopic lumens, and the few wavelength nodes of a colour render agree with
//! the dense spectral reference (a node every 5 nm) in every band.

use skyglow_core::plan::Views;
use skyglow_core::products::colour::{
    self, ALL_BANDS, BANDS, ColourPlan, NODE_ERROR_BOUND, Nodes, evaluate,
};
use skyglow_core::scene::Scene;
use skyglow_core::{Direction, Method, RenderPlan, Sky};
use skyglow_model::spectrum::{BUILTIN_LAMPS, Lamp};

fn directions() -> Vec<Direction> {
    colour::node_test_directions()
}

fn reference() -> Method {
    Method::from_name("reference").expect("reference")
}

#[test]
fn the_coefficients_at_550_nm_are_the_v_band_ones_bit_for_bit() {
    // Cities on raised ground, a disk city, city-referenced K and curvature: every coefficient.
    let mut scene = Scene::default();
    scene.atmosphere.angstrom_exponent = 0.7;
    scene.atmosphere.k_reference = skyglow_core::KReference::City;
    scene.cities[0].altitude_km = 0.4;
    scene.cities[1].radius_km = 1.5;
    scene.effects.earth_curvature = skyglow_core::EffectSetting::On;
    let at_550 = scene.atmosphere.at_wavelength(550.0);
    for altitude in [0.0, 0.4, 2.0] {
        for aerosols in [false, true] {
            assert_eq!(
                scene.atmosphere.coefficients_at(altitude, aerosols),
                at_550.coefficients_at(altitude, aerosols)
            );
        }
    }
    let plan = RenderPlan::fixed(&scene);
    let mut shifted = scene.clone();
    shifted.atmosphere = at_550;
    let (a, b) = (Sky::prepare(&scene, &plan), Sky::prepare(&shifted, &plan));
    for dir in directions() {
        let (x, y) = (a.eval(dir, &reference()), b.eval(dir, &reference()));
        assert_eq!(x.luminance_cd_m2.to_bits(), y.luminance_cd_m2.to_bits());
    }
}

#[test]
fn the_coefficients_scale_by_the_rayleigh_and_angstrom_laws() {
    let a = skyglow_core::Atmosphere {
        angstrom_exponent: 1.3,
        ..Default::default()
    };
    let v = a.coefficients_at(0.3, true);
    let blue = a.at_wavelength(440.0).coefficients_at(0.3, true);
    let ratio = 550.0f64 / 440.0;
    assert!((blue.molecular_per_km / v.molecular_per_km - ratio.powf(4.08)).abs() < 1e-12);
    assert!(
        (blue.aerosol_extinction_per_km / v.aerosol_extinction_per_km - ratio.powf(1.3)).abs()
            < 1e-12
    );
    assert_eq!(blue.molecular_scale_per_km, v.molecular_scale_per_km);
}

/// One node at 550 nm: all light sees the V-band atmosphere, so the
/// photopic band must be today's V-band luminance, for every lamp, to rounding.
#[test]
fn all_light_at_550_nm_gives_todays_v_band_luminance() {
    let mut scene = Scene::default();
    scene.cities[1].lamp = Lamp::builtin("led-4000k");
    scene.cities[2].lamp = Lamp::builtin("lps");
    let nodes = Nodes {
        wavelengths_nm: vec![550.0],
        ..Nodes::default()
    };
    let plan = ColourPlan::new(&scene, nodes);
    assert_eq!(plan.groups.len(), 3);
    let dirs = directions();
    let bands = evaluate(&scene, &plan, &Views::hemisphere(), &dirs, &reference());
    let sky = Sky::prepare(&scene, &RenderPlan::fixed(&scene));
    for (dir, b) in dirs.iter().zip(&bands) {
        let v = sky.eval(*dir, &reference()).luminance_cd_m2;
        let y = b.photopic_cd_m2();
        assert!((y / v - 1.0).abs() < 1e-12, "{y} vs {v}");
    }
}

#[test]
fn every_lamp_is_normalised_to_one_photopic_lumen() {
    for (name, _, _) in BUILTIN_LAMPS {
        let lamp = Lamp::builtin(name).expect("built in");
        assert!((lamp.photopic_lumens() - 1.0).abs() < 1e-12, "{name}");
        assert!(lamp.watts_per_nm_per_lm.iter().all(|v| *v >= 0.0));
    }
    let led = Lamp::builtin("led-4000k").expect("built in");
    let hps = Lamp::builtin("hps").expect("built in");
    // A 4000 K LED is bluer than sodium: more scotopic light per photopic lumen.
    let ratio = |lamp: &Lamp| {
        let mut scene = Scene::default();
        scene.emission.lamp = lamp.clone();
        let nodes = Nodes {
            wavelengths_nm: vec![550.0],
            ..Nodes::default()
        };
        let plan = ColourPlan::new(&scene, nodes);
        let b = plan.combine(&[1.0]);
        (b.photopic_cd_m2(), b.scotopic_photopic_ratio())
    };
    let (p_led, sp_led) = ratio(&led);
    let (p_hps, sp_hps) = ratio(&hps);
    assert!((p_led - 1.0).abs() < 1e-12 && (p_hps - 1.0).abs() < 1e-12);
    // Published S/P ratios: about 0.6 for HPS, 1.5-1.7 for 4000 K LEDs.
    assert!((0.5..0.75).contains(&sp_hps), "{sp_hps}");
    assert!((1.3..1.9).contains(&sp_led), "{sp_led}");
}

fn node_errors(scene: &Scene, nodes: &Nodes, lamps: &[&str]) -> Vec<[f64; BANDS]> {
    let lamps: Vec<Lamp> = lamps
        .iter()
        .map(|l| Lamp::builtin(l).expect("built in"))
        .collect();
    colour::node_errors(scene, nodes, &lamps, &directions(), &reference())
}

const LAMPS: [&str; 7] = [
    "hps",
    "lps",
    "mh",
    "led-2700k",
    "led-3000k",
    "led-4000k",
    "led-5000k",
];

#[test]
fn the_default_nodes_agree_with_the_dense_spectral_reference_in_every_band() {
    for (name, scene) in colour::node_test_scenes() {
        let errors = node_errors(&scene, &Nodes::default(), &LAMPS);
        for (lamp, worst) in LAMPS.iter().zip(errors) {
            for (band, e) in ALL_BANDS.iter().zip(worst) {
                assert!(
                    e < NODE_ERROR_BOUND,
                    "{name}, {lamp}, band {}: {:.4} %",
                    band.name(),
                    100.0 * e
                );
            }
        }
    }
}

#[test]
fn fewer_nodes_are_not_enough() {
    // The bound above can fail: three nodes miss the blue sky of an LED by far more, and four
    // miss the reddened light of a far city in haze.
    let led = node_errors(
        &Scene::default(),
        &Nodes::chebyshev(3, 380.0, 780.0),
        &["led-4000k"],
    );
    assert!(led[0].iter().cloned().fold(0.0, f64::max) > 2.0 * NODE_ERROR_BOUND);
    let far = &colour::node_test_scenes()[1].1;
    let four = node_errors(far, &Nodes::chebyshev(4, 380.0, 780.0), &["led-4000k"]);
    assert!(four[0].iter().cloned().fold(0.0, f64::max) > 2.0 * NODE_ERROR_BOUND);
}

/// A colour render with the fast method keeps its tolerance in every band: every 5th sky pixel
/// of a 72×72 all-sky render (4,000 sky pixels: the fast method tabulates) of the default scene
/// (HPS, and LEDs with one sodium city) against the reference method's bands at the same nodes
/// (the nodes' own error is bounded above), rendered node by node and with the nodes together
/// (`render_bands_cpu`).
#[test]
fn a_fast_colour_render_keeps_its_tolerance_in_every_band() {
    use skyglow_core::products::colour::{node_tolerance, render_bands, render_bands_cpu};
    use skyglow_core::render::{never_cancelled, no_progress, render_frame};
    use skyglow_core::{Camera, Frame};
    let mut mixed = Scene::default();
    mixed.emission.lamp = Lamp::builtin("led-4000k").expect("built in");
    mixed.cities[2].lamp = Lamp::builtin("hps");
    for scene in [Scene::default(), mixed] {
        let tolerance = scene.render.tolerance;
        let frame = Frame::whole(Camera::AllSky, 72, 72);
        let fast = Method::from_name("fast").expect("fast");
        let by_node = render_bands(&scene, &frame, &fast, |_, sky, m| {
            Ok::<_, ()>(render_frame(sky.clone(), m, &frame, &no_progress))
        })
        .expect("rendered");
        let together = render_bands_cpu(&scene, &frame, &fast, &no_progress, &never_cancelled)
            .expect("rendered");
        for c in [&by_node, &together] {
            assert_eq!(
                c.skies,
                5 * ColourPlan::new(&scene, Nodes::default()).groups.len()
            );
        }
        let mut dirs = Vec::new();
        let mut pixels = Vec::new();
        for y in 0..72 {
            for x in 0..72 {
                if let Some(d) = frame.direction(x, y) {
                    dirs.push(d);
                    pixels.push(y * 72 + x);
                }
            }
        }
        assert!(dirs.len() > skyglow_core::render::TABLE_BREAK_EVEN_PIXELS);
        let dirs: Vec<_> = dirs.into_iter().step_by(5).collect();
        let pixels: Vec<_> = pixels.into_iter().step_by(5).collect();
        let plan = ColourPlan::new(&scene, Nodes::default());
        let truth = evaluate(&scene, &plan, &Views::hemisphere(), &dirs, &reference());
        for (how, c) in [("node by node", &by_node), ("together", &together)] {
            let mut worst = [0.0f64; BANDS];
            for (t, &i) in truth.iter().zip(&pixels) {
                let g = &c.bands[i];
                assert!(c.image.in_sky[i]);
                for ((w, t), g) in worst.iter_mut().zip(t.0).zip(g.0) {
                    *w = w.max((g / t - 1.0).abs());
                }
            }
            for (band, e) in ALL_BANDS.iter().zip(worst) {
                assert!(
                    e <= node_tolerance(tolerance),
                    "{how}, band {}: {:.3} % over {} pixels",
                    band.name(),
                    100.0 * e,
                    dirs.len()
                );
            }
            eprintln!(
                "fast colour render ({how}) vs reference, worst per band: {:?}",
                worst.map(|e| format!("{:.3}%", 100.0 * e))
            );
        }
    }
}

/// The scenes and directions where evaluating the nodes together is hardest to get right: the
/// default scene and a far city in haze (towards the cities, down to 0.05° above the horizon),
/// an observer inside a town, and clear air without aerosols (K = 0).
fn together_cases() -> Vec<(&'static str, Scene, Vec<Direction>)> {
    let toward = |scene: &Scene, city: usize, zenith_deg: f64| Direction {
        zenith_rad: zenith_deg.to_radians(),
        azimuth_rad: scene.bearing(&scene.cities[city]).azimuth_rad,
    };
    let hard = |scene: &Scene| {
        let mut dirs = vec![
            Direction::from_degrees(0.0, 0.0),
            Direction::from_degrees(60.0, 90.0),
            Direction::from_degrees(88.0, 200.0),
            Direction::from_degrees(89.9, 135.0),
        ];
        for z in [80.0, 89.0, 89.7, 89.95] {
            dirs.push(toward(scene, 0, z));
        }
        dirs
    };
    let far = colour::node_test_scenes()[1].1.clone();
    // The observer 200 m from the centre of a town of 20,000 (a point: a disk's plan and
    // reference from inside it take minutes; the walk of a disk is per node anyway).
    let inside = Scene {
        cities: vec![skyglow_core::City::point("town", 0.1, 0.17, 20_000.0)],
        ..Scene::default()
    };
    let mut clear = Scene::default();
    clear.atmosphere.k = 0.0;
    [
        ("default", Scene::default()),
        ("far-150km-K2", far),
        ("inside-a-town", inside),
        ("K0", clear),
    ]
    .into_iter()
    .map(|(name, scene)| {
        let dirs = hard(&scene);
        (name, scene, dirs)
    })
    .collect()
}

/// The node skies of `scene`'s first lamp group, at the fast method's node tolerance, prepared
/// under one plan (the union of theirs), as a CPU colour render prepares them.
fn node_skies(scene: &Scene) -> (Vec<Sky>, skyglow_model::methods::FastParams) {
    let plan = ColourPlan::new(scene, Nodes::default());
    let fast = colour::node_method(
        &Method::from_name("fast").expect("fast"),
        scene.render.tolerance,
    );
    let Method::Fast(params) = fast.clone() else {
        unreachable!("the node method of fast is fast")
    };
    let scenes: Vec<Scene> = plan
        .node_scenes(scene)
        .into_iter()
        .take(plan.nodes.wavelengths_nm.len())
        .map(|mut s| {
            s.render.tolerance = params.tolerance;
            s
        })
        .collect();
    let plans: Vec<RenderPlan> = scenes
        .iter()
        .map(|s| RenderPlan::for_method(s, &Views::hemisphere(), &fast))
        .collect();
    let union = RenderPlan::union(&plans).expect("plans");
    let skies = scenes.iter().map(|s| Sky::prepare(s, &union)).collect();
    (skies, params)
}

/// One walk along the line of sight for all nodes gives each node what its own sky's direct rule
/// gives, on the hard directions: to rounding, or (where the shared walk follows the tail further,
/// until every node's tail is negligible) within the tail's share of the tolerance.
#[test]
fn the_nodes_walked_together_equal_each_node_walked_alone() {
    for (name, scene, dirs) in together_cases() {
        let (skies, params) = node_skies(&scene);
        let fast = Method::Fast(params);
        let tail = params.rule().tail_fraction;
        let (mut same, mut all, mut worst) = (0, 0, 0.0f64);
        for i in (0..skies[0].cities.len()).filter(|&i| skies[0].simulated[i]) {
            let lanes: Vec<_> = skies
                .iter()
                .map(|s| s.cities[i].optics.coefficients)
                .collect();
            for &dir in &dirs {
                let mut together = vec![0.0; lanes.len()];
                skies[0].cities[i].integral_lanes(dir, &fast, &lanes, &mut together);
                for (sky, t) in skies.iter().zip(&together) {
                    let alone = sky.cities[i].integral(dir, &fast).value;
                    let rel = (t - alone).abs() / alone.abs().max(1e-300);
                    assert!(
                        rel <= tail || (t - alone).abs() <= 1e-300,
                        "{name}, {:.1} nm, {dir:?}: together {t:e}, alone {alone:e}",
                        sky.cities[i].optics.coefficients.molecular_per_km
                    );
                    same += usize::from(*t == alone);
                    all += 1;
                    worst = worst.max(rel);
                }
            }
        }
        eprintln!("{name}: {same} of {all} node values equal to the bit, worst {worst:.1e}");
        assert!(
            2 * same > all,
            "{name}: most values are the same walk, to the bit"
        );
    }
}

/// The nodes tabulated together (one grid, refined until every node's check passes) keep each
/// node's tolerance against the reference method on the hard directions, as each node's own
/// tables do.
#[test]
fn the_nodes_tabulated_together_keep_the_tolerance_at_every_node() {
    use skyglow_core::products::colour_tables::ColourFastSky;
    let reference = reference();
    for (name, scene, dirs) in together_cases() {
        let (skies, params) = node_skies(&scene);
        let together = ColourFastSky::build(&skies, &params, true);
        let mut worst = 0.0f64;
        for &dir in &dirs {
            let mut got = vec![0.0; skies.len()];
            together.luminance(dir, &mut got);
            for (sky, g) in skies.iter().zip(&got) {
                let truth = sky.eval(dir, &reference).luminance_cd_m2;
                assert!(g.is_finite() && *g >= 0.0);
                let rel = if truth > 0.0 {
                    (g / truth - 1.0).abs()
                } else {
                    *g
                };
                assert!(
                    rel <= together.tolerance(),
                    "{name}, {dir:?}: {g:e} against the reference's {truth:e} ({:.3} %)",
                    100.0 * rel
                );
                worst = worst.max(rel);
            }
        }
        eprintln!(
            "{name}: nodes tabulated together, worst {:.3} % at tolerance {:.2} %",
            100.0 * worst,
            100.0 * together.tolerance()
        );
    }
}
