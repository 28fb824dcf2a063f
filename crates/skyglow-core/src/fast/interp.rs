//! Interpolation on the tables' and the fields' grids: the warp that spaces their nodes (fine at
//! the horizon and near a city, coarse in the open sky) and Catmull–Rom weights.

use std::f64::consts::PI;

/// The warp of an angle: w(a) = asinh(a/θ0) + a/θ1 (odd, increasing).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warp {
    /// Angle below which the warp is linear with slope 1/θ0 (resolves the horizon and the city), rad.
    pub fine_rad: f64,
    /// Angle scale of the linear part that caps the spacing in the open sky, rad.
    pub coarse_rad: f64,
}

impl Warp {
    /// The warped coordinate of `angle` (radians).
    #[inline]
    pub fn forward(&self, angle: f64) -> f64 {
        (angle / self.fine_rad).asinh() + angle / self.coarse_rad
    }

    /// The angle whose warped coordinate is `w` (Newton's method; w' > 0 everywhere).
    pub fn inverse(&self, w: f64) -> f64 {
        let mut a = self.fine_rad * w.sinh().clamp(-1e6, 1e6);
        a = a.clamp(-4.0 * PI, 4.0 * PI);
        for _ in 0..100 {
            let f = self.forward(a) - w;
            let df = 1.0 / (self.fine_rad * (1.0 + (a / self.fine_rad).powi(2)).sqrt())
                + 1.0 / self.coarse_rad;
            let step = f / df;
            a -= step;
            if step.abs() < 1e-15 * (1.0 + a.abs()) {
                break;
            }
        }
        a
    }
}

/// Catmull–Rom weights for the four nodes around fraction t of a cell.
#[inline]
pub(crate) fn catmull_rom(t: f64) -> [f64; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catmull_rom_weights_sum_to_one_and_interpolate_the_nodes() {
        for t in [0.0, 0.3, 0.5, 1.0] {
            let w = catmull_rom(t);
            assert!((w.iter().sum::<f64>() - 1.0).abs() < 1e-15);
        }
        assert_eq!(catmull_rom(0.0), [0.0, 1.0, 0.0, 0.0]);
    }
}
