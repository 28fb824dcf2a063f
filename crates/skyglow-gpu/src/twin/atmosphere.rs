//! The twin of `shaders/atmosphere.wgsl`: the cities' emission and the phase functions (core:
//! `emission` and `atmosphere`).

use crate::layout::consts::*;
use crate::layout::{GpuOptics, tag};

/// Twin of `Emission::intensity_cd`.
#[inline]
pub fn emission_intensity_cd(optics: &GpuOptics, psi: f32, cos_psi: f32) -> f32 {
    if psi > FRAC_PI_2 || cos_psi < 0.0 {
        return 0.0;
    }
    let p2 = psi * psi;
    optics.lambertian_cd * cos_psi + optics.psi4_cd * p2 * p2
}

/// Twin of `Emission::max_intensity_cd`.
#[inline]
pub fn emission_max_intensity_cd(optics: &GpuOptics) -> f32 {
    let p2 = FRAC_PI_2 * FRAC_PI_2;
    optics.lambertian_cd + optics.psi4_cd * p2 * p2
}

/// Twin of `atmosphere::rayleigh_phase`.
#[inline]
pub fn rayleigh_phase(cos_omega: f32) -> f32 {
    RAYLEIGH_PHASE_SCALE * (1.0 + cos_omega * cos_omega)
}

/// `AerosolPhase::value` with ω in degrees.
#[inline]
pub fn aerosol_phase_value_deg(phase: u32, w: f32) -> f32 {
    if phase == tag::PHASE_GARSTANG1991 {
        if w <= 10.0 {
            7.5 * (-0.1249 * w * w / (1.0 + 0.04996 * w * w)).exp()
        } else if w <= 124.0 {
            1.88 * (-0.07226 * w + 0.0002406 * w * w).exp()
        } else {
            0.025 + 0.015 * ((2.25 * w - 369.0) / DEGREES_PER_RADIAN).sin()
        }
    } else if w <= 10.0 {
        7.0 * (-0.2462 * w).exp()
    } else if w <= 90.0 {
        0.9124 * (-0.04245 * w).exp()
    } else {
        0.02
    }
}

/// Twin of `AerosolPhase::value` (ω in radians).
#[inline]
pub fn aerosol_phase_value(phase: u32, omega_rad: f32) -> f32 {
    aerosol_phase_value_deg(phase, omega_rad * DEGREES_PER_RADIAN)
}

/// Twin of `AerosolPhase::sup_beyond`.
pub fn aerosol_phase_sup_beyond(phase: u32, omega_rad: f32) -> f32 {
    let w = (omega_rad * DEGREES_PER_RADIAN).clamp(0.0, 180.0);
    if phase == tag::PHASE_GARSTANG1991 {
        let mut sup = 0.04f32;
        if w <= 124.0 {
            sup = sup.max(aerosol_phase_value_deg(phase, w));
        }
        if w <= 10.0 {
            sup = sup.max(aerosol_phase_value_deg(phase, 10.000_001));
        }
        sup
    } else {
        aerosol_phase_value_deg(phase, w)
    }
}
