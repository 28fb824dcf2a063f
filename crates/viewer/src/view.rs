//! The sky view: which camera, how it is turned and zoomed, and the frame it shows (the core's
//! `Frame`, which maps its pixels to directions in the sky and back).

use skyglow_core::{Camera, Frame};

/// The cameras the viewer offers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CameraKind {
    /// The whole upper hemisphere, zenith at the centre (zoom and pan magnify part of it).
    AllSky,
    /// A pinhole camera that is turned by dragging and zoomed through its field of view.
    Perspective,
}

impl CameraKind {
    /// Both kinds, in the order the window lists them.
    pub const ALL: [CameraKind; 2] = [CameraKind::AllSky, CameraKind::Perspective];

    /// The name used on the command line and in the window.
    pub fn name(self) -> &'static str {
        match self {
            CameraKind::AllSky => "allsky",
            CameraKind::Perspective => "perspective",
        }
    }

    /// The kind called `name` (`allsky` or `perspective`).
    pub fn from_name(name: &str) -> Option<CameraKind> {
        match name {
            "allsky" | "all-sky" => Some(CameraKind::AllSky),
            "perspective" => Some(CameraKind::Perspective),
            _ => None,
        }
    }
}

/// Limits of the view's settings, kept by every change.
pub const MIN_FOV_DEG: f64 = 5.0;
/// Widest perspective field of view, degrees (vertical).
pub const MAX_FOV_DEG: f64 = 150.0;
/// Lowest pitch of the perspective camera, degrees (a little below the horizon shows the ground).
pub const MIN_PITCH_DEG: f64 = -20.0;
/// Largest all-sky magnification.
pub const MAX_ALLSKY_ZOOM: f64 = 16.0;

/// How the sky is looked at: the camera and its pose, zoom and pan.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SkyView {
    /// The camera.
    pub kind: CameraKind,
    /// Perspective: azimuth of the view centre, degrees clockwise from north, in [0, 360).
    pub yaw_deg: f64,
    /// Perspective: elevation of the view centre, degrees, in [MIN_PITCH_DEG, 90].
    pub pitch_deg: f64,
    /// Perspective: vertical field of view, degrees, in [MIN_FOV_DEG, MAX_FOV_DEG].
    pub fov_deg: f64,
    /// All-sky: magnification, 1 (whole sky) to MAX_ALLSKY_ZOOM.
    pub zoom: f64,
    /// All-sky: the point of the sky disk at the centre of the view, in disk radii (x right, y up).
    pub centre: [f64; 2],
}

impl Default for SkyView {
    fn default() -> Self {
        SkyView {
            kind: CameraKind::AllSky,
            yaw_deg: 0.0,
            pitch_deg: 20.0,
            fov_deg: 70.0,
            zoom: 1.0,
            centre: [0.0, 0.0],
        }
    }
}

impl SkyView {
    /// The core camera of this view.
    pub fn camera(&self) -> Camera {
        match self.kind {
            CameraKind::AllSky => Camera::AllSky,
            CameraKind::Perspective => Camera::Perspective {
                yaw_deg: self.yaw_deg,
                pitch_deg: self.pitch_deg,
                fov_deg: self.fov_deg,
            },
        }
    }

    /// The frame to render for a view of `width` × `height` pixels.
    pub fn frame(&self, width: usize, height: usize) -> Frame {
        let (width, height) = (width.max(1), height.max(1));
        match self.kind {
            CameraKind::Perspective => Frame::whole(self.camera(), width, height),
            CameraKind::AllSky => {
                let vw = ((width as f64 * self.zoom).round() as usize).max(width);
                let vh = ((height as f64 * self.zoom).round() as usize).max(height);
                let radius = 0.5 * vw.min(vh) as f64;
                let cx = 0.5 * vw as f64 + self.centre[0] * radius;
                let cy = 0.5 * vh as f64 - self.centre[1] * radius;
                let x0 = (cx - 0.5 * width as f64)
                    .round()
                    .clamp(0.0, (vw - width) as f64);
                let y0 = (cy - 0.5 * height as f64)
                    .round()
                    .clamp(0.0, (vh - height) as f64);
                Frame {
                    camera: Camera::AllSky,
                    virtual_width: vw,
                    virtual_height: vh,
                    x0: x0 as usize,
                    y0: y0 as usize,
                    width,
                    height,
                }
            }
        }
    }

    /// Drag the sky by (dx, dy) pixels of a view `height` pixels high: the sky follows the pointer.
    pub fn drag(&mut self, dx: f64, dy: f64, width: usize, height: usize) {
        match self.kind {
            CameraKind::Perspective => {
                // The angle one pixel spans at the centre; a turn in yaw moves the centre by
                // cos(pitch) of it (kept away from 0 near the zenith).
                let rad_per_px =
                    (0.5 * self.fov_deg.to_radians()).tan() / (0.5 * height.max(1) as f64);
                let cos_pitch = self.pitch_deg.to_radians().cos().max(0.2);
                let yaw = self.yaw_deg - (dx * rad_per_px / cos_pitch).to_degrees();
                self.yaw_deg = yaw.rem_euclid(360.0);
                self.pitch_deg =
                    (self.pitch_deg + (dy * rad_per_px).to_degrees()).clamp(MIN_PITCH_DEG, 90.0);
            }
            CameraKind::AllSky => {
                let radius = 0.5 * self.zoom * width.min(height).max(1) as f64;
                self.centre[0] -= dx / radius;
                self.centre[1] += dy / radius;
                self.clamp_centre(width, height);
            }
        }
    }

