//! Cameras: which direction each pixel looks in. All-sky (equidistant fisheye, zenith at the
//! centre, north up, east left as seen from below), panorama (azimuth across, zenith angle down) and
//! perspective (yaw, pitch, field of view); the way back, direction to pixel
//! ([`Camera::position`]); and the [`Frame`], a window of an image of a camera.

use crate::sky::Direction;
use std::f64::consts::{FRAC_PI_2, TAU};

/// A camera.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Camera {
    /// Equidistant fisheye of the upper hemisphere: radius ∝ zenith angle, horizon at the edge of the
    /// largest centred circle; north up, east left (the view of an all-sky camera from below).
    AllSky,
    /// Equirectangular: azimuth 0..360° (north at the left edge, east a quarter across) by zenith
    /// angle from `top_zenith_deg` at the top row to 90° at the bottom.
    Panorama {
        /// Zenith angle at the top edge, degrees.
        top_zenith_deg: f64,
    },
    /// A pinhole camera looking towards `yaw_deg` (azimuth) and `pitch_deg` (elevation).
    Perspective {
        /// Azimuth of the view centre, degrees clockwise from north.
        yaw_deg: f64,
        /// Elevation of the view centre, degrees above the horizon.
        pitch_deg: f64,
        /// Vertical field of view, degrees.
        fov_deg: f64,
    },
}

/// The names accepted by [`Camera::from_name`].
pub const CAMERA_NAMES: [&str; 3] = ["allsky", "panorama", "perspective"];

impl Camera {
    /// A camera by name with default settings.
    pub fn from_name(name: &str) -> Option<Camera> {
        match name {
            "allsky" | "all-sky" => Some(Camera::AllSky),
            "panorama" => Some(Camera::Panorama {
                top_zenith_deg: 0.0,
            }),
            "perspective" => Some(Camera::Perspective {
                yaw_deg: 0.0,
                pitch_deg: 20.0,
                fov_deg: 60.0,
            }),
            _ => None,
        }
    }

