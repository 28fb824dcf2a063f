//! Units of sky luminance (docs/model.md section 10): cd/m², nanolamberts and V mag/arcsec² through
//! Garstang's 1986 eq. 19.

use std::f64::consts::PI;

/// The integrand works in cd km⁻² (intensity in cd, lengths in km): 1 cd km⁻² = 1e-6 cd m⁻².
pub const CD_M2_PER_CD_KM2: f64 = 1.0e-6;

/// Pixels dimmer than this are left out of the relative errors, cd/m²: 1/1000 of a dark natural sky
/// (22.0 mag/arcsec² = 171.9 µcd/m²), far below anything an observer could tell apart.
pub const ERROR_FLOOR_CD_M2: f64 = 171.9e-6 * 1e-3;

/// Nanolamberts per cd/m²: 1 nL = 1e-5/π cd m⁻².
pub const NANOLAMBERTS_PER_CD_M2: f64 = PI * 1.0e5;

/// Luminance in nanolamberts from cd/m².
pub fn cd_m2_to_nanolamberts(luminance_cd_m2: f64) -> f64 {
    luminance_cd_m2 * NANOLAMBERTS_PER_CD_M2
}

/// Luminance in cd/m² from nanolamberts.
pub fn nanolamberts_to_cd_m2(nanolamberts: f64) -> f64 {
    nanolamberts / NANOLAMBERTS_PER_CD_M2
}

/// V-band surface brightness (mag/arcsec²) of a luminance in nL, Garstang 1986 eq. 19 inverted:
/// V = (20.7233 − ln(b / 34.08)) / 0.92104. `None` for a zero (or negative) luminance: it has no
/// magnitude (it would be +∞).
pub fn nanolamberts_to_mag_arcsec2(nanolamberts: f64) -> Option<f64> {
    (nanolamberts > 0.0).then(|| (20.7233 - (nanolamberts / 34.08).ln()) / 0.92104)
}

/// Luminance in nL of a V-band surface brightness in mag/arcsec²: b = 34.08 exp(20.7233 − 0.92104 V).
pub fn mag_arcsec2_to_nanolamberts(mag_arcsec2: f64) -> f64 {
    34.08 * (20.7233 - 0.92104 * mag_arcsec2).exp()
}

/// V-band surface brightness (mag/arcsec²) of a luminance in cd/m²; `None` for zero luminance.
pub fn cd_m2_to_mag_arcsec2(luminance_cd_m2: f64) -> Option<f64> {
    nanolamberts_to_mag_arcsec2(cd_m2_to_nanolamberts(luminance_cd_m2))
}

/// Luminance in cd/m² of a V-band surface brightness in mag/arcsec².
pub fn mag_arcsec2_to_cd_m2(mag_arcsec2: f64) -> f64 {
    nanolamberts_to_cd_m2(mag_arcsec2_to_nanolamberts(mag_arcsec2))
}
