//! Scene files: the documented example's TOML reads back exactly, and each kind of invalid input is reported
//! with the file, the line and the key, every problem at once, never clamped.

use skyglow_core::scene::{City, CityOutput, CityPosition, EffectSetting, Scene};
use skyglow_core::{AerosolPhase, KReference, SceneError};
use skyglow_model::spectrum::Lamp;

const DESIGN_EXAMPLE: &str = r#"
[observer]
altitude_km = 0.0          # above sea level

[atmosphere]
k = 1.0                    # Garstang's clarity parameter K (0 = no aerosols)

[emission]                 # defaults for every city; a city may override each
lumens_per_person = 1000.0
f = 0.10                   # fraction of the light emitted above the horizontal
g = 0.15                   # ground reflectance

[effects]                  # each "auto" (the default), true or false
double_scattering = "auto"
earth_curvature   = "auto"
extended_cities   = "auto"

[render]
tolerance = 0.01           # target relative error that the render plan keeps to

[[city]]
name = "A"
east_km = 10.0             # or latitude_deg / longitude_deg
north_km = 10.0
altitude_km = 0.0
population = 5000
radius_km = 0.0            # 0 = point source
"#;

fn problems(text: &str) -> Vec<skyglow_core::Problem> {
    match Scene::from_toml_str(text, "scene.toml") {
        Ok(s) => panic!("expected an error, got {s:?}"),
        Err(e) => {
            println!("{e}");
            e.problems()
        }
    }
}

fn one_problem(text: &str, key: &str, line: usize, word: &str) {
    let p = problems(text);
    assert!(
        p.iter().any(|p| p.key.contains(key)
            && p.line == Some(line)
            && p.message.contains(word)
            && p.file == "scene.toml"),
        "no problem about `{key}` on line {line} mentioning `{word}`: {p:?}"
    );
}

#[test]
fn the_design_example_reads_as_documented() {
    let s = Scene::from_toml_str(DESIGN_EXAMPLE, "scene-format example")
        .expect("the documented example is valid");
    assert_eq!(s.cities.len(), 1);
    let c = &s.cities[0];
    assert_eq!(c.name, "A");
    assert_eq!(
        c.position,
        CityPosition::Local {
            east_km: 10.0,
            north_km: 10.0
        }
    );
    assert_eq!(c.output, CityOutput::Population { population: 5000.0 });
    assert_eq!(s.effects.double_scattering, EffectSetting::Auto);
    assert_eq!(s.atmosphere.k, 1.0);
    assert_eq!(s.render.tolerance, 0.01);
}

#[test]
fn a_scene_written_out_reads_back_equal() {
    let mut s = Scene::default();
    s.observer.latitude_deg = Some(45.5);
    s.observer.longitude_deg = Some(-73.25);
    s.atmosphere.aerosol_phase = AerosolPhase::Garstang1991;
    s.atmosphere.k_reference = KReference::City;
    s.atmosphere.k = 0.35;
    s.effects.earth_curvature = EffectSetting::Off;
    s.effects.double_scattering = EffectSetting::On;
    s.cities.push(City {
        name: "Geo \"quoted\" ville".into(),
        position: CityPosition::Geographic {
            latitude_deg: 45.9,
            longitude_deg: -73.0,
        },
        altitude_km: 0.3,
        output: CityOutput::UpwardFlux {
            upward_flux_lm: 2.5e8,
        },
        radius_km: 4.0,
        lumens_per_person: None,
        f: Some(0.2),
        g: None,
        lamp: Lamp::builtin("led-4000k"),
    });
    s.cities[0].lumens_per_person = Some(750.0);
    s.emission.lamp = Lamp::builtin("lps").expect("built in");
    s.atmosphere.angstrom_exponent = 0.8;
    let text = s.to_toml();
    let back = Scene::from_toml_str(&text, "roundtrip").expect("valid");
    assert_eq!(back, s, "{text}");
    assert!(s.validate().is_ok());
}

#[test]
fn a_syntax_error_names_its_line() {
    one_problem(
        "[observer]\naltitude_km = 0.0\n\n[atmosphere\nk = 1\n",
        "",
        4,
        "syntax",
    );
}

