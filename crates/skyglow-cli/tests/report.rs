//! What observers read, end to end: the natural sky in `eval` and `render`, `report`'s JSON
//! contract (the report's documented keys, GUIDE.md), and `dim`'s answer and its refusals.

mod common;

use common::{exr_channels, skyglow, stderr};
use serde_json::Value;

/// The default scene's cities with the natural sky added, written to `dir`.
fn natural_scene(dir: &std::path::Path) -> String {
    let path = dir.join("natural.toml");
    let text = "[natural]\nenabled = true\nzenith_mag_arcsec2 = 21.8\n\n\
                [[city]]\nname = \"A\"\neast_km = 10.0\nnorth_km = 10.0\npopulation = 5000\n";
    std::fs::write(&path, text).expect("scene written");
    path.to_str().expect("utf8").to_string()
}

#[test]
fn eval_json_adds_natural_and_total_when_the_scene_asks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = natural_scene(dir.path());
    let o = skyglow(&["eval", &scene, "--zenith", "0", "--azimuth", "0", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["natural_sky_added"], true);
    let (a, n, t) = (
        v["luminance_cd_m2"].as_f64().unwrap_or(-1.0),
        v["natural_cd_m2"].as_f64().unwrap_or(-1.0),
        v["total_cd_m2"].as_f64().unwrap_or(-1.0),
    );
    assert!(a > 0.0 && n > 0.0);
    assert!((t - (a + n)).abs() <= 1e-15 * t);
    // The natural zenith is the configured magnitude.
    let nat_mag = skyglow_model::units::cd_m2_to_mag_arcsec2(n).unwrap_or(0.0);
    assert!((nat_mag - 21.8).abs() < 1e-9, "{nat_mag}");
    assert!((v["ratio_to_natural"].as_f64().unwrap_or(0.0) - a / n).abs() < 1e-12);
    // Without [natural], no natural fields: today's JSON.
    let o = skyglow(&["eval", "--zenith", "0", "--azimuth", "0", "--json"]);
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    assert_eq!(v["natural_sky_added"], false);
    assert!(v.get("natural_cd_m2").is_none());
}

#[test]
fn render_writes_natural_and_total_channels_when_the_scene_asks() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scene = natural_scene(dir.path());
    let exr_path = dir.path().join("sky.exr");
    let o = skyglow(&[
        "render",
        &scene,
        "-o",
        exr_path.to_str().expect("utf8"),
        "--size",
        "24x24",
        "--backend",
        "cpu",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let channels = exr_channels(&exr_path);
    let channel = |name: &str| -> Vec<f32> { channels.get(name).cloned().unwrap_or_default() };
    let (y, n, t) = (channel("Y"), channel("natural.Y"), channel("total.Y"));
    assert_eq!((y.len(), n.len(), t.len()), (576, 576, 576));
    let centre = 12 * 24 + 12;
    assert!(n[centre] > 1.0e-4 && (t[centre] - y[centre] - n[centre]).abs() < 1e-9);
}

#[test]
fn report_json_has_every_indicator_with_its_unit() {
    let o = skyglow(&["report", "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let mut keys = vec![
        "horizontal_illuminance_lux".to_string(),
        "horizontal_illuminance_ratio_to_natural".to_string(),
        "horizontal_illuminance_quadrature_error_lux".to_string(),
        "max_vertical_illuminance_lux".to_string(),
        "max_vertical_illuminance_ratio_to_natural".to_string(),
        "sqm_zenith_mag_arcsec2".to_string(),
        "nelm_mag".to_string(),
        "sky_fraction_above_10_percent".to_string(),
        "sky_fraction_above_100_percent".to_string(),
    ];
    for stem in ["zenith", "zenith_60", "all_sky_mean", "horizon_10deg_mean"] {
        for suffix in [
            "cd_m2",
            "mag_arcsec2",
            "ratio_to_natural",
            "quadrature_error_cd_m2",
        ] {
            keys.push(format!("{stem}_{suffix}"));
        }
    }
    for key in &keys {
        assert!(v[key].as_f64().is_some(), "{key} missing or not a number");
    }
    assert!((1..=9).contains(&v["bortle_class"].as_u64().unwrap_or(0)));
    let cities = v["cities"].as_array().expect("cities");
    assert_eq!(cities.len(), 3);
    let sum: f64 = cities
        .iter()
        .map(|c| c["all_sky_share"].as_f64().unwrap_or(0.0))
        .sum();
    assert!((sum - 1.0).abs() < 1e-9);
    // The quadrature error is stated and small against the value.
    let e = v["all_sky_mean_quadrature_error_cd_m2"]
        .as_f64()
        .unwrap_or(1.0);
    assert!(e < 0.01 * v["all_sky_mean_cd_m2"].as_f64().unwrap_or(0.0));
}

#[test]
fn dim_says_so_when_no_dimming_meets_the_target() {
    let o = skyglow(&["dim", "--target", "sqm_mag>=22.5"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stdout).contains("no solution"));
    let o = skyglow(&["dim", "--target", "zenith_ratio<=0.1", "--only", "Nowhere"]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("Nowhere"), "{}", stderr(&o));
}