    /// Zoom by `factor` (> 1 magnifies): the field of view narrows, or the all-sky magnifies.
    pub fn zoom_by(&mut self, factor: f64, width: usize, height: usize) {
        if !(factor.is_finite() && factor > 0.0) {
            return;
        }
        match self.kind {
            CameraKind::Perspective => {
                self.fov_deg = (self.fov_deg / factor).clamp(MIN_FOV_DEG, MAX_FOV_DEG);
            }
            CameraKind::AllSky => {
                self.zoom = (self.zoom * factor).clamp(1.0, MAX_ALLSKY_ZOOM);
                self.clamp_centre(width, height);
            }
        }
    }

    /// Keep the all-sky window inside the magnified image.
    fn clamp_centre(&mut self, width: usize, height: usize) {
        let (w, h) = (width.max(1) as f64, height.max(1) as f64);
        let radius = 0.5 * self.zoom * w.min(h);
        let max_x = 0.5 * (self.zoom - 1.0) * w / radius;
        let max_y = 0.5 * (self.zoom - 1.0) * h / radius;
        self.centre[0] = self.centre[0].clamp(-max_x, max_x);
        self.centre[1] = self.centre[1].clamp(-max_y, max_y);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyglow_core::Direction;

    fn angle_between(a: Direction, b: Direction) -> f64 {
        let v = |d: Direction| {
            let (sz, cz) = d.zenith_rad.sin_cos();
            [sz * d.azimuth_rad.sin(), sz * d.azimuth_rad.cos(), cz]
        };
        let (p, q) = (v(a), v(b));
        (p[0] * q[0] + p[1] * q[1] + p[2] * q[2])
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }

    /// position_of is the inverse of the core's pixel → direction mapping, to within a pixel.
    fn check_round_trip(frame: Frame) {
        let mut checked = 0;
        for y in (0..frame.height).step_by(7) {
            for x in (0..frame.width).step_by(7) {
                let Some(dir) = frame.direction(x, y) else {
                    continue;
                };
                let [u, v] = frame.position_of(dir).unwrap_or_else(|| {
                    panic!("pixel ({x}, {y}) looks at the sky but maps nowhere")
                });
                let (px, py) = (u * frame.width as f64, v * frame.height as f64);
                assert!(
                    (px - (x as f64 + 0.5)).abs() < 1e-6 && (py - (y as f64 + 0.5)).abs() < 1e-6,
                    "pixel ({x}, {y}) came back at ({px}, {py})"
                );
                checked += 1;
            }
        }
        assert!(checked > 20, "only {checked} pixels looked at the sky");
    }

    #[test]
    fn position_of_inverts_the_all_sky_camera_zoomed_or_not() {
        let mut view = SkyView::default();
        check_round_trip(view.frame(200, 150));
        view.zoom_by(3.0, 200, 150);
        view.drag(-120.0, 40.0, 200, 150);
        let frame = view.frame(200, 150);
        assert!(frame.x0 > 0, "the drag moved the window: {frame:?}");
        check_round_trip(frame);
    }

    #[test]
    fn position_of_inverts_the_perspective_camera() {
        let view = SkyView {
            kind: CameraKind::Perspective,
            yaw_deg: 250.0,
            pitch_deg: 35.0,
            fov_deg: 80.0,
            ..SkyView::default()
        };
        check_round_trip(view.frame(160, 120));
    }

    #[test]
    fn perspective_drag_turns_the_camera_with_the_pointer() {
        let mut view = SkyView {
            kind: CameraKind::Perspective,
            ..SkyView::default()
        };
        let frame = view.frame(200, 100);
        let before = frame.direction(100, 50).expect("centre in the sky");
        view.drag(6.0, -4.0, 200, 100);
        // What was at the centre now sits 6 px right and 4 px up (a pixel is 0.8° here).
        let after = view.frame(200, 100).direction(106, 46).expect("in the sky");
        assert!(
            angle_between(before, after) < 0.1,
            "{before:?} -> {after:?}"
        );
        let unmoved = view.frame(200, 100).direction(100, 50).expect("in the sky");
        assert!(
            angle_between(before, unmoved) > 4.0,
            "the drag turned the camera"
        );
        view.drag(0.0, 1.0e6, 200, 100);
        assert_eq!(view.pitch_deg, 90.0, "pitch stops at the zenith");
    }

    #[test]
    fn zoom_stays_within_its_limits() {
        let mut view = SkyView::default();
        view.zoom_by(1.0e3, 100, 100);
        assert_eq!(view.zoom, MAX_ALLSKY_ZOOM);
        view.zoom_by(1.0e-6, 100, 100);
        assert_eq!(view.zoom, 1.0);
        assert_eq!(view.centre, [0.0, 0.0], "at zoom 1 there is nothing to pan");
        view.kind = CameraKind::Perspective;
        view.zoom_by(f64::NAN, 100, 100);
        view.zoom_by(1.0e3, 100, 100);
        assert_eq!(view.fov_deg, MIN_FOV_DEG);
    }

    #[test]
    fn coarse_frames_cover_the_same_view() {
        let view = SkyView {
            zoom: 2.0,
            centre: [0.3, -0.2],
            ..SkyView::default()
        };
        let full = view.frame(321, 200);
        let coarse = full.scaled(8);
        assert_eq!((coarse.width, coarse.height), (41, 25));
        let a = full.direction_at(0.5, 0.5).expect("sky");
        let b = coarse.direction_at(0.5, 0.5).expect("sky");
        // Within a coarse pixel and a half (90° across the disk radius).
        let coarse_pixel_deg =
            90.0 / (0.5 * coarse.virtual_width.min(coarse.virtual_height) as f64);
        assert!(
            angle_between(a, b) < 1.5 * coarse_pixel_deg,
            "{a:?} vs {b:?}"
        );
    }
}
