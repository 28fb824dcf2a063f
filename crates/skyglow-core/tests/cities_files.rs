//! City lists from files (`[cities] file`), the built-in dataset and the built-in sites: formats,
//! the radius law, and every bad input an error that names the file, the line and the column.

use skyglow_core::scene::{CityOutput, CityPosition};
use skyglow_core::world::cities_file::{RadiusLaw, read_csv, read_geojson};
use skyglow_core::world::sites::{SITES, find_site, parse_site, site_scene};
use skyglow_core::{Direction, Method, RenderPlan, Scene, SceneError, Sky};
use skyglow_model::geo::GeoPoint;
use std::fmt::Write as _;

fn all(_: GeoPoint) -> bool {
    true
}

fn csv(text: &str) -> Result<Vec<skyglow_core::City>, SceneError> {
    read_csv(text.as_bytes(), "towns.csv", RadiusLaw::default(), &all)
}

fn message(e: &SceneError) -> String {
    e.to_string()
}

#[test]
fn five_thousand_rows_read_with_their_optional_columns() {
    let mut text = String::from(
        "name,latitude_deg,longitude_deg,population,radius_km,altitude_km,lumens_per_person\n",
    );
    for i in 0..5000 {
        let radius = if i % 2 == 0 { "" } else { "1.5" };
        let _ = writeln!(
            text,
            "town {i},{},{},{},{radius},0.3,",
            30.0 + i as f64 * 1e-3,
            -110.0,
            1000 + i
        );
    }
    let cities = csv(&text).expect("a good file");
    assert_eq!(cities.len(), 5000);
    let c = &cities[1];
    assert_eq!(c.name, "town 1");
    assert_eq!(c.radius_km, 1.5);
    assert_eq!(c.altitude_km, 0.3);
    assert_eq!(c.lumens_per_person, None);
    assert!(
        matches!(c.position, CityPosition::Geographic { latitude_deg, .. } if (latitude_deg - 30.001).abs() < 1e-12)
    );
    // No radius_km: the law's disk, R = sqrt(P / (pi rho)).
    let law = RadiusLaw::default();
    assert!(
        (cities[0].radius_km - (1000.0 / (std::f64::consts::PI * law.people_per_km2)).sqrt()).abs()
            < 1e-12
    );
}

#[test]
fn the_radius_law_holds_the_population_at_the_stated_density() {
    let law = RadiusLaw {
        people_per_km2: 1150.0,
    };
    let r = law.radius_km(531_641.0);
    let density = 531_641.0 / (std::f64::consts::PI * r * r);
    assert!((density - 1150.0).abs() < 1e-6);
    assert_eq!(law.radius_km(0.0), 0.0);
    assert_eq!(
        law.radius_km(1e12),
        500.0,
        "capped at the scene's largest disk"
    );
}

#[test]
fn short_aliases_latitude_and_longitude_are_read() {
    let cities = csv("name,latitude,longitude,population\nA,10,20,5000\n").expect("aliases");
    assert_eq!(cities.len(), 1);
}

#[test]
fn a_latitude_outside_90_is_an_error_naming_file_line_and_column() {
    let e = csv("name,latitude_deg,longitude_deg,population\nA,10,20,5000\nB,91,20,5000\n")
        .expect_err("bad input must be refused");
    let m = message(&e);
    assert!(m.contains("towns.csv:3:"), "{m}");
    assert!(m.contains("latitude_deg (column 2)"), "{m}");
    assert!(m.contains("91"), "{m}");
}

#[test]
fn a_longitude_of_360_is_an_error_and_359_9_is_not() {
    assert!(csv("name,latitude_deg,longitude_deg,population\nA,10,359.9,5000\n").is_ok());
    let m = message(
        &csv("name,latitude_deg,longitude_deg,population\nA,10,360,5000\n")
            .expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("towns.csv:2:") && m.contains("longitude_deg (column 3)"),
        "{m}"
    );
    let m = message(
        &csv("name,latitude_deg,longitude_deg,population\nA,10,-180.5,5000\n")
            .expect_err("bad input must be refused"),
    );
    assert!(m.contains("[-180, 360)"), "{m}");
}

