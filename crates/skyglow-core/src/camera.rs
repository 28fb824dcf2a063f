//! Cameras: which direction each pixel looks in. All-sky (equidistant fisheye, zenith at the
//! centre, north up, east left as seen from below), panorama (azimuth across, zenith angle down) and
//! perspective (yaw, pitch, field of view).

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
                let (yaw, pitch) = (yaw_deg.to_radians(), pitch_deg.to_radians());
                // Camera basis in the local east-north-up frame.
                let forward = [
                    yaw.sin() * pitch.cos(),
                    yaw.cos() * pitch.cos(),
                    pitch.sin(),
                ];
                let right = [yaw.cos(), -yaw.sin(), 0.0];
                let up = [
                    -yaw.sin() * pitch.sin(),
                    -yaw.cos() * pitch.sin(),
                    pitch.cos(),
                ];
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
