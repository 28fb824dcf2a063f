//! A view direction in the observer's frame (docs/model.md section 1: zenith angle and azimuth
//! clockwise from north), and the wrapping of the relative azimuth β to [−π, π].

use std::f64::consts::{FRAC_PI_2, PI, TAU};

/// A view direction.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Direction {
    /// Zenith angle, radians (0 = zenith, π/2 = horizon).
    pub zenith_rad: f64,
    /// Azimuth clockwise from north, radians (π/2 = east).
    pub azimuth_rad: f64,
}

impl Direction {
    /// A direction from degrees.
    pub fn from_degrees(zenith_deg: f64, azimuth_deg: f64) -> Self {
        Direction {
            zenith_rad: zenith_deg.to_radians(),
            azimuth_rad: azimuth_deg.to_radians(),
        }
    }

    /// Whether the direction is in the sky (zenith angle at most 90°).
    pub fn is_above_horizon(&self) -> bool {
        self.zenith_rad <= FRAC_PI_2 + 1e-12
    }
}

/// Wrap an angle to [−π, π].
pub fn wrap_angle(angle: f64) -> f64 {
    let a = (angle + PI).rem_euclid(TAU) - PI;
    if a < -PI { a + TAU } else { a }
}