#[test]
fn an_unknown_key_is_rejected_with_its_line() {
    one_problem(
        "[atmosphere]\nk = 1.0\nclarity = 2\n",
        "atmosphere.clarity",
        3,
        "unknown key",
    );
    one_problem(
        "[observer]\naltitude_km = 0\n[weather]\nrain = true\n",
        "weather",
        3,
        "unknown key",
    );
    one_problem(
        "[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 2\npopulation = 10\npopulaton = 5\n",
        "city[0].populaton",
        6,
        "unknown key",
    );
}

#[test]
fn a_value_of_the_wrong_type_is_rejected() {
    one_problem("[atmosphere]\nk = \"clear\"\n", "atmosphere.k", 2, "number");
    one_problem(
        "[effects]\ndouble_scattering = \"yes\"\n",
        "effects.double_scattering",
        2,
        "auto",
    );
    one_problem(
        "[[city]]\nname = 3\neast_km = 1\nnorth_km = 2\npopulation = 10\n",
        "city[0].name",
        2,
        "string",
    );
    one_problem("observer = 3\n", "observer", 1, "table");
}

#[test]
fn nan_and_infinity_are_rejected() {
    one_problem("[atmosphere]\nk = nan\n", "atmosphere.k", 2, "finite");
    one_problem(
        "[[city]]\nname = \"A\"\neast_km = inf\nnorth_km = 2\npopulation = 10\n",
        "city[0].east_km",
        3,
        "finite",
    );
}

#[test]
fn negative_population_or_radius_is_rejected_not_clamped() {
    one_problem(
        "[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 2\npopulation = -10\n",
        "city[0].population",
        5,
        "out of range",
    );
    one_problem(
        "[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 2\npopulation = 10\nradius_km = -1\n",
        "city[0].radius_km",
        6,
        "out of range",
    );
}

#[test]
fn k_below_zero_and_f_or_g_outside_0_1_are_rejected() {
    one_problem(
        "[atmosphere]\nk = -0.1\n",
        "atmosphere.k",
        2,
        "out of range",
    );
    one_problem("[emission]\nf = 1.5\n", "emission.f", 2, "out of range");
    one_problem("[emission]\ng = -0.01\n", "emission.g", 2, "out of range");
    one_problem(
        "[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 2\npopulation = 10\ng = 2\n",
        "city[0].g",
        6,
        "out of range",
    );
}

#[test]
fn missing_keys_and_incomplete_positions_are_named() {
    let p = problems("[[city]]\neast_km = 1\nnorth_km = 2\npopulation = 10\n");
    assert!(
        p.iter()
            .any(|p| p.key == "city[0].name" && p.message.contains("missing"))
    );
    let p = problems("[[city]]\nname = \"A\"\neast_km = 1\npopulation = 10\n");
    assert!(p.iter().any(|p| p.message.contains("north_km")));
    let p = problems("[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 1\n");
    assert!(
        p.iter()
            .any(|p| p.key.contains("population") && p.message.contains("missing"))
    );
}

#[test]
fn every_problem_is_reported_at_once() {
    let text = "[atmosphere]\nk = -1\naerosol_phase = \"mie\"\n[emission]\nf = 2\ncolour = 1\n[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 2\npopulation = -5\n";
    let p = problems(text);
    let keys: Vec<&str> = p.iter().map(|p| p.key.as_str()).collect();
    for want in [
        "atmosphere.k",
        "atmosphere.aerosol_phase",
        "emission.f",
        "emission.colour",
        "city[0].population",
    ] {
        assert!(keys.contains(&want), "{want} missing from {keys:?}");
    }
    let rendered = SceneError::Invalid {
        file: "scene.toml".into(),
        problems: p,
    }
    .to_string();
    assert!(
        rendered.contains("scene.toml:2:") && rendered.contains("scene.toml:11:"),
        "{rendered}"
    );
}

#[test]
fn a_point_city_on_top_of_the_observer_is_refused_with_a_way_out() {
    let p =
        problems("[[city]]\nname = \"Here\"\neast_km = 0.001\nnorth_km = 0\npopulation = 1000\n");
    assert!(p.iter().any(|p| p.message.contains("radius_km")), "{p:?}");
    // As a disk it is fine: the observer is inside the city.
    Scene::from_toml_str("[[city]]\nname = \"Here\"\neast_km = 0.001\nnorth_km = 0\npopulation = 1000\nradius_km = 2\n", "ok")
        .expect("an observer inside a disk city is valid");
}

