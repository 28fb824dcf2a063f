//! The natural night sky (airglow, zodiacal light, faint stars) that artificial light is compared
//! with: a zenith value brightened towards the horizon by Krisciunas & Schaefer's dark-sky law.
//! It is added to an output only where a scene's `[natural] enabled = true` asks for it.

use crate::render::camera::Camera;
use crate::scene::Scene;
use crate::sky::Direction;
use serde::Serialize;
use skyglow_model::units::mag_arcsec2_to_cd_m2;

/// The airmass of a thin emitting layer seen at zenith angle `zenith_rad`, Krisciunas & Schaefer
/// 1991 (PASP 103:1033) eq. 3: X = (1 − 0.96 sin² Z)^(−1/2). It stays finite (5) at the horizon,
/// because airglow comes from a shell about 100 km up, not from a plane.
pub(crate) fn ks_airmass(zenith_rad: f64) -> f64 {
    let s = zenith_rad.sin();
    (1.0 - 0.96 * s * s).max(0.04).sqrt().recip()
}

/// The natural sky as a function of direction, in cd/m².
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NaturalSky {
    /// Zenith luminance, cd/m².
    pub zenith_cd_m2: f64,
    /// V extinction coefficient at the observer, mag per airmass.
    pub extinction_mag_per_airmass: f64,
}

impl NaturalSky {
    /// The natural sky of `scene`: its `[natural]` zenith magnitude, and the V extinction of its
    /// own atmosphere above the observer (`Atmosphere::vertical_extinction_mag`, 0.33 mag at sea
    /// level for K = 1), so that the brightening towards the horizon uses the same air as the
    /// artificial light. Used by reports whether or not the scene adds it to renders.
    pub fn for_scene(scene: &Scene) -> NaturalSky {
        NaturalSky {
            zenith_cd_m2: mag_arcsec2_to_cd_m2(scene.natural.zenith_mag_arcsec2),
            extinction_mag_per_airmass: scene
                .atmosphere
                .vertical_extinction_mag(scene.observer.altitude_km),
        }
    }

    /// Luminance (cd/m²) in `dir`: Krisciunas & Schaefer 1991 eq. 2's dark-sky term,
    /// B(Z) = B_zen · X · 10^(−0.4 k (X − 1)): a layer seen through X times its vertical path,
    /// less the extra extinction of the longer path below it. 0 below the horizon.
    pub fn luminance_cd_m2(&self, dir: Direction) -> f64 {
        if !dir.is_above_horizon() {
            return 0.0;
        }
        let x = ks_airmass(dir.zenith_rad.max(0.0));
        self.zenith_cd_m2 * x * 10f64.powf(-0.4 * self.extinction_mag_per_airmass * (x - 1.0))
    }

    /// The natural sky through `camera` at width × height, as the render's pixels (0 off the sky).
    pub fn image(&self, camera: &Camera, width: usize, height: usize) -> Vec<f32> {
        let mut out = vec![0f32; width * height];
        for y in 0..height {
            for x in 0..width {
                if let Some(dir) = camera.direction(x, y, width, height)
                    && dir.is_above_horizon()
                {
                    out[y * width + x] = self.luminance_cd_m2(dir) as f32;
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::natural::{NaturalSettings, WORLD_ATLAS_174_UCD_M2_AS_MAG};
    use skyglow_model::units::cd_m2_to_mag_arcsec2;

    #[test]
    fn natural_zenith_reads_back_the_configured_magnitude() {
        let mut scene = Scene::default();
        for mag in [22.0, 21.6, 20.5] {
            scene.natural.zenith_mag_arcsec2 = mag;
            let l =
                NaturalSky::for_scene(&scene).luminance_cd_m2(Direction::from_degrees(0.0, 0.0));
            let back = cd_m2_to_mag_arcsec2(l).unwrap_or(f64::NAN);
            assert!((back - mag).abs() < 1e-12, "{mag} -> {back}");
        }
    }

    #[test]
    fn world_atlas_zenith_is_172_microcandela_with_garstangs_conversion() {
        let l = NaturalSky::for_scene(&Scene::default()).zenith_cd_m2;
        // 171.9 μcd/m² (docs/model.md section 10's table), within 1.2 % of the Atlas's quoted 174.
        assert!((l * 1e6 - 171.9).abs() < 0.1, "{l}");
        assert!((l * 1e6 / 174.0 - 1.0).abs() < 0.015);
        let atlas = mag_arcsec2_to_cd_m2(WORLD_ATLAS_174_UCD_M2_AS_MAG);
        assert!((atlas * 1e6 / 174.0 - 1.0).abs() < 1e-4, "{atlas}");
    }

    #[test]
    fn natural_sky_brightens_towards_the_horizon_by_the_ks_law() {
        let sky = NaturalSky::for_scene(&Scene::default());
        let k = sky.extinction_mag_per_airmass;
        assert!((k - 0.33).abs() < 0.02, "K = 1 sea-level extinction {k}");
        let horizon = sky.luminance_cd_m2(Direction::from_degrees(90.0, 0.0)) / sky.zenith_cd_m2;
        // X = 5 at the horizon: 5 · 10^(−0.4 k · 4).
        assert!((horizon - 5.0 * 10f64.powf(-1.6 * k)).abs() < 1e-12);
        let mut last = 0.0;
        for z in [0.0, 30.0, 60.0, 80.0] {
            let l = sky.luminance_cd_m2(Direction::from_degrees(z, 10.0));
            assert!(l > last);
            last = l;
        }
        assert_eq!(sky.luminance_cd_m2(Direction::from_degrees(95.0, 0.0)), 0.0);
    }

    #[test]
    fn the_natural_table_reads_checks_and_round_trips() {
        let text = "[natural]\nenabled = true\nzenith_mag_arcsec2 = 21.6\n";
        let scene = Scene::from_toml_str(text, "t.toml").expect("valid");
        assert!(scene.natural.enabled);
        assert_eq!(scene.natural.zenith_mag_arcsec2, 21.6);
        let back = Scene::from_toml_str(&scene.to_toml(), "back").expect("round trip");
        assert_eq!(back, scene);
        assert_eq!(
            Scene::from_toml_str("", "empty").map(|s| s.natural),
            Ok(NaturalSettings::default())
        );
        let bad = "[natural]\nenabled = 1\nzenith_mag_arcsec2 = 40\ncolour = 2\n";
        let message = Scene::from_toml_str(bad, "bad.toml")
            .err()
            .map(|e| e.to_string())
            .unwrap_or_default();
        for key in [
            "natural.enabled",
            "natural.zenith_mag_arcsec2",
            "natural.colour",
        ] {
            assert!(message.contains(key), "{message}");
        }
    }
}
