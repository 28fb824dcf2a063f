//! The twin of `shaders/integrand.wgsl`: the optics along a line of sight and its integrand,
//! tail bound and breakpoints (core: `integrand`).

use super::atmosphere::{
    aerosol_phase_sup_beyond, aerosol_phase_value, emission_intensity_cd,
    emission_max_intensity_cd, rayleigh_phase,
};
use super::common::sort_ascending;
use super::extinction::{curved_column_km, flat_column_km};
use super::geometry::{
    SightLine, sight_line_at_offset, sight_line_distance_at_scattering_angle, sight_line_height_km,
    sight_line_new,
};
use crate::layout::consts::*;
use crate::layout::{
    GpuOptics, HUGE_BOUND, MAX_BREAKPOINTS, UNBOUNDED_KM, kink_cotangents_f64, tag,
};
use skyglow_model::atmosphere::AerosolPhase;

/// Whether the aerosol terms are present (core: `Optics::has_aerosols`).
#[inline]
pub fn optics_has_aerosols(o: &GpuOptics) -> bool {
    o.aerosol_extinction_per_km > 0.0 || o.aerosol_scattering_per_km > 0.0
}

/// Twin of `Optics::columns`: molecular and aerosol columns (km) of a straight path.
pub fn optics_columns(
    o: &GpuOptics,
    start_height_km: f32,
    length_km: f32,
    cos_zenith: f32,
) -> [f32; 2] {
    let aerosols = optics_has_aerosols(o);
    if o.earth == tag::EARTH_FLAT {
        let m = flat_column_km(
            o.molecular_scale_per_km,
            start_height_km,
            length_km,
            cos_zenith,
        );
        let a = if aerosols {
            flat_column_km(
                o.aerosol_scale_per_km,
                start_height_km,
                length_km,
                cos_zenith,
            )
        } else {
            0.0
        };
        [m, a]
    } else {
        let column = |k: f32| {
            curved_column_km(
                k,
                o.sphere_radius_km,
                start_height_km,
                length_km,
                cos_zenith,
                o.column_nodes,
                o.column_max_efolds,
            )
        };
        let m = column(o.molecular_scale_per_km);
        let a = if aerosols {
            column(o.aerosol_scale_per_km)
        } else {
            0.0
        };
        [m, a]
    }
}

/// Twin of `Optics::optical_depth`.
#[inline]
pub fn optics_optical_depth(o: &GpuOptics, molecular_km: f32, aerosol_km: f32) -> f32 {
    o.molecular_per_km * molecular_km + o.aerosol_extinction_per_km * aerosol_km
}

/// Twin of `Optics::double_scattering_factor`.
#[inline]
pub fn optics_double_scattering_factor(o: &GpuOptics, molecular_km: f32, aerosol_km: f32) -> f32 {
    if o.double_scattering == 0 {
        return 1.0;
    }
    1.0 + DOUBLE_SCATTERING_MOLECULAR_WEIGHT * o.molecular_per_km * molecular_km
        + o.aerosol_scattering_per_km * aerosol_km
}

/// Twin of `Optics::scattering`.
#[inline]
pub fn optics_scattering(o: &GpuOptics, height_km: f32, omega: f32, cos_omega: f32) -> f32 {
    let mut value = o.molecular_per_km
        * (-o.molecular_scale_per_km * height_km).exp()
        * rayleigh_phase(cos_omega);
    if o.aerosol_scattering_per_km > 0.0 {
        value += o.aerosol_scattering_per_km
            * (-o.aerosol_scale_per_km * height_km).exp()
            * aerosol_phase_value(o.aerosol_phase, omega);
    }
    value
}

/// The integrand along one line of sight (core: `integrand::LineIntegrand`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineIntegrand {
    /// The geometry.
    pub line: SightLine,
    /// Where the atmosphere ends, km ([`UNBOUNDED_KM`] when it does not).
    pub end_km: f32,
    /// Whether `end_km` is a real end (a flat Earth looking up).
    pub end_bounded: bool,
}

/// Twin of `LineIntegrand::new`.
pub fn line_integrand_new(
    o: &GpuOptics,
    zenith: f32,
    beta: f32,
    distance_km: f32,
    observer_height_km: f32,
) -> LineIntegrand {
    let mut line = sight_line_new(
        zenith,
        beta,
        distance_km,
        observer_height_km,
        o.earth,
        o.sphere_radius_km,
    );
    line.miss_distance_km = line.miss_distance_km.max(MIN_MISS_DISTANCE_KM);
    let mut end_km = UNBOUNDED_KM;
    let mut end_bounded = false;
    if o.earth == tag::EARTH_FLAT && line.cos_zenith > 0.0 {
        let rise = o.flat_top_km - line.observer_height_km;
        end_km = (rise / line.cos_zenith.max(1.0e-30))
            .min(UNBOUNDED_KM)
            .max(line.start_km);
        end_bounded = true;
    }
    LineIntegrand {
        line,
        end_km,
        end_bounded,
    }
}

