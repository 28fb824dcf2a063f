//! The `[natural]` table of a scene: whether outputs add the natural night sky, and its zenith
//! brightness (the sky itself, as a function of direction, is `crate::products::natural`).

use serde::Serialize;

/// The natural zenith of the World Atlas (Falchi et al. 2016, Sci. Adv. 2:e1600377): "22.0
/// mag/arcsec², corresponding to 174 μcd/m²" (solar minimum, stars brighter than 7 mag and the
/// Milky Way left out). The two numbers are not one under any of the usual conversions: this
/// project's (Garstang 1986 eq. 19, `skyglow_model::units`) gives 171.9 μcd/m² for 22.0, the common
/// L = 10.8×10⁴ cd/m² × 10^(−0.4 m) (Unihedron's conversion page) 171.2, and 174 needs a zero
/// point of 1.098×10⁵ cd/m². Falchi et al. themselves write 22 mag/arcsec² as "1.7 × 10⁻⁴ cd/m²"
/// in their introduction. The zero point is not a constant at all: Bará et al. 2020 (MNRAS 493,
/// 2429) find 1.11–1.34×10⁵ cd/m² (AB V magnitudes) for measured night-sky spectra, 176–213 μcd/m²
/// for 22.0. The configured quantity is the magnitude, so the zenith reads back exactly 22.0 and
/// every magnitude goes through the one conversion; ratios to natural are then 1.2 % above the
/// Atlas's (artificial / 171.9 against / 174). For the Atlas's 174 μcd/m² exactly, set
/// `zenith_mag_arcsec2` to [`WORLD_ATLAS_174_UCD_M2_AS_MAG`].
pub(crate) const WORLD_ATLAS_ZENITH_MAG_ARCSEC2: f64 = 22.0;

/// The magnitude that this project's conversion makes 174.0 μcd/m² (within 0.01 %): the World
/// Atlas's natural zenith in its luminance rather than its magnitude.
pub const WORLD_ATLAS_174_UCD_M2_AS_MAG: f64 = 21.9869;

/// The `[natural]` table of a scene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct NaturalSettings {
    /// Whether renders and `eval` add the natural sky (off by default: outputs are artificial).
    pub enabled: bool,
    /// The natural sky's V surface brightness at the zenith, mag/arcsec², as seen from the ground
    /// (extinction included).
    pub zenith_mag_arcsec2: f64,
}

impl Default for NaturalSettings {
    fn default() -> Self {
        NaturalSettings {
            enabled: false,
            zenith_mag_arcsec2: WORLD_ATLAS_ZENITH_MAG_ARCSEC2,
        }
    }
}
