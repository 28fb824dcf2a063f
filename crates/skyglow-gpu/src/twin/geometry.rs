//! The twin of `shaders/geometry.wgsl`: one line of sight against one element (core:
//! `geometry`).

use crate::layout::consts::HORIZON_ZENITH;
use crate::layout::tag;

/// One line of sight against one element (core: `geometry::SightLine`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SightLine {
    /// cos z.
    pub cos_zenith: f32,
    /// A, km.
    pub observer_height_km: f32,
    /// R, km; 0 on a flat Earth.
    pub sphere_radius_km: f32,
    /// l, km.
    pub element_distance_km: f32,
    /// u*, km.
    pub closest_approach_km: f32,
    /// s_min, km.
    pub miss_distance_km: f32,
    /// d(s cos ψ)/du.
    pub rise_per_km: f32,
    /// s cos ψ at u = 0, km.
    pub plane_height_km: f32,
    /// u0, km.
    pub start_km: f32,
    /// Whether the line ever rises above the element's horizon plane.
    pub visible: bool,
}

/// The geometry at one point (core: `geometry::PointGeometry`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PointGeometry {
    /// s, km.
    pub s_km: f32,
    /// h, km.
    pub height_km: f32,
    /// ψ, radians.
    pub psi: f32,
    /// cos ψ.
    pub cos_psi: f32,
    /// ω, radians.
    pub omega: f32,
    /// cos ω.
    pub cos_omega: f32,
}

/// Twin of `SightLine::new`. `earth` is a [`tag`], `sphere_radius_km` ignored on a flat Earth.
pub fn sight_line_new(
    zenith: f32,
    beta: f32,
    distance_km: f32,
    observer_height_km: f32,
    earth: u32,
    sphere_radius_km: f32,
) -> SightLine {
    // HORIZON_ZENITH is the horizon itself (cameras clamp every zenith from f32's π/2 up to it):
    // the line is horizontal there, as the core's at π/2 (whose cosine is 6e-17), not tilted up
    // by its cosine, 7.5e-8.
    let (sin_z, cos_z) = if zenith >= HORIZON_ZENITH {
        (1.0, 0.0)
    } else {
        zenith.sin_cos()
    };
    let (sin_b, cos_b) = beta.sin_cos();
    let v = [sin_z * cos_b, sin_z * sin_b, cos_z];
    let d = distance_km;
    let a = observer_height_km;
    // O − X and the vertical n at X, with X towards +x from O; the y component of O − X is 0.
    let mut ox0 = -d;
    let mut ox2 = a;
    let mut n0 = 0.0;
    let mut n2 = 1.0;
    let mut plane_height_km = a;
    let mut r = 0.0;
    if earth == tag::EARTH_CURVED {
        r = sphere_radius_km;
        let chi = d / r;
        let (sin_chi, cos_chi) = chi.sin_cos();
        let half = (0.5 * chi).sin();
        let sag = 2.0 * r * half * half;
        ox0 = -r * sin_chi;
        ox2 = a + sag;
        n0 = sin_chi;
        n2 = cos_chi;
        plane_height_km = a * cos_chi - sag;
    }
    let closest_approach_km = -(ox0 * v[0] + ox2 * v[2]);
    // (O − X) × v with (O − X)_y = 0: every component is a product or, for A ≥ 0 and cos z ≥ 0,
    // a sum of non-negative terms when looking towards the element, so s_min keeps its relative
    // accuracy even when the line passes close to the element.
    let c0 = -ox2 * v[1];
    let c1 = ox2 * v[0] - ox0 * v[2];
    let c2 = ox0 * v[1];
    let miss_distance_km = (c0 * c0 + c1 * c1 + c2 * c2).sqrt();
    let element_distance_km = (ox0 * ox0 + ox2 * ox2).sqrt();
    let rise_per_km = v[0] * n0 + v[2] * n2;
    let mut start_km = 0.0;
    let mut visible = true;
    if plane_height_km < 0.0 {
        if rise_per_km > 0.0 {
            start_km = -plane_height_km / rise_per_km;
        } else {
            visible = false;
        }
    }
    SightLine {
        cos_zenith: cos_z,
        observer_height_km: a,
        sphere_radius_km: r,
        element_distance_km,
        closest_approach_km,
        miss_distance_km,
        rise_per_km,
        plane_height_km,
        start_km,
        visible,
    }
}

/// Twin of `SightLine::height_km`.
#[inline]
pub fn sight_line_height_km(line: &SightLine, u: f32) -> f32 {
    let a = line.observer_height_km;
    if line.sphere_radius_km <= 0.0 {
        return a + u * line.cos_zenith;
    }
    let r = line.sphere_radius_km;
    let ra = r + a;
    let rise = u * u + 2.0 * u * ra * line.cos_zenith;
    let q2 = ra * ra + rise;
    (a * (2.0 * r + a) + rise) / (q2.sqrt() + r)
}

/// Twin of `SightLine::distance_at_scattering_angle`, given cot ω (computed once in f64).
#[inline]
pub fn sight_line_distance_at_scattering_angle(line: &SightLine, cot_omega: f32) -> f32 {
    line.closest_approach_km - line.miss_distance_km * cot_omega
}

/// Twin of `SightLine::at`, with the offset u − u* given exactly (the fast method knows it as
/// s_min sinh w; recomputing it from u would lose its relative accuracy next to u*).
#[inline]
pub fn sight_line_at_offset(line: &SightLine, u: f32, dx: f32) -> PointGeometry {
    let s = (line.miss_distance_km * line.miss_distance_km + dx * dx).sqrt();
    // s cos ψ is linear in u and zero at u0 when the line starts below the element's horizon
    // plane: measured from u0 it has no cancellation there, and the sample at u0 is exactly on
    // the horizontal (the core computes plane + u·rise, whose sign at u0 is a rounding accident).
    let s_cos_psi = if line.start_km > 0.0 {
        line.rise_per_km * (u - line.start_km)
    } else {
        line.plane_height_km + u * line.rise_per_km
    };
    let s_sin_psi = ((s - s_cos_psi) * (s + s_cos_psi)).max(0.0).sqrt();
    let psi = s_sin_psi.atan2(s_cos_psi);
    let cos_psi = if s > 0.0 { s_cos_psi / s } else { 1.0 };
    let omega = line.miss_distance_km.atan2(-dx);
    let cos_omega = if s > 0.0 { -dx / s } else { 0.0 };
    let height_km = if line.sphere_radius_km <= 0.0 {
        s_cos_psi
    } else {
        sight_line_height_km(line, u)
    };
    PointGeometry {
        s_km: s,
        height_km,
        psi,
        cos_psi,
        omega,
        cos_omega,
    }
}

/// Twin of `SightLine::at`.
#[inline]
pub fn sight_line_at(line: &SightLine, u: f32) -> PointGeometry {
    sight_line_at_offset(line, u, u - line.closest_approach_km)
}
