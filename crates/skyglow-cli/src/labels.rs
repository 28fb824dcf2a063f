//! `render --label-cities N`: the names of the N brightest cities drawn on the PNG where their
//! domes stand, at each city's azimuth just above the horizon.

use skyglow_core::scene::CityOutput;
use skyglow_core::{Camera, Direction, Scene};
use skyglow_output::Label;

/// Walker's law (Walker 1977, PASP 89:405): a city's zenith glow at distance d goes as P d^-2.5;
/// the labels go to the cities brightest by it (the model's own dome would cost a render per city).
pub const WALKER_EXPONENT: f64 = 2.5;

/// The zenith angle a label points at: 1° above the horizon, where a city's dome is brightest.
pub const LABEL_ZENITH_DEG: f64 = 89.0;

/// A city's light, lumens: its population times its lumens per person, or its upward flux.
fn lumens(scene: &Scene, output: &CityOutput, lumens_per_person: Option<f64>) -> f64 {
    match *output {
        CityOutput::Population { population } => {
            population * lumens_per_person.unwrap_or(scene.emission.lumens_per_person)
        }
        CityOutput::UpwardFlux { upward_flux_lm } => upward_flux_lm,
    }
}

/// The labels of the `count` cities of `scene` brightest by Walker's law, brightest first, each
/// pointing at its azimuth [`LABEL_ZENITH_DEG`] from the zenith in a `width` × `height` image of
/// `camera` (cities out of a perspective camera's view are left out).
pub fn city_labels(
    scene: &Scene,
    camera: &Camera,
    width: usize,
    height: usize,
    count: usize,
) -> Vec<Label> {
    let mut ranked: Vec<(f64, Label)> = scene
        .cities
        .iter()
        .filter_map(|c| {
            let b = scene.bearing(c);
            let dir = Direction {
                zenith_rad: LABEL_ZENITH_DEG.to_radians(),
                azimuth_rad: b.azimuth_rad,
            };
            let [x, y] = camera.position(dir, width, height)?;
            let inside = (0.0..=width as f64).contains(&x) && (0.0..=height as f64).contains(&y);
            let walker = lumens(scene, &c.output, c.lumens_per_person)
                * b.distance_km.max(0.1).powf(-WALKER_EXPONENT);
            inside.then(|| {
                (
                    walker,
                    Label {
                        text: c.name.clone(),
                        x,
                        y,
                    },
                )
            })
        })
        .collect();
    ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
    ranked.into_iter().take(count).map(|(_, l)| l).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyglow_model::geo::{GeoPoint, initial_bearing_rad};

    #[test]
    fn each_label_points_at_its_citys_bearing_and_the_brightest_come_first() {
        let text = "[observer]\nlatitude_deg = 31.96\nlongitude_deg = -111.6\naltitude_km = 2.1\n\n\
            [[city]]\nname = \"Tucson\"\nlatitude_deg = 32.22\nlongitude_deg = -110.93\npopulation = 531641\n\n\
            [[city]]\nname = \"Phoenix\"\nlatitude_deg = 33.45\nlongitude_deg = -112.07\npopulation = 1563025\n\n\
            [[city]]\nname = \"Sells\"\nlatitude_deg = 31.91\nlongitude_deg = -111.88\npopulation = 2495\n";
        let scene = Scene::from_toml_str(text, "kp").expect("valid");
        let (w, h) = (720, 120);
        let camera = Camera::Panorama {
            top_zenith_deg: 0.0,
        };
        let labels = city_labels(&scene, &camera, w, h, 2);
        let names: Vec<&str> = labels.iter().map(|l| l.text.as_str()).collect();
        // Tucson: a third of Phoenix's people at 70 km against 171 km: 3.2 times brighter.
        assert_eq!(names, ["Tucson", "Phoenix"]);
        let site = GeoPoint::new(31.96, -111.6);
        for (label, at) in labels.iter().zip([(32.22, -110.93), (33.45, -112.07)]) {
            let bearing = initial_bearing_rad(site, GeoPoint::new(at.0, at.1))
                .to_degrees()
                .rem_euclid(360.0);
            let x_expected = bearing / 360.0 * w as f64;
            assert!(
                (label.x - x_expected).abs() < 0.5,
                "{}: x {} against the bearing's {x_expected} ({bearing}°)",
                label.text,
                label.x
            );
            assert!((label.y - h as f64 * 89.0 / 90.0).abs() < 1e-6);
        }
        assert_eq!(city_labels(&scene, &camera, w, h, 0), Vec::new());
    }
}
