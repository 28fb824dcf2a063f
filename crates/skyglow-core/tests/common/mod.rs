//! Helpers shared by the core's integration tests.
#![allow(dead_code)]

use skyglow_core::scene::{City, EffectSetting, Scene};
use skyglow_core::{AerosolPhase, Direction, Method, Sky};

/// One row of docs/model.md section 11.2 (tests/data/model_reference.csv).
#[derive(Debug, Clone)]
pub struct ReferenceRow {
    pub table: String,
    pub geometry: String,
    pub distance_km: f64,
    pub zenith_deg: f64,
    pub beta_deg: f64,
    pub variant: String,
    pub nanolamberts: f64,
}

pub fn reference_rows() -> Vec<ReferenceRow> {
    let text = include_str!("../data/model_reference.csv");
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("table,") && !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            ReferenceRow {
                table: f[0].into(),
                geometry: f[1].into(),
                distance_km: f[2].parse().expect("distance"),
                zenith_deg: f[3].parse().expect("zenith"),
                beta_deg: f[4].parse().expect("beta"),
                variant: f[5].into(),
                nanolamberts: f[6].parse().expect("value"),
            }
        })
        .collect()
}

/// docs/model.md's G86-STD case: one city of 1e9 lm (P = 1e6, L = 1000) due north at `distance_km`,
/// F = 0.10, G = 0.15, K = 1, flat Earth, DS on, Garstang 1986 aerosols.
pub fn standard_scene(distance_km: f64) -> Scene {
    let mut scene = Scene {
        cities: vec![City::point("city", 0.0, distance_km, 1.0e6)],
        ..Scene::default()
    };
    scene.effects.earth_curvature = EffectSetting::Off;
    scene.effects.double_scattering = EffectSetting::On;
    scene.effects.aerosol_scattering = EffectSetting::Auto;
    scene.effects.extended_cities = EffectSetting::On;
    scene.atmosphere.earth_radius_km = 6367.0;
    scene
}

/// The scene of one row of the reference table.
pub fn scene_for(row: &ReferenceRow) -> Scene {
    let mut scene = standard_scene(row.distance_km);
    if row.geometry == "curved" {
        scene.effects.earth_curvature = EffectSetting::On;
    }
    match row.variant.as_str() {
        "standard" | "point" => {}
        "no_double_scattering" => scene.effects.double_scattering = EffectSetting::Off,
        "K=0.5" => scene.atmosphere.k = 0.5,
        "K=2" => scene.atmosphere.k = 2.0,
        "garstang1991" => scene.atmosphere.aerosol_phase = AerosolPhase::Garstang1991,
        v if v.starts_with("disk_radius_") => {
            let r: f64 = v
                .trim_start_matches("disk_radius_")
                .split("km")
                .next()
                .and_then(|s| s.parse().ok())
                .expect("disk radius in the variant name");
            scene.cities[0].radius_km = r;
        }
        other => panic!("unknown variant {other}"),
    }
    scene
}

/// Luminance in nL of `scene` in direction (z, β) (the city is due north, so azimuth = β).
pub fn nanolamberts(scene: &Scene, zenith_deg: f64, beta_deg: f64, method: &Method) -> f64 {
    // The scene's effects taken literally ("auto" as on), as docs/model.md's tables are computed.
    let sky = Sky::prepare(scene, &skyglow_core::RenderPlan::fixed(scene));
    let e = sky.eval(Direction::from_degrees(zenith_deg, beta_deg), method);
    skyglow_model::units::cd_m2_to_nanolamberts(e.luminance_cd_m2)
}

pub fn reference() -> Method {
    Method::from_name("reference").expect("reference method")
}
