//! The `fast` method's per-scene precomputation.

use crate::methods::{FastParams, Method};
use crate::sky::{Direction, Sky};

/// A scene prepared for the fast method.
pub struct FastSky {
    sky: Sky,
    method: Method,
}

impl FastSky {
    /// Build the fast method's data for `sky`.
    pub fn build(sky: &Sky, params: &FastParams) -> Self {
        FastSky {
            sky: sky.clone(),
            method: Method::Fast(*params),
        }
    }

    /// Integrand evaluations spent building.
    pub fn build_evaluations(&self) -> u64 {
        0
    }

    /// Luminance (cd/m²) in `dir` and the evaluations it took.
    pub fn luminance(&self, dir: Direction) -> (f64, u64) {
        let e = self.sky.eval(dir, &self.method);
        (e.luminance_cd_m2, e.evaluations)
    }
}