#[test]
fn a_missing_column_is_an_error_on_the_header_line() {
    let m = message(
        &csv("name,latitude_deg,longitude_deg\nA,10,20\n").expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("towns.csv:1:")
            && m.contains("`population`")
            && m.contains("missing required column"),
        "{m}"
    );
}

#[test]
fn a_non_numeric_population_is_an_error_naming_line_and_column() {
    let m = message(
        &csv("name,latitude_deg,longitude_deg,population\nA,10,20,lots\n")
            .expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("towns.csv:2:")
            && m.contains("population (column 4)")
            && m.contains("`lots` is not a number"),
        "{m}"
    );
}

#[test]
fn every_bad_row_is_reported_at_once() {
    let text = "name,latitude_deg,longitude_deg,population\nA,95,20,1\nB,10,20,-5\n,10,20,100\nD,10,20\nE,10,20,NaN\n";
    let e = csv(text).expect_err("bad input must be refused");
    let lines: Vec<Option<usize>> = e.problems().iter().map(|p| p.line).collect();
    assert_eq!(
        lines,
        vec![Some(2), Some(3), Some(4), Some(5), Some(6)],
        "{e}"
    );
    let m = message(&e);
    assert!(m.contains("the row has 3 fields"), "{m}");
}

#[test]
fn an_unknown_or_repeated_column_is_an_error() {
    let m = message(
        &csv("name,latitude_deg,longitude_deg,population,radius\nA,10,20,5,1\n")
            .expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("column 5 (radius)") && m.contains("unknown column"),
        "{m}"
    );
    let m = message(
        &csv("name,latitude,latitude_deg,longitude_deg,population\nA,1,1,20,5\n")
            .expect_err("bad input must be refused"),
    );
    assert!(m.contains("a second `latitude_deg` column"), "{m}");
}

#[test]
fn a_flood_of_bad_rows_lists_the_first_hundred_and_counts_the_rest() {
    let mut text = String::from("name,latitude_deg,longitude_deg,population\n");
    for i in 0..1000 {
        let _ = writeln!(text, "t{i},99,0,1");
    }
    let e = csv(&text).expect_err("bad input must be refused");
    assert_eq!(e.problems().len(), 101);
    assert!(message(&e).contains("and 900 more problems"));
}

const GEOJSON: &str = r#"{"type": "FeatureCollection", "features": [
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-110.92648, 32.22174]},
   "properties": {"name": "Tucson", "population": 531641, "altitude_km": 0.759, "kind": "city"}},
  {"type": "Feature", "geometry": {"type": "Point", "coordinates": [-112.07404, 33.44838]},
   "properties": {"name": "Phoenix", "population": 1563025, "radius_km": 20}}
]}"#;

#[test]
fn geojson_points_read_as_longitude_then_latitude() {
    let cities = read_geojson(GEOJSON, "az.geojson", RadiusLaw::default(), &all).expect("good");
    assert_eq!(cities.len(), 2);
    assert!(
        matches!(cities[0].position, CityPosition::Geographic { latitude_deg, longitude_deg }
        if latitude_deg == 32.22174 && longitude_deg == -110.92648)
    );
    assert_eq!(cities[0].altitude_km, 0.759);
    assert_eq!(cities[1].radius_km, 20.0);
    assert!(
        matches!(cities[1].output, CityOutput::Population { population } if population == 1563025.0)
    );
}

#[test]
fn bad_geojson_features_are_errors_naming_the_feature_and_property() {
    let bad = GEOJSON
        .replace("32.22174", "95.0")
        .replace("1563025", "\"many\"");
    let e = read_geojson(&bad, "az.geojson", RadiusLaw::default(), &all)
        .expect_err("bad input must be refused");
    let m = message(&e);
    assert!(m.contains("features[0].geometry.latitude"), "{m}");
    assert!(
        m.contains("features[1].population") && m.contains("must be a number"),
        "{m}"
    );
    let line = GEOJSON.replace(
        "\"Point\", \"coordinates\": [-112.07404, 33.44838]",
        "\"LineString\", \"coordinates\": [[0, 0], [1, 1]]",
    );
    let m = message(
        &read_geojson(&line, "az.geojson", RadiusLaw::default(), &all)
            .expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("features[1].geometry") && m.contains("must be a Point"),
        "{m}"
    );
    let m = message(
        &read_geojson(
            "{\n\"type\": \"FeatureCollection\",\n\"features\": [,]}",
            "az.geojson",
            RadiusLaw::default(),
            &all,
        )
        .expect_err("bad input must be refused"),
    );
    assert!(m.contains("az.geojson:3:"), "{m}");
}

