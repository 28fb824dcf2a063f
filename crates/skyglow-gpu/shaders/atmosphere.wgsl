// The emission function (core: emission.rs) and the phase functions (core: atmosphere.rs).

// Twin of Emission::intensity_cd (twin::emission_intensity_cd).
fn emission_intensity_cd(optics: GpuOptics, psi: f32, cos_psi: f32) -> f32 {
    if psi > FRAC_PI_2 || cos_psi < 0.0 {
        return 0.0;
    }
    let p2 = psi * psi;
    return optics.lambertian_cd * cos_psi + optics.psi4_cd * p2 * p2;
}

// Twin of Emission::max_intensity_cd (twin::emission_max_intensity_cd).
fn emission_max_intensity_cd(optics: GpuOptics) -> f32 {
    let p2 = FRAC_PI_2 * FRAC_PI_2;
    return optics.lambertian_cd + optics.psi4_cd * p2 * p2;
}

// Twin of atmosphere::rayleigh_phase (twin::rayleigh_phase).
fn rayleigh_phase(cos_omega: f32) -> f32 {
    return RAYLEIGH_PHASE_SCALE * (1.0 + cos_omega * cos_omega);
}

// Twin of AerosolPhase::value with omega in degrees (twin::aerosol_phase_value_deg).
fn aerosol_phase_value_deg(phase: u32, w: f32) -> f32 {
    if phase == PHASE_GARSTANG1991 {
        if w <= 10.0 {
            return 7.5 * exp(-0.1249 * w * w / (1.0 + 0.04996 * w * w));
        }
        if w <= 124.0 {
            return 1.88 * exp(-0.07226 * w + 0.0002406 * w * w);
        }
        return 0.025 + 0.015 * sin((2.25 * w - 369.0) / DEGREES_PER_RADIAN);
    }
    if w <= 10.0 {
        return 7.0 * exp(-0.2462 * w);
    }
    if w <= 90.0 {
        return 0.9124 * exp(-0.04245 * w);
    }
    return 0.02;
}

// Twin of AerosolPhase::value (twin::aerosol_phase_value).
fn aerosol_phase_value(phase: u32, omega_rad: f32) -> f32 {
    return aerosol_phase_value_deg(phase, omega_rad * DEGREES_PER_RADIAN);
}

// Twin of AerosolPhase::sup_beyond (twin::aerosol_phase_sup_beyond).
fn aerosol_phase_sup_beyond(phase: u32, omega_rad: f32) -> f32 {
    let w = clamp(omega_rad * DEGREES_PER_RADIAN, 0.0, 180.0);
    if phase == PHASE_GARSTANG1991 {
        var sup = 0.04;
        if w <= 124.0 {
            sup = max(sup, aerosol_phase_value_deg(phase, w));
        }
        if w <= 10.0 {
            sup = max(sup, aerosol_phase_value_deg(phase, 10.000001));
        }
        return sup;
    }
    return aerosol_phase_value_deg(phase, w);
}