#[test]
fn geographic_cities_need_the_observer_position() {
    let p = problems(
        "[[city]]\nname = \"G\"\nlatitude_deg = 45\nlongitude_deg = 7\npopulation = 1000\n",
    );
    assert!(
        p.iter()
            .any(|p| p.message.contains("observer.latitude_deg")),
        "{p:?}"
    );
    let s = Scene::from_toml_str(
        "[observer]\nlatitude_deg = 45\nlongitude_deg = 7\n[[city]]\nname = \"G\"\nlatitude_deg = 45.1\nlongitude_deg = 7\npopulation = 1000\n",
        "geo",
    )
    .expect("valid");
    let b = s.bearing(&s.cities[0]);
    // 0.1° of latitude due north on a 6371 km sphere.
    assert!((b.distance_km - 11.119).abs() < 0.01, "{}", b.distance_km);
    assert!(b.azimuth_rad.abs() < 1e-9 || (b.azimuth_rad - std::f64::consts::TAU).abs() < 1e-9);
}

#[test]
fn arbitrary_text_never_panics() {
    for text in [
        "",
        "\u{0}",
        "[[city]]",
        "[[city]]\n[[city]]",
        "city = []",
        "city = [1, 2]",
        "[render]\ntolerance = 0",
        "x=1\ny=",
        "[effects]\nearth_curvature = 1",
    ] {
        let _ = Scene::from_toml_str(text, "fuzz");
    }
}

#[test]
fn a_bad_lamp_names_its_line_and_key() {
    one_problem(
        "[emission]\nlamp = \"hps\"\n\n[[city]]\nname = \"A\"\neast_km = 1\nnorth_km = 1\npopulation = 10\nlamp = \"neon\"\n",
        "city[0].lamp",
        9,
        "unknown lamp \"neon\"",
    );
    one_problem("[emission]\nlamp = 4000\n", "emission.lamp", 2, "string");
    one_problem(
        "[emission]\nlamp = \"no-such-file.csv\"\n",
        "emission.lamp",
        2,
        "cannot read lamp spectrum no-such-file.csv",
    );
    one_problem(
        "[atmosphere]\nangstrom_exponent = -1\n",
        "atmosphere.angstrom_exponent",
        2,
        "out of range",
    );
}

#[test]
fn a_lamp_file_is_read_relative_to_the_scene_and_checked_by_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let good = "# my lamp\nwavelength_nm,relative_power\n500,1\n600,1\n";
    std::fs::write(dir.path().join("flat.csv"), good).expect("write");
    std::fs::write(dir.path().join("bad.csv"), "500,1\n450,2\n").expect("write");
    let scene_text = "[emission]\nlamp = \"flat.csv\"\n";
    let s = Scene::from_toml_str_in(scene_text, "scene.toml", Some(dir.path())).expect("valid");
    assert!(s.emission.lamp.name.ends_with("flat.csv"));
    assert!((s.emission.lamp.photopic_lumens() - 1.0).abs() < 1e-12);
    let err = Scene::from_toml_str_in(
        "[emission]\nlamp = \"bad.csv\"\n",
        "scene.toml",
        Some(dir.path()),
    )
    .expect_err("decreasing wavelengths");
    let SceneError::Invalid { problems, .. } = err else {
        panic!("{err:?}")
    };
    let p = &problems[0];
    assert_eq!((p.key.as_str(), p.line), ("emission.lamp", Some(2)));
    assert!(
        p.message.contains("bad.csv:2: wavelengths must increase"),
        "{}",
        p.message
    );
}

#[test]
fn a_problem_in_the_last_of_many_cities_names_its_line() {
    // 20,000 cities (5 lines each) and a misspelt key in the last: its line, found quickly (the
    // lines were once counted from the start for every city).
    let mut text = String::new();
    for i in 0..20_000 {
        text.push_str(&format!(
            "[[city]]\nname = \"t{i}\"\neast_km = {}\nnorth_km = 2\npopulation = 10\n",
            1 + i % 50
        ));
    }
    text.push_str("[[city]]\nname = \"last\"\neast_km = 1\nnorth_km = 2\npopulaton = 10\n");
    one_problem(&text, "city[20000].populaton", 100_005, "unknown key");
}