fn write(dir: &std::path::Path, name: &str, text: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("write a test file");
    path
}

#[test]
fn a_scene_reads_a_cities_file_relative_to_itself() {
    let dir = tempfile::tempdir().expect("tempdir");
    std::fs::create_dir(dir.path().join("sub")).expect("mkdir");
    write(
        &dir.path().join("sub"),
        "towns.csv",
        "name,latitude_deg,longitude_deg,population\nTucson,32.22174,-110.92648,531641\nFar,40,-110.9,1000\n",
    );
    let scene_path = write(
        &dir.path().join("sub"),
        "scene.toml",
        "[observer]\nsite = \"Kitt Peak\"\n\n[cities]\nfile = \"towns.csv\"\nradius_km = 300\npeople_per_km2 = 1150\n\n[[city]]\nname = \"ranch\"\neast_km = 3.0\nnorth_km = 0.0\npopulation = 50\n",
    );
    let scene = Scene::load(&scene_path).expect("a good scene");
    assert_eq!(scene.observer.altitude_km, 2.12, "the site's altitude");
    let names: Vec<&str> = scene.cities.iter().map(|c| c.name.as_str()).collect();
    assert_eq!(
        names,
        vec!["ranch", "Tucson"],
        "Far is 900 km away, outside the radius"
    );
    assert!(
        (scene.cities[1].radius_km
            - RadiusLaw {
                people_per_km2: 1150.0
            }
            .radius_km(531641.0))
        .abs()
            < 1e-12
    );
    assert!(scene.validate().is_ok());
}

#[test]
fn an_error_in_a_cities_file_names_that_file_and_nothing_is_read() {
    let dir = tempfile::tempdir().expect("tempdir");
    write(
        dir.path(),
        "towns.csv",
        "name,latitude_deg,longitude_deg,population\nA,10,20,x\n",
    );
    let scene_path = write(
        dir.path(),
        "scene.toml",
        "[observer]\nlatitude_deg = 10.0\nlongitude_deg = 20.0\n\n[cities]\nfile = \"towns.csv\"\n",
    );
    let m = message(&Scene::load(&scene_path).expect_err("bad input must be refused"));
    assert!(
        m.contains("towns.csv:2:") && m.contains("population (column 4)"),
        "{m}"
    );
    let missing = write(
        dir.path(),
        "missing.toml",
        "[observer]\nlatitude_deg = 10.0\nlongitude_deg = 20.0\n\n[cities]\nfile = \"nowhere.csv\"\n",
    );
    let m = message(&Scene::load(&missing).expect_err("bad input must be refused"));
    assert!(m.contains("nowhere.csv"), "{m}");
}

#[test]
fn cities_from_a_file_need_the_observers_position() {
    let m = message(
        &Scene::from_toml_str(
            "[observer]\naltitude_km = 0.0\n\n[cities]\ndataset = \"cities1000\"\n",
            "s.toml",
        )
        .expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("s.toml:4:") && m.contains("observer.site"),
        "{m}"
    );
}

#[test]
fn bad_site_and_cities_tables_are_errors_with_lines() {
    let m = message(
        &Scene::from_toml_str("[observer]\nsite = \"Atlantis\"\n", "s.toml")
            .expect_err("bad input must be refused"),
    );
    assert!(
        m.contains("s.toml:2:") && m.contains("no built-in site"),
        "{m}"
    );
    let m = message(
        &Scene::from_toml_str(
            "[observer]\nsite = \"Kitt Peak\"\nlatitude_deg = 3.0\n",
            "s.toml",
        )
        .expect_err("bad input must be refused"),
    );
    assert!(m.contains("not both"), "{m}");
    let m = message(
        &Scene::from_toml_str(
            "[observer]\nsite = \"Kitt Peak\"\n[cities]\ndataset = \"cities500\"\n",
            "s.toml",
        )
        .expect_err("bad input must be refused"),
    );
    assert!(m.contains("s.toml:4:") && m.contains("cities1000"), "{m}");
    let m = message(
        &Scene::from_toml_str(
            "[observer]\nsite = \"Kitt Peak\"\n[cities]\nradius_km = 50.0\n",
            "s.toml",
        )
        .expect_err("bad input must be refused"),
    );
    assert!(m.contains("give file"), "{m}");
    let m = message(&Scene::from_toml_str("[[city]]\nname = \"x\"\nlatitude_deg = 1.0\nlongitude_deg = 360.0\npopulation = 1\n[observer]\nlatitude_deg = 0.0\nlongitude_deg = 0.0\n", "s.toml").expect_err("bad input must be refused"));
    assert!(m.contains("s.toml:4:") && m.contains("[-180, 360)"), "{m}");
}

