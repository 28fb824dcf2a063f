//! How far one image is from another: relative-error statistics over the pixels whose reference
//! is above a floor. The bench, the GPU's parity tests and the cross-crate tests all measure with
//! it.

use crate::units::cd_m2_to_mag_arcsec2;

/// Pixels dimmer than this are left out of the relative errors, cd/m²: 1/1000 of a dark natural sky
/// (22.0 mag/arcsec² = 171.9 µcd/m²), far below anything an observer could tell apart.
pub const ERROR_FLOOR_CD_M2: f64 = 171.9e-6 * 1e-3;

/// Errors of one image against a reference image.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ErrorStats {
    /// Largest relative error.
    pub max: f64,
    /// 99th percentile of the relative error.
    pub p99: f64,
    /// Mean relative error.
    pub mean: f64,
    /// Largest error in V mag/arcsec².
    pub max_mag: f64,
    /// How many pixels were compared (sky pixels above the floor, in the compared set).
    pub pixels: usize,
}

impl ErrorStats {
    /// Compare `test` with `reference` at `pixels`, over those whose reference luminance is above
    /// `floor_cd_m2`.
    pub fn compare(test: &[f64], reference: &[f64], floor_cd_m2: f64) -> ErrorStats {
        let mut rel = Vec::with_capacity(reference.len());
        let mut max_mag: f64 = 0.0;
        for (&t, &r) in test.iter().zip(reference) {
            if r.is_nan() || r <= floor_cd_m2 {
                continue;
            }
            let e = if t.is_finite() {
                (t - r).abs() / r
            } else {
                f64::INFINITY
            };
            rel.push(e);
            let dm = match (cd_m2_to_mag_arcsec2(t), cd_m2_to_mag_arcsec2(r)) {
                (Some(a), Some(b)) => (a - b).abs(),
                _ => f64::INFINITY,
            };
            max_mag = max_mag.max(dm);
        }
        if rel.is_empty() {
            return ErrorStats {
                max: 0.0,
                p99: 0.0,
                mean: 0.0,
                max_mag: 0.0,
                pixels: 0,
            };
        }
        let mean = rel.iter().sum::<f64>() / rel.len() as f64;
        rel.sort_by(f64::total_cmp);
        let p99 = rel[((rel.len() as f64 * 0.99).ceil() as usize).clamp(1, rel.len()) - 1];
        ErrorStats {
            max: rel[rel.len() - 1],
            p99,
            mean,
            max_mag,
            pixels: rel.len(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_one_percent_change_in_one_pixel_is_caught() {
        let reference: Vec<f64> = (0..1000).map(|i| 1e-4 * (1.0 + i as f64 / 100.0)).collect();
        let mut test = reference.clone();
        let same = ErrorStats::compare(&test, &reference, ERROR_FLOOR_CD_M2);
        assert_eq!(same.max, 0.0);
        test[437] *= 1.01;
        let s = ErrorStats::compare(&test, &reference, ERROR_FLOOR_CD_M2);
        assert!((s.max - 0.01).abs() < 1e-9, "max {}", s.max);
        assert!(
            (s.max_mag - 2.5 * 1.01f64.log10()).abs() < 1e-6,
            "mag {}",
            s.max_mag
        );
        assert_eq!(s.pixels, 1000);
        assert!(s.mean > 0.0 && s.mean < 1e-4);
        // A NaN or infinite pixel is an infinite error, not a skipped one.
        test[3] = f64::NAN;
        assert!(
            ErrorStats::compare(&test, &reference, ERROR_FLOOR_CD_M2)
                .max
                .is_infinite()
        );
    }

    #[test]
    fn pixels_below_the_floor_are_left_out() {
        let reference = [1.0, 1e-9, 2.0];
        let test = [1.0, 5e-9, 2.0];
        let s = ErrorStats::compare(&test, &reference, ERROR_FLOOR_CD_M2);
        assert_eq!(s.pixels, 2);
        assert_eq!(s.max, 0.0);
    }
}
