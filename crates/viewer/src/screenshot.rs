//! The viewer's own screenshot (`--screenshot`), for CI and the README: wait for the
//! full-resolution frame, capture the window through egui, save it with a JSON sidecar that says
//! where the sky view is and where two directions are in it (toward the brightest city and away
//! from it), then, with `--exit-after-render`, close.

use crate::worker::FrameReport;
use serde::{Deserialize, Serialize};
use skyglow_core::Scene;
use skyglow_core::render::output::write_atomically;
use skyglow_core::sky::Direction;
use skyglow_model::units::cd_m2_to_mag_arcsec2;
use skyglow_output::write_png_rgb;
use std::path::{Path, PathBuf};

/// Zenith angle of the two directions the sidecar locates: well inside the all-sky disk, low
/// enough that the glow of a city on the horizon dominates.
pub const PROBE_ZENITH_DEG: f64 = 70.0;

/// A direction located in the screenshot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SidecarPoint {
    /// Zenith angle, degrees.
    pub zenith_deg: f64,
    /// Azimuth, degrees clockwise from north.
    pub azimuth_deg: f64,
    /// Screenshot column, pixels from the left.
    pub x: f64,
    /// Screenshot row, pixels from the top.
    pub y: f64,
    /// Luminance the rendered image holds there, cd/m².
    pub luminance_cd_m2: f64,
    /// The same in V mag/arcsec² (absent for zero luminance).
    pub mag_arcsec2: Option<f64>,
}

/// What the sidecar JSON says about a screenshot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Sidecar {
    /// The screenshot file.
    pub screenshot: String,
    /// Screenshot size, pixels.
    pub image_size: [usize; 2],
    /// Pixels per egui point.
    pub pixels_per_point: f32,
    /// The sky view in the screenshot: x, y, width, height, pixels.
    pub sky_rect: [f64; 4],
    /// The camera.
    pub camera: String,
    /// The display mode.
    pub display: String,
    /// The method with its settings.
    pub method: String,
    /// The render backend.
    pub backend: String,
    /// The window's renderer (wgpu or glow).
    pub renderer: String,
    /// The scene.
    pub scene: String,
    /// The rendered frame, pixels.
    pub frame_size: [usize; 2],
    /// Time of the full-resolution level, ms.
    pub render_ms: f64,
    /// Time from the request to the full-resolution frame, ms (all levels).
    pub since_request_ms: f64,
    /// The city whose direction is brightest at [`PROBE_ZENITH_DEG`] in the rendered image.
    pub bright_city: Option<String>,
    /// Toward that city.
    pub toward: Option<SidecarPoint>,
    /// The opposite azimuth.
    pub away: Option<SidecarPoint>,
    /// Frames the window drew before the screenshot.
    pub ui_frames: u64,
    /// The longest time the window spent drawing one frame, ms (renders run elsewhere).
    pub ui_longest_frame_ms: f64,
    /// The longest gap between two frames, ms (how long the window was ever unresponsive).
    pub ui_longest_gap_ms: f64,
}

/// The luminance of `frame`'s image in `dir` and where `dir` lies in its window (u, v in [0, 1]).
pub fn sample(frame: &FrameReport, dir: Direction) -> Option<(f64, [f64; 2])> {
    let (i, uv) = pixel_of(frame, dir)?;
    Some((f64::from(frame.image.luminance_cd_m2[i]), uv))
}

/// The index of the sky pixel of `frame`'s image in `dir` and where `dir` lies in its window.
pub fn pixel_of(frame: &FrameReport, dir: Direction) -> Option<(usize, [f64; 2])> {
    let [u, v] = frame.frame.position_of(dir)?;
    let image = &frame.image;
    let x = ((u * image.width as f64) as usize).min(image.width.checked_sub(1)?);
    let y = ((v * image.height as f64) as usize).min(image.height.checked_sub(1)?);
    let i = y * image.width + x;
    image.in_sky[i].then_some((i, [u, v]))
}

/// A direction sampled in a rendered frame.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// The direction.
    pub dir: Direction,
    /// The image's luminance there, cd/m².
    pub luminance_cd_m2: f64,
    /// Where it lies in the frame's window, (u, v) in [0, 1]².
    pub uv: [f64; 2],
}

impl Sample {
    /// `dir` sampled in `frame`; `None` off the image or off the sky.
    pub fn of(frame: &FrameReport, dir: Direction) -> Option<Sample> {
        sample(frame, dir).map(|(luminance_cd_m2, uv)| Sample {
            dir,
            luminance_cd_m2,
            uv,
        })
    }

    /// The sidecar point of this sample for a sky view at `rect` (x, y, w, h, pixels).
    pub fn locate(&self, rect: [f64; 4]) -> SidecarPoint {
        SidecarPoint {
            zenith_deg: self.dir.zenith_rad.to_degrees(),
            azimuth_deg: self.dir.azimuth_rad.to_degrees(),
            x: rect[0] + self.uv[0] * rect[2],
            y: rect[1] + self.uv[1] * rect[3],
            luminance_cd_m2: self.luminance_cd_m2,
            mag_arcsec2: cd_m2_to_mag_arcsec2(self.luminance_cd_m2),
        }
    }
}