#[test]
fn at_least_twelve_observatories_are_built_in_and_found_by_name() {
    assert!(SITES.len() >= 12);
    for name in [
        "Kitt Peak",
        "Mauna Kea",
        "Cerro Tololo",
        "La Silla",
        "Paranal",
        "Roque de los Muchachos",
        "Calar Alto",
        "Mount Graham",
        "Palomar",
        "Siding Spring",
        "McDonald",
        "Mount Wilson",
    ] {
        assert!(find_site(name).is_some(), "{name}");
    }
    assert_eq!(find_site("kitt-peak").map(|s| s.name), Some("Kitt Peak"));
    assert_eq!(find_site("KPNO").map(|s| s.name), Some("Kitt Peak"));
    for s in SITES {
        assert!(
            (-90.0..=90.0).contains(&s.latitude_deg) && (-180.0..180.0).contains(&s.longitude_deg),
            "{}",
            s.name
        );
        assert!((0.0..5.0).contains(&s.altitude_km), "{}", s.name);
        assert!(!s.source.is_empty());
    }
}

#[test]
fn a_site_is_a_name_or_lat_lon_with_an_optional_altitude() {
    let p = parse_site("31.9633, -111.6, 2.12").expect("a position");
    assert_eq!(
        (p.latitude_deg, p.longitude_deg, p.altitude_km),
        (31.9633, -111.6, 2.12)
    );
    assert_eq!(
        parse_site("-30.2,-70.8").expect("a position").altitude_km,
        0.0
    );
    assert_eq!(parse_site("kitt peak").expect("a name").name, "Kitt Peak");
    for bad in ["91,0", "0,360", "0,0,40", "Atlantis", "1,2,3,4", "1,x"] {
        assert!(parse_site(bad).is_err(), "{bad}");
    }
}

#[test]
fn kitt_peak_sees_tucson_and_phoenix_from_the_dataset() {
    let site = parse_site("Kitt Peak").expect("built in");
    let s = site_scene(&site, 300.0, RadiusLaw::default(), &Scene::default()).expect("the dataset");
    let names: Vec<&str> = s.scene.cities.iter().map(|c| c.name.as_str()).collect();
    assert!(
        names.contains(&"Tucson") && names.contains(&"Phoenix"),
        "{names:?}"
    );
    assert!(s.scene.cities.len() > 50, "{}", s.scene.cities.len());
    for c in &s.scene.cities {
        assert!(s.scene.bearing(c).distance_km <= 300.0);
    }
    let tucson = s
        .scene
        .cities
        .iter()
        .find(|c| c.name == "Tucson")
        .expect("Tucson");
    assert_eq!(tucson.altitude_km, 0.759, "GeoNames' elevation");
    assert!(s.scene.validate().is_ok());
    assert!(s.describe(&site).contains("Tucson"));
}

#[test]
fn a_site_with_no_city_within_the_radius_is_a_dark_sky_not_an_error() {
    let site = parse_site("-45,-130").expect("the Pacific");
    let s = site_scene(&site, 300.0, RadiusLaw::default(), &Scene::default()).expect("no error");
    assert!(s.scene.cities.is_empty());
    assert!(s.describe(&site).contains("no city"));
    let plan = RenderPlan::for_scene(&s.scene);
    let sky = Sky::prepare(&s.scene, &plan);
    let method = Method::from_name("fast").expect("fast");
    for z in [0.0, 60.0, 89.0] {
        let e = sky.eval(Direction::from_degrees(z, 10.0), &method);
        assert_eq!(e.luminance_cd_m2, 0.0);
    }
}
