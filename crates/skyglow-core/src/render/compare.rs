//! How far one image is from another: relative-error statistics over the pixels whose reference
//! is above a floor. The bench, the GPU's parity tests and the cross-crate tests all measure with
//! it.

use crate::render::Image;
use skyglow_model::units::cd_m2_to_mag_arcsec2;

pub use skyglow_model::units::ERROR_FLOOR_CD_M2;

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
        let Summary { mean, p99, max } = Summary::of(&mut rel);
        ErrorStats {
            max,
            p99,
            mean,
            max_mag,
            pixels: rel.len(),
        }
    }
}

/// Mean, 99th percentile and largest of a set of relative errors (0 for none).
struct Summary {
    mean: f64,
    p99: f64,
    max: f64,
}

impl Summary {
    /// Sorts `errors`.
    fn of(errors: &mut [f64]) -> Summary {
        let n = errors.len();
        if n == 0 {
            return Summary {
                mean: 0.0,
                p99: 0.0,
                max: 0.0,
            };
        }
        let mean = errors.iter().sum::<f64>() / n as f64;
        errors.sort_by(f64::total_cmp);
        Summary {
            mean,
            p99: errors[((n as f64 * 0.99).ceil() as usize).clamp(1, n) - 1],
            max: errors[n - 1],
        }
    }
}

/// Relative-error statistics of one image against a reference image of the same sky (a GPU
/// render against the CPU's, say), with where the worst pixel is and how many pixels disagree on
/// what is sky.
#[derive(Debug, Clone, PartialEq)]
pub struct ImageErrors {
    /// Pixels compared (in the sky in both, reference above the floor).
    pub compared: usize,
    /// Pixels whose sky mask differs between the two images.
    pub mask_mismatches: usize,
    /// The floor, cd/m²: pixels of the reference below it are not compared.
    pub floor_cd_m2: f64,
    /// Mean relative error.
    pub mean: f64,
    /// 99th percentile of the relative error.
    pub p99: f64,
    /// Largest relative error.
    pub max: f64,
    /// Where the largest is, (x, y).
    pub max_at: (usize, usize),
}

impl ImageErrors {
    /// One line: `mean 1.2e-6  p99 4.0e-6  max 9.1e-6 at (3, 40) over 3012 px`.
    pub fn describe(&self) -> String {
        format!(
            "mean {:.2e}  p99 {:.2e}  max {:.2e} at {:?}  over {} px (floor {:.2e} cd/m2, {} mask mismatches)",
            self.mean,
            self.p99,
            self.max,
            self.max_at,
            self.compared,
            self.floor_cd_m2,
            self.mask_mismatches
        )
    }
}

/// Compare `image` with `reference` (same size), in f64: the floor is `floor_fraction` of the
/// reference's largest sky luminance. Images of different sizes compare as all mismatched; a NaN
/// pixel is the worst error there is.
pub fn compare_images(image: &Image, reference: &Image, floor_fraction: f64) -> ImageErrors {
    let same_size = image.width == reference.width
        && image.height == reference.height
        && image.luminance_cd_m2.len() == reference.luminance_cd_m2.len();
    if !same_size {
        return ImageErrors {
            compared: 0,
            mask_mismatches: reference.in_sky.len().max(image.in_sky.len()),
            floor_cd_m2: f64::NAN,
            mean: f64::INFINITY,
            p99: f64::INFINITY,
            max: f64::INFINITY,
            max_at: (0, 0),
        };
    }
    let peak = reference
        .luminance_cd_m2
        .iter()
        .zip(&reference.in_sky)
        .filter(|(_, s)| **s)
        .map(|(v, _)| f64::from(*v))
        .fold(0.0, f64::max);
    let floor = floor_fraction * peak;
    let mut errors = Vec::new();
    let mut mask_mismatches = 0;
    let mut max = 0.0;
    let mut max_at = (0, 0);
    for (i, (&a, &b)) in image
        .luminance_cd_m2
        .iter()
        .zip(&reference.luminance_cd_m2)
        .enumerate()
    {
        if image.in_sky[i] != reference.in_sky[i] {
            mask_mismatches += 1;
            continue;
        }
        let b = f64::from(b);
        if !reference.in_sky[i] || b <= floor || b <= 0.0 {
            continue;
        }
        let e = (f64::from(a) - b).abs() / b;
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > max || errors.is_empty() {
            max = e.max(max);
            max_at = (i % reference.width, i / reference.width);
        }
        errors.push(e);
    }
    let compared = errors.len();
    let Summary { mean, p99, max } = Summary::of(&mut errors);
    ImageErrors {
        compared,
        mask_mismatches,
        floor_cd_m2: floor,
        mean,
        p99,
        max,
        max_at,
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