/// The name of the city whose direction is brightest at [`PROBE_ZENITH_DEG`] in `frame`, with the
/// samples toward it and at the opposite azimuth.
pub fn bright_and_opposite(scene: &Scene, frame: &FrameReport) -> Option<(String, [Sample; 2])> {
    let (name, toward) = scene
        .cities
        .iter()
        .filter_map(|c| {
            let dir = Direction {
                zenith_rad: PROBE_ZENITH_DEG.to_radians(),
                azimuth_rad: scene.bearing(c).azimuth_rad,
            };
            Sample::of(frame, dir).map(|s| (c.name.clone(), s))
        })
        .max_by(|a, b| a.1.luminance_cd_m2.total_cmp(&b.1.luminance_cd_m2))?;
    let away = Direction {
        zenith_rad: toward.dir.zenith_rad,
        azimuth_rad: (toward.dir.azimuth_rad + std::f64::consts::PI)
            .rem_euclid(std::f64::consts::TAU),
    };
    Some((name, [toward, Sample::of(frame, away)?]))
}

/// Where to save the screenshot, and what to do after.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ScreenshotPlan {
    /// The PNG.
    pub path: PathBuf,
    /// The JSON sidecar.
    pub sidecar_path: PathBuf,
    /// Close the window once saved.
    pub exit_after: bool,
}

impl ScreenshotPlan {
    /// The sidecar beside `path`: the same name with `.json`.
    pub fn default_sidecar(path: &Path) -> PathBuf {
        path.with_extension("json")
    }
}

/// Save an RGBA screenshot as an RGB PNG, and the sidecar beside it; a message either way.
pub fn save(
    plan: &ScreenshotPlan,
    size: [usize; 2],
    rgba: &[u8],
    sidecar: &Sidecar,
) -> Result<String, String> {
    let rgb: Vec<u8> = rgba
        .chunks_exact(4)
        .flat_map(|p| [p[0], p[1], p[2]])
        .collect();
    write_png_rgb(&plan.path, &rgb, size[0] as u32, size[1] as u32).map_err(|e| e.to_string())?;
    let json = serde_json::to_string_pretty(sidecar).map_err(|e| e.to_string())?;
    write_atomically(&plan.sidecar_path, |w| {
        std::io::Write::write_all(w, json.as_bytes()).map_err(|e| e.to_string())
    })
    .map_err(|e| e.to_string())?;
    Ok(format!(
        "saved the screenshot {} and {}",
        plan.path.display(),
        plan.sidecar_path.display()
    ))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{Backend, CpuBackend};
    use crate::view::SkyView;
    use skyglow_core::{Method, Sky};
    use std::time::Duration;

    #[test]
    fn the_default_scene_is_brightest_toward_a_city_and_darker_opposite() {
        let scene = Scene::default();
        let sky = std::sync::Arc::new(Sky::prepare(
            &scene,
            &skyglow_core::RenderPlan::for_scene(&scene),
        ));
        let method = Method::from_name("fast").expect("a method");
        let spec = SkyView::default().frame(64, 64);
        let mut backend = CpuBackend::default();
        let backend_name = backend.name();
        // The direct rule: no tables to build.
        let prepared = backend.prepare(&sky, &method).expect("prepared");
        let rendered = prepared
            .render(&spec, &skyglow_core::render::no_progress, &|| false)
            .expect("rendered");
        let frame = FrameReport {
            generation: 1,
            scene_revision: 1,
            method: method.describe(),
            backend: backend_name,
            scale: 1,
            is_final: true,
            frame: spec,
            image: rendered.image,
            evaluations: rendered.evaluations,
            render_time: Duration::ZERO,
            since_request: Duration::ZERO,
        };
        let (name, [toward, away]) =
            bright_and_opposite(&scene, &frame).expect("both directions are in the sky");
        let (lt, la, uv) = (toward.luminance_cd_m2, away.luminance_cd_m2, toward.uv);
        // Every city of the default scene is between north and north-east.
        assert!(["A", "B", "C"].contains(&name.as_str()), "{name}");
        assert!(lt > 3.0 * la, "toward {lt:e}, away {la:e}");
        // North to north-east: up, and left of centre or on it, in an all-sky view (east left).
        assert!(uv[0] <= 0.5 && uv[1] < 0.5, "{uv:?}");
        let p = toward.locate([10.0, 20.0, 64.0, 64.0]);
        assert!((p.zenith_deg - PROBE_ZENITH_DEG).abs() < 1e-9 && p.x > 10.0 && p.x <= 42.0);
        let city = scene
            .cities
            .iter()
            .find(|c| c.name == name)
            .expect("a city");
        let az = scene.bearing(city).azimuth_rad.to_degrees();
        assert!((p.azimuth_deg - az).abs() < 1e-9);
    }
}
