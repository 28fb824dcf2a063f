//! The scenes the GPU is tested and timed on: the core's default scene, and a hard one.

use skyglow_core::scene::City;
use skyglow_core::{Camera, Method, Scene};
use skyglow_model::methods::{DiskRule, FastParams, PaperParams, UniformParams};

/// The hard scene: cities low over the horizon (one 150 km away, beyond 100 km; one 40 km away),
/// one point city 1.5 km from the observer (within 2 km), and the observer inside a 3 km disk
/// city, 1 km from its centre. Standard atmosphere, every effect on (curved Earth, double
/// scattering, aerosols, disks).
pub fn hard_scene() -> Scene {
    Scene {
        cities: vec![
            City::point("far", 120.0, 90.0, 2.0e6),
            City::point("horizon", -38.0, 12.0, 3.0e5),
            City::point("near", 0.9, -1.2, 2.0e4),
            City::point("home", 1.0, 0.0, 5.0e4).with_radius(3.0),
        ],
        ..Scene::default()
    }
}

/// The hard scene seen from a hill 2 km above the cities, on a flat Earth without double
/// scattering, with Garstang's 1991 aerosols at K = 3: the other branch of every switch.
pub fn hard_flat_scene() -> Scene {
    let mut scene = hard_scene();
    scene.observer.altitude_km = 2.0;
    scene.atmosphere.k = 3.0;
    scene.atmosphere.aerosol_phase = skyglow_core::AerosolPhase::Garstang1991;
    scene.effects.earth_curvature = skyglow_core::EffectSetting::Off;
    scene.effects.double_scattering = skyglow_core::EffectSetting::Off;
    scene
}

/// The camera that looks at the horizon, where the hard cases are: a panorama from 45° zenith
/// angle down to the horizon.
pub fn horizon_camera() -> Camera {
    Camera::Panorama {
        top_zenith_deg: 45.0,
    }
}

/// The method called `name` with a coarse disk rule (4 × 3 nodes per piece; the fast method at
/// tolerance 0.05, whose rule is 16 × 6) and, for `paper`, at most 256 initial intervals per line: the hard
/// scenes' disk city (elements a few hundred metres from the observer, each with thousands of
/// D/4 intervals out to the horizon) would otherwise cost the CPU reference minutes per image,
/// and lavapipe more loop iterations per invocation than it allows. Both backends get the same
/// settings, so parity is unaffected.
pub fn hard_method(name: &str) -> Option<Method> {
    let disk = DiskRule {
        azimuth_nodes: 4,
        radial_nodes: 3,
    };
    match Method::from_name(name)? {
        Method::Paper(p) => Some(Method::Paper(PaperParams {
            disk,
            max_initial_intervals: 256,
            ..p
        })),
        Method::Uniform(p) => Some(Method::Uniform(UniformParams { disk, ..p })),
        Method::Fast(_) => Some(Method::Fast(FastParams { tolerance: 0.05 })),
        other => Some(other),
    }
}