    /// A short name for file attributes.
    pub fn name(&self) -> &'static str {
        match self {
            Camera::AllSky => "allsky",
            Camera::Panorama { .. } => "panorama",
            Camera::Perspective { .. } => "perspective",
        }
    }

    /// The direction through the centre of pixel (x, y) of a width × height image (y = 0 at the
    /// top), or `None` when that pixel is below the horizon or outside the sky disk.
    pub fn direction(&self, x: usize, y: usize, width: usize, height: usize) -> Option<Direction> {
        let (w, h) = (width as f64, height as f64);
        let px = x as f64 + 0.5;
        let py = y as f64 + 0.5;
        match *self {
            Camera::AllSky => {
                let radius = 0.5 * w.min(h);
                let dx = (px - 0.5 * w) / radius;
                let dy = (0.5 * h - py) / radius;
                let r = dx.hypot(dy);
                if r > 1.0 {
                    return None;
                }
                // North up, east left: azimuth measured from up towards left.
                let azimuth = (-dx).atan2(dy).rem_euclid(TAU);
                Some(Direction {
                    zenith_rad: r * FRAC_PI_2,
                    azimuth_rad: azimuth,
                })
            }
            Camera::Panorama { top_zenith_deg } => {
                let azimuth = px / w * TAU;
                let top = top_zenith_deg.to_radians();
                let zenith = top + (py / h) * (FRAC_PI_2 - top);
                Some(Direction {
                    zenith_rad: zenith,
                    azimuth_rad: azimuth,
                })
            }
            Camera::Perspective {
                yaw_deg,
                pitch_deg,
                fov_deg,
            } => {
                let focal = 0.5 * h / (0.5 * fov_deg.to_radians()).tan();
                let (sx, sy) = (px - 0.5 * w, 0.5 * h - py);
                let [forward, right, up] = perspective_basis(yaw_deg, pitch_deg);
                let d: Vec<f64> = (0..3)
                    .map(|i| focal * forward[i] + sx * right[i] + sy * up[i])
                    .collect();
                let norm = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
                let up_component = d[2] / norm;
                if up_component < 0.0 {
                    return None;
                }
                let zenith = up_component.clamp(-1.0, 1.0).acos();
                let azimuth = d[0].atan2(d[1]).rem_euclid(TAU);
                Some(Direction {
                    zenith_rad: zenith,
                    azimuth_rad: azimuth,
                })
            }
        }
    }

    /// Where `dir` appears in a width × height image, in continuous pixel coordinates (x right,
    /// y down; the centre of pixel (x, y) is at (x + 0.5, y + 0.5)): the inverse of
    /// [`Camera::direction`]. `None` when it is behind a perspective camera. The position may lie
    /// outside the image.
    pub fn position(&self, dir: Direction, width: usize, height: usize) -> Option<[f64; 2]> {
        let (w, h) = (width as f64, height as f64);
        match *self {
            Camera::AllSky => {
                // Radius ∝ zenith angle, north up, east left.
                let radius = 0.5 * w.min(h);
                let r = dir.zenith_rad / FRAC_PI_2;
                let dx = -r * dir.azimuth_rad.sin();
                let dy = r * dir.azimuth_rad.cos();
                Some([0.5 * w + dx * radius, 0.5 * h - dy * radius])
            }
            Camera::Perspective {
                yaw_deg,
                pitch_deg,
                fov_deg,
            } => {
                let focal = 0.5 * h / (0.5 * fov_deg.to_radians()).tan();
                let [forward, right, up] = perspective_basis(yaw_deg, pitch_deg);
                let (sz, cz) = dir.zenith_rad.sin_cos();
                let d = [sz * dir.azimuth_rad.sin(), sz * dir.azimuth_rad.cos(), cz];
                let dot = |a: [f64; 3]| a[0] * d[0] + a[1] * d[1] + a[2] * d[2];
                let f = dot(forward);
                if f <= 1e-9 {
                    return None;
                }
                Some([
                    0.5 * w + focal * dot(right) / f,
                    0.5 * h - focal * dot(up) / f,
                ])
            }
            Camera::Panorama { top_zenith_deg } => {
                let top = top_zenith_deg.to_radians();
                Some([
                    dir.azimuth_rad.rem_euclid(TAU) / TAU * w,
                    (dir.zenith_rad - top) / (FRAC_PI_2 - top) * h,
                ])
            }
        }
    }
}

/// A perspective camera's forward, right and up vectors in the local east-north-up frame.
fn perspective_basis(yaw_deg: f64, pitch_deg: f64) -> [[f64; 3]; 3] {
    let (yaw, pitch) = (yaw_deg.to_radians(), pitch_deg.to_radians());
    [
        [
            yaw.sin() * pitch.cos(),
            yaw.cos() * pitch.cos(),
            pitch.sin(),
        ],
        [yaw.cos(), -yaw.sin(), 0.0],
        [
            -yaw.sin() * pitch.sin(),
            -yaw.cos() * pitch.sin(),
            pitch.cos(),
        ],
    ]
}

/// What a render covers: the pixels `[x0, x0 + width) × [y0, y0 + height)` of a
/// `virtual_width × virtual_height` image of `camera`. A whole image is the window at (0, 0) of
/// its own size; a zoomed view is a window into a larger image, so that it renders only what it
/// shows.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The camera.
    pub camera: Camera,
    /// Width of the whole (virtual) image, pixels.
    pub virtual_width: usize,
    /// Height of the whole (virtual) image, pixels.
    pub virtual_height: usize,
    /// Left edge of the window in the virtual image.
    pub x0: usize,
    /// Top edge of the window in the virtual image.
    pub y0: usize,
    /// Width of the window (the rendered image), pixels.
    pub width: usize,
    /// Height of the window (the rendered image), pixels.
    pub height: usize,
}

impl Frame {
    /// The whole width × height image of `camera`.
    pub fn whole(camera: Camera, width: usize, height: usize) -> Frame {
        Frame {
            camera,
            virtual_width: width,
            virtual_height: height,
            x0: 0,
            y0: 0,
            width,
            height,
        }
    }

