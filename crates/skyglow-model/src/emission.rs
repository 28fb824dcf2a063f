//! The angular emission of a city (docs/model.md section 5): Garstang's 1986 function, in the total-output
//! form (5.1) or normalised to a measured upward flux (5.2).

use std::f64::consts::{FRAC_PI_2, PI};

/// 1 / ∫₀^{π/2} ψ⁴ sin ψ dψ = 1 / (24 − 12π + π³/2) = 0.554316, the normalisation of the ψ⁴ term.
/// Garstang prints it rounded to 0.554; the exact value makes the term integrate to F exactly.
pub const PSI4_NORMALISATION: f64 = 1.0 / (24.0 - 12.0 * PI + PI * PI * PI / 2.0);

/// I(ψ) = lambertian_cd · cos ψ + psi4_cd · ψ⁴ for ψ ≤ π/2, zero below the horizontal.
/// Both coefficients are in candela (lm sr⁻¹).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Emission {
    /// Coefficient of cos ψ: the ground-reflected (Lambertian) part, cd.
    pub lambertian_cd: f64,
    /// Coefficient of ψ⁴ (ψ in radians): the light sent directly above the horizontal, cd.
    pub psi4_cd: f64,
}

impl Emission {
    /// Garstang 1986 (docs/model.md 5.1): I(ψ) = (L P / 2π) [2 G (1 − F) cos ψ + 0.554 F ψ⁴], from a total
    /// lumen output L·P, the fraction F sent above the horizontal and the ground reflectance G.
    pub fn from_total_output(total_lumens: f64, f: f64, g: f64) -> Self {
        let per_sr = total_lumens / (2.0 * PI);
        Emission {
            lambertian_cd: per_sr * 2.0 * g * (1.0 - f),
            psi4_cd: per_sr * PSI4_NORMALISATION * f,
        }
    }

    /// Cinzano 2000 (docs/model.md 5.2): I = e · (1/2π)[2 a1 cos ψ + 0.554 a2 ψ⁴] for a measured upward flux e,
    /// with a1 = G(1−F)/(G(1−F)+F) and a2 = F/(G(1−F)+F). `None` when F = G = 0 (no upward shape).
    pub fn from_upward_flux(upward_lumens: f64, f: f64, g: f64) -> Option<Self> {
        let up = g * (1.0 - f) + f;
        if up <= 0.0 {
            return None;
        }
        Some(Self::from_total_output(upward_lumens / up, f, g))
    }

    /// The intensity I(ψ) in cd at emission zenith angle ψ (radians).
    #[inline]
    pub fn intensity_cd(&self, psi: f64, cos_psi: f64) -> f64 {
        if psi > FRAC_PI_2 || cos_psi < 0.0 {
            return 0.0;
        }
        let p2 = psi * psi;
        self.lambertian_cd * cos_psi + self.psi4_cd * p2 * p2
    }

    /// The largest intensity over the upper hemisphere, cd (for tail bounds).
    pub fn max_intensity_cd(&self) -> f64 {
        let p2 = FRAC_PI_2 * FRAC_PI_2;
        // Both terms are bounded by their maxima (at ψ = 0 and ψ = π/2).
        self.lambertian_cd + self.psi4_cd * p2 * p2
    }

    /// The total flux sent into the upper hemisphere, lm: ∫ I dΩ = L P (F + G (1 − F)).
    pub fn upward_flux_lm(&self) -> f64 {
        self.lambertian_cd * PI + self.psi4_cd * 2.0 * PI / PSI4_NORMALISATION
    }

    /// This emission scaled by `factor`.
    pub fn scaled(&self, factor: f64) -> Self {
        Emission {
            lambertian_cd: self.lambertian_cd * factor,
            psi4_cd: self.psi4_cd * factor,
        }
    }
}