/// Twin of `LineIntegrand::value`, with u − u* given (see [`sight_line_at_offset`]).
pub fn line_integrand_value_at_offset(o: &GpuOptics, f: &LineIntegrand, u: f32, dx: f32) -> f32 {
    let line = &f.line;
    if !line.visible || u < line.start_km || u > f.end_km {
        return 0.0;
    }
    let p = sight_line_at_offset(line, u, dx);
    let intensity = emission_intensity_cd(o, p.psi, p.cos_psi);
    if intensity <= 0.0 {
        return 0.0;
    }
    let xq = optics_columns(o, 0.0, p.s_km, p.cos_psi);
    let qo = optics_columns(o, line.observer_height_km, u, line.cos_zenith);
    let tau = optics_optical_depth(o, xq[0] + qo[0], xq[1] + qo[1]);
    let ds = optics_double_scattering_factor(o, xq[0], xq[1]);
    let scatter = optics_scattering(o, p.height_km, p.omega, p.cos_omega);
    intensity / (p.s_km * p.s_km) * (-tau).exp() * ds * scatter
}

/// Twin of `LineIntegrand::value`.
#[inline]
pub fn line_integrand_value(o: &GpuOptics, f: &LineIntegrand, u: f32) -> f32 {
    line_integrand_value_at_offset(o, f, u, u - f.line.closest_approach_km)
}

/// Twin of `LineIntegrand::tail_bound` ([`HUGE_BOUND`] where the core says infinity).
pub fn line_integrand_tail_bound(o: &GpuOptics, f: &LineIntegrand, upper_km: f32) -> f32 {
    let line = &f.line;
    if !line.visible || upper_km >= f.end_km {
        return 0.0;
    }
    let gap = upper_km - line.element_distance_km;
    if gap <= 0.0 {
        return HUGE_BOUND;
    }
    let h = sight_line_height_km(line, upper_km);
    let qo = optics_columns(o, line.observer_height_km, upper_km, line.cos_zenith);
    let transmission = (-optics_optical_depth(o, qo[0], qo[1])).exp();
    let omega = line
        .miss_distance_km
        .atan2(line.closest_approach_km - upper_km);
    let scatter_max =
        o.molecular_per_km * (-o.molecular_scale_per_km * h).exp() * RAYLEIGH_PHASE_MAX
            + o.aerosol_scattering_per_km
                * (-o.aerosol_scale_per_km * h).exp()
                * aerosol_phase_sup_beyond(o.aerosol_phase, omega);
    emission_max_intensity_cd(o) * transmission * scatter_max / gap
}

/// cot of the kinks of the phase function `phase` (a [`tag`]), computed in f64 and rounded once.
pub fn kink_cotangents(phase: u32) -> [f32; 2] {
    let p = if phase == tag::PHASE_GARSTANG1991 {
        AerosolPhase::Garstang1991
    } else {
        AerosolPhase::Garstang1986
    };
    let k = kink_cotangents_f64(p);
    [k[0] as f32, k[1] as f32]
}

/// The breakpoints of a line integrand: `points[..count]`, increasing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Breakpoints {
    /// The points, km.
    pub points: [f32; MAX_BREAKPOINTS as usize],
    /// How many are in use.
    pub count: u32,
}

/// Twin of `LineIntegrand::breakpoints`: sorted by insertion, near-duplicates (1e-6 relative,
/// about 8 f32 ulps; the core uses 1e-12 in f64) dropped.
pub fn line_integrand_breakpoints(o: &GpuOptics, f: &LineIntegrand) -> Breakpoints {
    let line = &f.line;
    let start = line.start_km;
    let end = f.end_km;
    let mut raw = [0.0f32; MAX_BREAKPOINTS as usize];
    let mut n = 0usize;
    raw[n] = start;
    n += 1;
    let cot = kink_cotangents(o.aerosol_phase);
    let mut candidates = [0.0f32; 6];
    let mut candidate_count = 3usize;
    candidates[0] = line.closest_approach_km;
    candidates[1] = sight_line_distance_at_scattering_angle(line, cot[0]);
    candidates[2] = sight_line_distance_at_scattering_angle(line, cot[1]);
    if line.rise_per_km != 0.0 {
        candidates[candidate_count] = -line.plane_height_km / line.rise_per_km;
        candidate_count += 1;
    }
    if line.cos_zenith > 1.0e-3 {
        for scale in [1.0 / o.aerosol_scale_per_km, 1.0 / o.molecular_scale_per_km] {
            let rise = scale - line.observer_height_km;
            if rise > 0.0 {
                candidates[candidate_count] = rise / line.cos_zenith;
                candidate_count += 1;
            }
        }
    }
    for &u in candidates.iter().take(candidate_count) {
        if u > start && u < end && u < UNBOUNDED_KM {
            raw[n] = u;
            n += 1;
        }
    }
    if f.end_bounded {
        raw[n] = end;
        n += 1;
    }
    sort_ascending(&mut raw[..n]);
    let mut out = Breakpoints {
        points: [0.0; MAX_BREAKPOINTS as usize],
        count: 0,
    };
    for &v in raw.iter().take(n) {
        if out.count > 0 {
            let last = out.points[out.count as usize - 1];
            if (v - last).abs() <= 1.0e-6 * last.abs().max(1.0e-9) {
                continue;
            }
        }
        out.points[out.count as usize] = v;
        out.count += 1;
    }
    out
}
