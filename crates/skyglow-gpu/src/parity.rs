//! GPU-against-CPU comparison of two images of the same sky: relative errors in f64 over the
//! pixels that both see as sky and whose CPU luminance is above a floor.

use skyglow_core::Image;

/// Relative-error statistics of one image against its reference.
#[derive(Debug, Clone, PartialEq)]
pub struct ParityStats {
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

impl ParityStats {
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

/// Compare `image` with `reference` (same size): the floor is `floor_fraction` of the
/// reference's largest luminance. Images of different sizes compare as all mismatched.
pub fn compare_images(image: &Image, reference: &Image, floor_fraction: f64) -> ParityStats {
    let same_size = image.width == reference.width
        && image.height == reference.height
        && image.luminance_cd_m2.len() == reference.luminance_cd_m2.len();
    if !same_size {
        return ParityStats {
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
        // A NaN from the GPU counts as the worst error there is.
        let e = if e.is_nan() { f64::INFINITY } else { e };
        if e > max || errors.is_empty() {
            max = e.max(max);
            max_at = (i % reference.width, i / reference.width);
        }
        errors.push(e);
    }
    let compared = errors.len();
    let mean = if compared == 0 {
        0.0
    } else {
        errors.iter().sum::<f64>() / compared as f64
    };
    errors.sort_by(f64::total_cmp);
    let p99 = if compared == 0 {
        0.0
    } else {
        errors[((compared as f64 * 0.99).ceil() as usize).clamp(1, compared) - 1]
    };
    ParityStats {
        compared,
        mask_mismatches,
        floor_cd_m2: floor,
        mean,
        p99,
        max,
        max_at,
    }
}