    /// The same frame at 1/`scale` of the resolution (each side at least one pixel).
    pub fn scaled(&self, scale: usize) -> Frame {
        let s = scale.max(1);
        let div = |v: usize| v.div_ceil(s).max(1);
        Frame {
            camera: self.camera,
            virtual_width: div(self.virtual_width),
            virtual_height: div(self.virtual_height),
            x0: self.x0 / s,
            y0: self.y0 / s,
            width: div(self.width),
            height: div(self.height),
        }
        .clamped()
    }

    fn clamped(mut self) -> Frame {
        self.width = self.width.min(self.virtual_width);
        self.height = self.height.min(self.virtual_height);
        self.x0 = self.x0.min(self.virtual_width - self.width);
        self.y0 = self.y0.min(self.virtual_height - self.height);
        self
    }

    /// Pixels in the window.
    pub fn pixels(&self) -> usize {
        self.width * self.height
    }

    /// Pixels of the window that look at the sky.
    pub fn sky_pixels(&self) -> usize {
        (0..self.height)
            .map(|y| {
                (0..self.width)
                    .filter(|&x| self.direction(x, y).is_some())
                    .count()
            })
            .sum()
    }

    /// The direction through the centre of pixel (x, y) of the window, `None` off the sky.
    pub fn direction(&self, x: usize, y: usize) -> Option<Direction> {
        self.camera
            .direction(
                self.x0 + x,
                self.y0 + y,
                self.virtual_width,
                self.virtual_height,
            )
            .filter(Direction::is_above_horizon)
    }

    /// The direction at a continuous position (u, v) in [0, 1]² of the window (0, 0 = top left).
    pub fn direction_at(&self, u: f64, v: f64) -> Option<Direction> {
        if !(0.0..=1.0).contains(&u) || !(0.0..=1.0).contains(&v) {
            return None;
        }
        let x = ((u * self.width as f64) as usize).min(self.width.saturating_sub(1));
        let y = ((v * self.height as f64) as usize).min(self.height.saturating_sub(1));
        self.direction(x, y)
    }

    /// Where `dir` appears in the window, as a continuous position (u, v) in [0, 1]² (0, 0 = top
    /// left); `None` when it is behind the camera, below the horizon or outside the window.
    pub fn position_of(&self, dir: Direction) -> Option<[f64; 2]> {
        if !dir.is_above_horizon() {
            return None;
        }
        let [px, py] = self
            .camera
            .position(dir, self.virtual_width, self.virtual_height)?;
        let u = (px - self.x0 as f64) / self.width as f64;
        let v = (py - self.y0 as f64) / self.height as f64;
        ((0.0..=1.0).contains(&u) && (0.0..=1.0).contains(&v)).then_some([u, v])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn all_sky_has_the_zenith_at_the_centre_north_up_and_east_left() {
        let c = Camera::AllSky;
        let centre = c.direction(50, 50, 101, 101).expect("centre is in the sky");
        assert!(centre.zenith_rad < 0.02);
        let top = c.direction(50, 0, 101, 101).expect("top edge");
        assert!(top.azimuth_rad.to_degrees().abs() < 1.0 && top.zenith_rad > 1.5);
        let left = c.direction(0, 50, 101, 101).expect("left edge");
        assert!(
            (left.azimuth_rad.to_degrees() - 90.0).abs() < 1.0,
            "east is left"
        );
        assert!(
            c.direction(0, 0, 101, 101).is_none(),
            "the corner is outside the sky"
        );
    }

    #[test]
    fn perspective_centre_looks_along_yaw_and_pitch() {
        let c = Camera::Perspective {
            yaw_deg: 120.0,
            pitch_deg: 30.0,
            fov_deg: 40.0,
        };
        let d = c.direction(50, 50, 101, 101).expect("above the horizon");
        assert!((d.azimuth_rad.to_degrees() - 120.0).abs() < 0.5);
        assert!((90.0 - d.zenith_rad.to_degrees() - 30.0).abs() < 0.5);
    }
}
