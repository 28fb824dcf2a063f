//! The CPU f32 twin of the WGSL: every shader function, under the same name, with the same f32
//! formulation, so that the shaders can be tested against it stage by stage and it can be tested
//! against the core's f64 (the ground truth) on the CPU, without a GPU.
//!
//! Each function names its core twin. Where the WGSL cannot do what the core does (no `expm1`, no
//! infinity, no recursion), the formulation here is the WGSL's, not the core's:
//! * [`one_minus_exp_ratio`] is a Taylor series near 0 instead of `expm1`;
//! * infinite ends are [`UNBOUNDED_KM`] plus a flag, infinite bounds [`HUGE_BOUND`];
//! * the paper sampler's recursion is an explicit stack with the same samples in the same order;
//! * sums are compensated (Kahan), so that thousands of f32 terms stay accurate;
//! * `sinh`, `cosh`, `asinh` are written out so that they never overflow and stay accurate near 0.

use crate::layout::consts::*;
use crate::layout::{
    DISK_CROSSING_NEAR_RADII, DISK_MAX_BREAKPOINTS, DISK_MAX_PIECES, DISK_RIDGE_LADDER_RATIO,
    DISK_RIDGE_LADDER_STEPS, DISK_RIDGE_MAX_HALF_WIDTH, FAST_MAX_DOUBLINGS, GpuCamera, GpuCity,
    GpuMethod, GpuOptics, GpuPixel, HUGE_BOUND, MAX_BREAKPOINTS, PAPER_STACK_SIZE, UNBOUNDED_KM,
    kink_cotangents_f64, tag,
};
use skyglow_model::atmosphere::AerosolPhase;

/// The Gauss–Legendre rules the shaders read (see [`crate::layout::gauss_legendre_table`]).
fn gl_table() -> &'static [[f32; 2]] {
    static TABLE: std::sync::OnceLock<Vec<[f32; 2]>> = std::sync::OnceLock::new();
    TABLE.get_or_init(crate::layout::gauss_legendre_table)
}

/// Node i (in [−1, 1]) and weight of the n-point Gauss–Legendre rule.
#[inline]
pub fn gauss_legendre_node(n: u32, i: u32) -> [f32; 2] {
    gl_table()[(n * (n - 1) / 2 + i) as usize]
}

/// A compensated (Kahan) running sum.
#[derive(Debug, Clone, Copy, Default)]
pub struct KahanSum {
    /// The sum so far.
    pub sum: f32,
    /// The running compensation.
    pub compensation: f32,
}

/// Add `x` to a compensated sum.
#[inline]
pub fn kahan_add(k: &mut KahanSum, x: f32) {
    let y = x - k.compensation;
    let t = k.sum + y;
    k.compensation = (t - k.sum) - y;
    k.sum = t;
}

/// sinh, accurate near 0 and without overflow for |w| ≤ 88.
#[inline]
pub fn sinh_f32(w: f32) -> f32 {
    if w.abs() < 0.5 {
        let w2 = w * w;
        w * (1.0 + w2 * (1.0 / 6.0 + w2 * (1.0 / 120.0 + w2 * (1.0 / 5040.0 + w2 / 362880.0))))
    } else {
        let e = w.abs().min(88.0).exp();
        (0.5 * (e - 1.0 / e)).copysign(w)
    }
}

/// cosh without overflow for |w| ≤ 88.
#[inline]
pub fn cosh_f32(w: f32) -> f32 {
    let e = w.abs().min(88.0).exp();
    0.5 * (e + 1.0 / e)
}

/// asinh, accurate near 0 and without overflow for any finite x.
#[inline]
pub fn asinh_f32(x: f32) -> f32 {
    let a = x.abs();
    let r = if a > 1.0e4 {
        (2.0 * a).ln()
    } else if a < 0.5 {
        // asinh a = 2 asinh(y) with y = sinh(w/2) = a / sqrt(2 + 2 sqrt(1 + a²)) ≤ 0.243, then the
        // series y − y³/6 + 3y⁵/40 − 15y⁷/336 + 105y⁹/3456 − 945y¹¹/42240 (next term < 1e-9 y).
        let y = a / (2.0 + 2.0 * (1.0 + a * a).sqrt()).sqrt();
        let y2 = y * y;
        2.0 * y
            * (1.0
                + y2 * (-1.0 / 6.0
                    + y2 * (3.0 / 40.0
                        + y2 * (-15.0 / 336.0 + y2 * (105.0 / 3456.0 + y2 * (-945.0 / 42240.0))))))
    } else {
        (a + (a * a + 1.0).sqrt()).ln()
    };
    r.copysign(x)
}

/// Sort `values` ascending in place: an insertion sort by adjacent swaps, the shaders' form (the
/// form that keeps the value aside was miscompiled on Mesa's OpenGL path).
pub fn sort_ascending(values: &mut [f32]) {
    for i in 1..values.len() {
        for j in (1..=i).rev() {
            let (a, b) = (values[j - 1], values[j]);
            if a <= b {
                break;
            }
            values[j - 1] = b;
            values[j] = a;
        }
    }
}

/// Wrap an angle to [−π, π] (core: `sky::wrap_angle`).
#[inline]
pub fn wrap_angle(angle: f32) -> f32 {
    let shifted = angle + PI;
    let a = shifted - TAU * (shifted / TAU).floor() - PI;
    if a < -PI {
        a + TAU
    } else if a > PI {
        a - TAU
    } else {
        a
    }
}

// ---------------------------------------------------------------------------------------------
// geometry.rs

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

// ---------------------------------------------------------------------------------------------
// extinction.rs

/// Twin of `extinction::one_minus_exp_ratio`: g(x) = (1 − e^{−x})/x, by its Taylor series where
/// 1 − e^{−x} would cancel (|x| < 0.5; the first dropped term is below 6e-10) and directly beyond.
#[inline]
pub fn one_minus_exp_ratio(x: f32) -> f32 {
    if x.abs() < 0.5 {
        // Σ (−x)^n / (n+1)!, n = 0..8, by Horner.
        1.0 - x
            * (1.0 / 2.0
                - x * (1.0 / 6.0
                    - x * (1.0 / 24.0
                        - x * (1.0 / 120.0
                            - x * (1.0 / 720.0
                                - x * (1.0 / 5040.0 - x * (1.0 / 40320.0 - x / 362880.0)))))))
    } else {
        (1.0 - (-x).exp()) / x
    }
}

/// Twin of `extinction::flat_column_km`.
#[inline]
pub fn flat_column_km(k: f32, start_height_km: f32, length_km: f32, cos_zenith: f32) -> f32 {
    (-k * start_height_km).exp() * length_km * one_minus_exp_ratio(k * length_km * cos_zenith)
}

/// The integrand of [`curved_column_km`] in w (core: its `factor` closure, with k multiplied
/// through): e^{−w²} · 2w (k r0 + w²) / √((w² + w_c²) (w² + k r0 (1 + sin ζ))), given k r0, w_c²
/// and k r0 (1 + sin ζ).
#[inline]
pub fn curved_column_factor(k_r0: f32, w_branch_sq: f32, k_far_radius: f32, w: f32) -> f32 {
    let y = w * w;
    (-y).exp() * 2.0 * w * (k_r0 + y) / ((y + w_branch_sq) * (y + k_far_radius)).sqrt()
}

/// Twin of `extinction::curved_column_km`: the column integrated over height, by the substitution
/// w² = k (h − h0), up to `max_efolds` e-folds, with the core's panels: one `nodes`-point
/// Gauss–Legendre rule over [0, W] when the branch point w_c = √(k r0 μ² / (1 + sin ζ)) is at or
/// beyond W/2 or below 1e-10 W; otherwise `nodes` points over [0, 2 w_c] and then panels growing
/// fourfold to W with ⌈nodes/2⌉ points each (at most 17 of them: 4¹⁷ · 2e-10 > 1).
pub fn curved_column_km(
    k: f32,
    sphere_radius_km: f32,
    start_height_km: f32,
    length_km: f32,
    cos_zenith: f32,
    nodes: u32,
    max_efolds: f32,
) -> f32 {
    if length_km <= 0.0 {
        return 0.0;
    }
    let r0 = sphere_radius_km + start_height_km;
    let mu = cos_zenith.clamp(0.0, 1.0);
    let sin_zeta = (1.0 - mu * mu).sqrt();
    let l = length_km;
    // Height gained over the path, without cancellation.
    let q2 = r0 * r0 + l * l + 2.0 * l * r0 * mu;
    let rise = (l * l + 2.0 * l * r0 * mu) / (q2.sqrt() + r0);
    let w_end = (k * rise).min(max_efolds).sqrt();
    // w_c² = k r0 (1 − sin ζ), without cancellation.
    let w_branch_sq = k * r0 * mu * mu / (1.0 + sin_zeta);
    let (k_r0, k_far_radius) = (k * r0, k * r0 * (1.0 + sin_zeta));
    let w_branch = w_branch_sq.sqrt();
    let single = w_branch >= 0.5 * w_end || w_branch < 1.0e-10 * w_end;
    // The first panel: the whole range, or [0, 2 w_c].
    let first_end = if single { w_end } else { 2.0 * w_branch };
    let half = 0.5 * first_end;
    let mut panel = 0.0f32;
    for i in 0..nodes {
        let [x, wt] = gauss_legendre_node(nodes, i);
        panel += wt * curved_column_factor(k_r0, w_branch_sq, k_far_radius, half + half * x);
    }
    let mut integral = panel * half;
    // The graded panels (none when `single`: then first_end = w_end).
    let graded = nodes.div_ceil(2);
    let mut lower = first_end;
    while lower < w_end {
        let upper = (4.0 * lower).min(w_end);
        let half = 0.5 * (upper - lower);
        let mid = 0.5 * (lower + upper);
        let mut panel = 0.0f32;
        for i in 0..graded {
            let [x, wt] = gauss_legendre_node(graded, i);
            panel += wt * curved_column_factor(k_r0, w_branch_sq, k_far_radius, mid + half * x);
        }
        integral += panel * half;
        lower = upper;
    }
    (-k * start_height_km).exp() * integral / k
}

// ---------------------------------------------------------------------------------------------
// emission.rs and atmosphere.rs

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

// ---------------------------------------------------------------------------------------------
// integrand.rs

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

// ---------------------------------------------------------------------------------------------
// methods

/// A line integral and the integrand evaluations it took (core: `quadrature::Integral`).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LineResult {
    /// The integral, cd km⁻².
    pub value: f32,
    /// Integrand evaluations.
    pub evaluations: u32,
    /// How many line integrals in this result stopped before their sampler's natural end: on
    /// lavapipe, whose shaders stop every loop after 65535 iterations per invocation, a sign that
    /// the result is wrong. Always 0 on the CPU.
    pub incomplete: u32,
}

/// Twin of `methods::uniform::line_integral`; `distance_km` is the element's D.
pub fn uniform_line_integral(
    o: &GpuOptics,
    f: &LineIntegrand,
    distance_km: f32,
    m: &GpuMethod,
) -> LineResult {
    let line = &f.line;
    if !line.visible || m.uniform_samples < 2 {
        return LineResult::default();
    }
    let n = m.uniform_samples;
    let step = if m.uniform_spread != 0 {
        // Spread evenly to the paper sampler's end (its fields hold that rule for `uniform`).
        let u_end = paper_range_end(f, distance_km, m);
        if u_end <= line.start_km {
            return LineResult::default();
        }
        (u_end - line.start_km) / (n - 1) as f32
    } else {
        distance_km.max(1.0e-6) * m.uniform_spacing_fraction
    };
    let mut sum = KahanSum::default();
    let mut i = 0u32;
    while i < n {
        let weight = if i == 0 || i == n - 1 { 0.5 } else { 1.0 };
        kahan_add(
            &mut sum,
            weight * line_integrand_value(o, f, line.start_km + i as f32 * step),
        );
        i += 1;
    }
    LineResult {
        value: sum.sum * step,
        evaluations: n,
        incomplete: u32::from(i != n),
    }
}

/// Twin of the paper sampler's `range_end`.
pub fn paper_range_end(f: &LineIntegrand, distance_km: f32, m: &GpuMethod) -> f32 {
    let line = &f.line;
    let end = if m.paper_upper_end == tag::UPPER_END_DISTANCE {
        m.paper_upper_end_value * distance_km
    } else {
        let h = m.paper_upper_end_value;
        let a = line.observer_height_km;
        let cz = line.cos_zenith;
        if line.sphere_radius_km <= 0.0 {
            if cz > 0.0 {
                ((h - a) / cz.max(1.0e-30)).min(UNBOUNDED_KM)
            } else {
                UNBOUNDED_KM
            }
        } else {
            let r = line.sphere_radius_km;
            let ra = r + a;
            let rhs = (h - a) * (2.0 * r + h + a);
            if rhs <= 0.0 {
                0.0
            } else {
                rhs / (ra * cz + (ra * ra * cz * cz + rhs).sqrt())
            }
        }
    };
    end.min(m.paper_max_path_km)
}

/// The integral of an interval whose midpoint value `fm` did not split it: two trapezoids, or, in
/// the literal reading (`paper_midpoint_kept` 0), the ends' trapezoid (core: `Sampler::interval`).
pub fn paper_unsplit_integral(iv: &PaperInterval, fm: f32, m: &GpuMethod) -> f32 {
    if m.paper_midpoint_kept != 0 {
        0.25 * (iv.b - iv.a) * (iv.fa + 2.0 * fm + iv.fb)
    } else {
        0.5 * (iv.b - iv.a) * (iv.fa + iv.fb)
    }
}

/// The smallest midpoint value the paper sampler refines on (cd km⁻³): see `paper_line_integral`.
pub const PAPER_MIN_VALUE: f32 = 1.0e-30;

/// One pending interval of the paper sampler: [a, b] with its end values and depth.
#[derive(Debug, Clone, Copy, Default)]
pub struct PaperInterval {
    /// Left end, km.
    pub a: f32,
    /// Right end, km.
    pub b: f32,
    /// F(a).
    pub fa: f32,
    /// F(b).
    pub fb: f32,
    /// Halvings from the initial interval.
    pub depth: u32,
}

/// Twin of `methods::paper::line_integral`. The core's loop over initial intervals and its
/// recursion (`Sampler::interval`) become one loop with an explicit stack and one evaluation per
/// step: the end of the next initial interval when the stack is empty, else the midpoint of the
/// interval on top (left halves first). The samples are the core's, in the core's order, and the
/// sum is the core's trapezoids, left to right; one call site of the integrand keeps the shader
/// small.
pub fn paper_line_integral(
    o: &GpuOptics,
    f: &LineIntegrand,
    zenith: f32,
    beta: f32,
    distance_km: f32,
    m: &GpuMethod,
) -> LineResult {
    let line = &f.line;
    if !line.visible {
        return LineResult::default();
    }
    let start = line.start_km;
    let end = paper_range_end(f, distance_km, m);
    if end <= start {
        return LineResult::default();
    }
    let d = distance_km.max(1.0e-6);
    let nominal = d * m.paper_interval_fraction;
    let count = ((end - start) / nominal)
        .ceil()
        .clamp(1.0, m.paper_max_initial_intervals.max(1) as f32) as u32;
    let step = (end - start) / count as f32;
    let horizon = m.paper_horizon_rule != 0
        && zenith > m.paper_horizon_zenith_rad
        && beta.abs() < m.paper_horizon_beta_rad;
    let forced_min_length = if horizon { 0.5 * nominal } else { -1.0 };
    let closest = line.closest_approach_km;
    let mut stack = [PaperInterval::default(); PAPER_STACK_SIZE as usize];
    let mut top = 0usize;
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    // The next initial point to evaluate (0 = the start), and the last one evaluated.
    let mut next_end = 0u32;
    let mut a = start;
    let mut fa = 0.0f32;
    // The WGSL sets its `finished` where this loop breaks: a loop cut short by a driver's budget
    // ends without it.
    let finished = loop {
        let u;
        let midpoint = top > 0;
        if midpoint {
            let iv = stack[top - 1];
            if iv.depth >= m.paper_max_depth {
                kahan_add(&mut total, 0.5 * (iv.b - iv.a) * (iv.fa + iv.fb));
                top -= 1;
                continue;
            }
            u = 0.5 * (iv.a + iv.b);
        } else if next_end <= count {
            u = if next_end == 0 {
                start
            } else if next_end == count {
                end
            } else {
                start + next_end as f32 * step
            };
        } else {
            break true;
        }
        let fu = line_integrand_value(o, f, u);
        evaluations += 1;
        if midpoint {
            top -= 1;
            let iv = stack[top];
            let forced = forced_min_length >= 0.0
                && iv.b - iv.a >= forced_min_length
                && iv.a <= closest
                && closest <= iv.b;
            let interpolation = 0.5 * (iv.fa + iv.fb);
            // The core tests fm > 0; in f32 a line dimmed below 1e-30 cd km⁻³ (far below anything
            // visible) reaches the end of the f32 range, where zeros at the ends and a tiny
            // midpoint would split every interval to the last depth.
            let test =
                fu > PAPER_MIN_VALUE && fu - interpolation >= m.paper_threshold * interpolation;
            if forced || test {
                // Right half below the left, so that the left half is taken next.
                stack[top] = PaperInterval {
                    a: u,
                    b: iv.b,
                    fa: fu,
                    fb: iv.fb,
                    depth: iv.depth + 1,
                };
                stack[top + 1] = PaperInterval {
                    a: iv.a,
                    b: u,
                    fa: iv.fa,
                    fb: fu,
                    depth: iv.depth + 1,
                };
                top += 2;
            } else {
                kahan_add(&mut total, paper_unsplit_integral(&iv, fu, m));
            }
        } else {
            if next_end > 0 {
                stack[0] = PaperInterval {
                    a,
                    b: u,
                    fa,
                    fb: fu,
                    depth: 0,
                };
                top = 1;
            }
            a = u;
            fa = fu;
            next_end += 1;
        }
    };
    LineResult {
        value: total.sum,
        evaluations,
        incomplete: u32::from(!finished),
    }
}

/// One panel [wa, wb] of the fast method in w (u = u* + s_min sinh w), cut into pieces no wider
/// than the rule's widest; adds to `total` and returns the evaluations (core: the `panel` closure
/// of `fast::direct_line_integral`).
pub fn fast_panel(
    o: &GpuOptics,
    f: &LineIntegrand,
    m: &GpuMethod,
    wa: f32,
    wb: f32,
    total: &mut KahanSum,
) -> u32 {
    let centre = f.line.closest_approach_km;
    let scale = f.line.miss_distance_km;
    let pieces = ((wb - wa) / m.fast_max_panel_width).ceil().max(1.0) as u32;
    let width = (wb - wa) / pieces as f32;
    for k in 0..pieces {
        let a = wa + k as f32 * width;
        let half = 0.5 * width;
        let mid = a + half;
        let mut piece = 0.0f32;
        for i in 0..m.fast_nodes {
            let [x, wt] = gauss_legendre_node(m.fast_nodes, i);
            let w = mid + half * x;
            let dx = scale * sinh_f32(w);
            let u = centre + dx;
            piece += wt * line_integrand_value_at_offset(o, f, u, dx) * scale * cosh_f32(w);
        }
        kahan_add(total, piece * half);
    }
    pieces * m.fast_nodes
}

/// w of the point u (the inverse of u = u* + s_min sinh w).
#[inline]
pub fn fast_to_w(f: &LineIntegrand, u: f32) -> f32 {
    asinh_f32((u - f.line.closest_approach_km) / f.line.miss_distance_km)
}

/// The first far point of the fast method (core: `first_far` in `fast::direct_line_integral`):
/// the end of a bounded atmosphere, else past every breakpoint and beyond the element, where the
/// tail bound starts to work.
pub fn fast_first_far(f: &LineIntegrand, points: &Breakpoints) -> f32 {
    if f.end_bounded {
        return f.end_km;
    }
    let line = &f.line;
    let last = points.points[points.count as usize - 1];
    last.max(line.start_km + 1.0)
        .max(2.0 * line.element_distance_km + 1.0)
}

/// A walk over the breakpoints merged with the geometric ladder from the start (core: the list
/// `LineIntegrand::breakpoints_with_ladder(upper, ratio)`), one point at a time: two increasing
/// sequences merged without storing the ladder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Ladder {
    /// The breakpoints, increasing.
    pub points: Breakpoints,
    /// The next breakpoint not yet merged.
    pub next_breakpoint: u32,
    /// The next rung is at `start + step`.
    pub step: f32,
    /// Each step is this many times the last.
    pub ratio: f32,
    /// Where the line starts (the first point), km.
    pub start: f32,
    /// The last point of the list, km.
    pub upper: f32,
    /// The point last walked to, km.
    pub last: f32,
    /// Whether `upper` has been reached.
    pub done: bool,
}

/// Twin of the start of `LineIntegrand::breakpoints_with_ladder`: the walk stands on the first
/// breakpoint (the start), its first rung 0.1 km or a tenth of the distance to the element after
/// it (at least 0.1 m).
pub fn line_integrand_ladder(
    f: &LineIntegrand,
    points: &Breakpoints,
    upper: f32,
    ratio: f32,
) -> Ladder {
    let start = f.line.start_km;
    Ladder {
        points: *points,
        next_breakpoint: 1,
        step: (0.1 * f.line.element_distance_km).clamp(1.0e-4, 0.1),
        ratio: ratio.max(1.1),
        start,
        upper,
        last: start,
        done: start >= upper,
    }
}

/// One step of the walk (core: the merge, sort and dedup of `breakpoints_with_ladder`): to the
/// smaller of the next breakpoint and the next rung (past both when they are equal), or to
/// `upper` once both are beyond it. Returns whether that is a new point, that is, not within the
/// breakpoints' 1e-6 (relative) of the last one; then it is `ladder.last`.
pub fn ladder_next(ladder: &mut Ladder) -> bool {
    let upper = ladder.upper;
    let mut breakpoint = upper;
    if ladder.next_breakpoint < ladder.points.count {
        breakpoint = ladder.points.points[ladder.next_breakpoint as usize].min(upper);
    }
    let rung = ladder.start + ladder.step;
    let v = breakpoint.min(rung.min(upper));
    if ladder.next_breakpoint < ladder.points.count
        && ladder.points.points[ladder.next_breakpoint as usize] <= v
    {
        ladder.next_breakpoint += 1;
    }
    if rung <= v {
        ladder.step *= ladder.ratio;
    }
    if v >= upper {
        ladder.done = true;
    }
    let last = ladder.last;
    if (v - last).abs() <= 1.0e-6 * last.abs().max(1.0e-9) {
        return false;
    }
    ladder.last = v;
    true
}

/// Twin of `methods::fast::direct_line_integral`: the panels between the points of the
/// breakpoints merged with the ladder up to the first far point, then (for an unbounded
/// atmosphere) the doublings until the tail bound is met, all through one loop with one panel
/// call, so that the shader has one copy of the integrand.
pub fn fast_direct_line_integral(o: &GpuOptics, f: &LineIntegrand, m: &GpuMethod) -> LineResult {
    let line = &f.line;
    if !line.visible {
        return LineResult::default();
    }
    let points = line_integrand_breakpoints(o, f);
    let first_far = fast_first_far(f, &points);
    let mut ladder = line_integrand_ladder(f, &points, first_far, m.fast_ladder_ratio);
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut doublings = 0u32;
    let mut upper = first_far;
    let finished = loop {
        let (ua, ub);
        if !ladder.done {
            let lower = ladder.last;
            if !ladder_next(&mut ladder) {
                continue;
            }
            ua = lower;
            ub = ladder.last;
        } else if f.end_bounded {
            break true;
        } else {
            if doublings >= FAST_MAX_DOUBLINGS
                || line_integrand_tail_bound(o, f, upper) <= m.fast_tail_fraction * total.sum.abs()
            {
                break true;
            }
            doublings += 1;
            ua = upper;
            ub = 2.0 * upper;
            upper = ub;
        }
        evaluations += fast_panel(o, f, m, fast_to_w(f, ua), fast_to_w(f, ub), &mut total);
    };
    LineResult {
        value: total.sum,
        evaluations,
        incomplete: u32::from(!finished),
    }
}

/// Twin of `methods::line_integral` for one element at (distance, relative azimuth `beta`).
pub fn method_line_integral(
    o: &GpuOptics,
    zenith: f32,
    beta: f32,
    distance_km: f32,
    observer_height_km: f32,
    m: &GpuMethod,
) -> LineResult {
    let f = line_integrand_new(o, zenith, beta, distance_km, observer_height_km);
    if m.kind == tag::METHOD_PAPER {
        paper_line_integral(o, &f, zenith, beta, distance_km, m)
    } else if m.kind == tag::METHOD_FAST {
        fast_direct_line_integral(o, &f, m)
    } else {
        uniform_line_integral(o, &f, distance_km, m)
    }
}

// ---------------------------------------------------------------------------------------------
// disk.rs

/// Breakpoints of the disk's outer variable (core: `Disk::outer`): τ outside, α inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskOuter {
    /// Whether the observer is outside the disk (the variable is τ).
    pub outside: bool,
    /// The breakpoints, increasing: `points[..count]`.
    pub points: [f32; DISK_MAX_BREAKPOINTS as usize],
    /// How many.
    pub count: u32,
}

/// Twin of `disk::ridge_half_width`.
pub fn disk_ridge_half_width(zenith: f32) -> f32 {
    4.0 * zenith.cos().abs()
}

/// Twin of `disk::ridge_offsets`: the half-width of ladder slot `k` beside a ridge of half-width
/// `ridge` (`disk_ridge_half_width`; slot 0: the ridge's own), or none where core has none;
/// `near_crossing`: the line of sight rises through the disk's ground near it (core:
/// `disk::azimuth_offsets`), where slot 0 is the ridge's or the widest step and every step is kept.
pub fn disk_ridge_offset(ridge: f32, k: u32, near_crossing: bool) -> Option<f32> {
    let width = DISK_RIDGE_MAX_HALF_WIDTH / DISK_RIDGE_LADDER_RATIO.powi(k as i32);
    if near_crossing {
        return Some(if k == 0 {
            ridge.min(DISK_RIDGE_MAX_HALF_WIDTH)
        } else {
            width
        });
    }
    if ridge >= DISK_RIDGE_MAX_HALF_WIDTH {
        return None;
    }
    if k == 0 {
        return Some(ridge);
    }
    (width > ridge).then_some(width)
}

/// The disk's breakpoints sorted in place: WGSL needs a second [`sort_ascending`] for their longer
/// array.
pub fn sort_disk_breakpoints(values: &mut [f32]) {
    sort_ascending(values);
}

/// Twin of `geometry::ground_crossing`: where the line of sight rises through the ground of a city
/// above the observer, [distance, sine of the elevation there], or none.
pub fn ground_crossing(zenith: f32, observer_height_km: f32, o: &GpuOptics) -> Option<[f32; 2]> {
    let a = observer_height_km;
    if a >= 0.0 || zenith > FRAC_PI_2 {
        return None;
    }
    let (sin_z, cos_z) = if zenith >= HORIZON_ZENITH {
        (1.0, 0.0)
    } else {
        zenith.sin_cos()
    };
    let (distance_km, sin_elevation) = if o.earth == tag::EARTH_CURVED {
        let r = o.sphere_radius_km;
        let ra = r + a;
        let q = a * (2.0 * r + a);
        let b = ra * cos_z;
        let u = -q / (b + (b * b - q).sqrt());
        (r * (u * sin_z).atan2(ra + u * cos_z), (u + b) / r)
    } else {
        (-a * sin_z / cos_z, cos_z)
    };
    (distance_km.is_finite() && sin_elevation > 0.0).then_some([distance_km, sin_elevation])
}

/// Twin of `Disk::crossing_near` for `city` (a disk) at (zenith, relative azimuth `beta`).
pub fn disk_crossing(city: &GpuCity, zenith: f32, beta: f32) -> Option<[f32; 2]> {
    let (d, r) = (city.distance_km, city.disk_radius_km);
    ground_crossing(zenith, city.observer_height_km, &city.optics).filter(|c| {
        let rho = c[0];
        let half = (0.5 * beta).sin();
        let from_centre_sq = (rho - d) * (rho - d) + 4.0 * rho * d * half * half;
        from_centre_sq < (DISK_CROSSING_NEAR_RADII * r).powi(2)
    })
}

/// asinh as WGSL computes it here (odd, so that large negative arguments keep their precision).
pub fn asinh_odd(x: f32) -> f32 {
    let m = x.abs();
    (m + (m * m + 1.0).sqrt()).ln().copysign(x)
}

/// Twin of `disk::Radial`: node `j` of radial piece `k` of the chord [ρ1, ρ2] at element azimuth
/// α, [ρ, its weight with the map's derivative], or none for an unused piece.
#[allow(clippy::too_many_arguments)]
pub fn disk_radial_node(
    rho1: f32,
    rho2: f32,
    alpha: f32,
    beta: f32,
    crossing: Option<[f32; 2]>,
    n: u32,
    k: u32,
    j: u32,
) -> Option<[f32; 2]> {
    let plain = (k == 0).then(|| disk_clustered_node(rho1, rho2, n, j));
    let Some([distance_km, sin_elevation]) = crossing else {
        return plain;
    };
    let (sin_d, cos_d) = wrap_angle(beta - alpha).sin_cos();
    if cos_d <= 0.0 {
        return plain;
    }
    // The GPU's elements have the point cities' floor (1 mm, `MIN_MISS_DISTANCE_KM`).
    let centre_km = distance_km * cos_d;
    let near_km = (distance_km * sin_d.abs()).max(MIN_MISS_DISTANCE_KM);
    let beyond_km = near_km / sin_elevation;
    let span = |width: f32| {
        [
            asinh_odd((rho1 - centre_km) / width),
            asinh_odd((rho2 - centre_km) / width),
        ]
    };
    let half = |[a, b]: [f32; 2]| {
        let mid = 0.5 * (a + b);
        if k == 0 { [a, mid] } else { [mid, b] }
    };
    let (width, [a, b]) = if centre_km <= rho1 {
        (beyond_km, half(span(beyond_km)))
    } else if centre_km >= rho2 {
        (near_km, half(span(near_km)))
    } else if k == 0 {
        (near_km, [span(near_km)[0], 0.0])
    } else {
        (beyond_km, [0.0, span(beyond_km)[1]])
    };
    let [s, weight_s] = disk_clustered_node(a, b, n, j);
    Some([
        (centre_km + width * s.sinh()).max(0.0),
        weight_s * width * s.cosh(),
    ])
}

/// How many radial pieces a disk city's chords have: two for a city above the observer (the
/// crossing's, [`disk_radial_node`]), else one.
pub fn disk_radial_pieces(city: &GpuCity) -> u32 {
    if city.observer_height_km < 0.0 { 2 } else { 1 }
}

/// Twin of `Disk::outer`; `near_crossing` as `Disk::crossing_near` found.
pub fn disk_outer(
    centre_distance_km: f32,
    radius_km: f32,
    beta: f32,
    zenith: f32,
    near_crossing: bool,
) -> DiskOuter {
    let (d, r) = (centre_distance_km, radius_km);
    let ridge = disk_ridge_half_width(zenith);
    let mut raw = [0.0f32; DISK_MAX_BREAKPOINTS as usize];
    let mut n = 0usize;
    let mut push = |v: f32, limit: f32| {
        if v.abs() <= limit {
            raw[n] = v;
            n += 1;
        }
    };
    let outside = d >= r;
    if outside {
        push(-FRAC_PI_2, FRAC_PI_2);
        push(0.0, FRAC_PI_2);
        push(FRAC_PI_2, FRAC_PI_2);
        let s = d * beta.sin() / r;
        if beta.cos() > 0.0 && s.abs() < 1.0 {
            let crossing = s.asin();
            push(crossing, FRAC_PI_2);
            let dtau_dalpha = beta.cos() * d / (r * crossing.cos()).max(1e-12);
            for k in 0..=DISK_RIDGE_LADDER_STEPS {
                if let Some(width) = disk_ridge_offset(ridge, k, near_crossing) {
                    push(crossing - width * dtau_dalpha, FRAC_PI_2);
                    push(crossing + width * dtau_dalpha, FRAC_PI_2);
                }
            }
        }
    } else {
        push(-PI, PI);
        push(-FRAC_PI_2, PI);
        push(0.0, PI);
        push(FRAC_PI_2, PI);
        push(PI, PI);
        let b = wrap_angle(beta);
        push(b, PI);
        for k in 0..=DISK_RIDGE_LADDER_STEPS {
            if let Some(width) = disk_ridge_offset(ridge, k, near_crossing) {
                push(b - width, PI);
                push(b + width, PI);
            }
        }
    }
    sort_disk_breakpoints(&mut raw[..n]);
    let mut out = DiskOuter {
        outside,
        points: [0.0; DISK_MAX_BREAKPOINTS as usize],
        count: 0,
    };
    for &v in raw.iter().take(n) {
        if out.count > 0 && out.points[out.count as usize - 1] == v {
            continue;
        }
        out.points[out.count as usize] = v;
        out.count += 1;
    }
    out
}

/// One chord of the disk (core: `Disk::chord`): α, dα/dt, ρ1, ρ2.
pub fn disk_chord(centre_distance_km: f32, radius_km: f32, outside: bool, t: f32) -> [f32; 4] {
    let (d, r) = (centre_distance_km, radius_km);
    if outside {
        let sin_alpha = (r / d) * t.sin();
        let alpha = sin_alpha.clamp(-1.0, 1.0).asin();
        let cos_alpha = alpha.cos();
        let half_chord = r * t.cos();
        let dalpha = if cos_alpha > 0.0 {
            (r / d) * t.cos() / cos_alpha
        } else {
            0.0
        };
        let mid = d * cos_alpha;
        [alpha, dalpha, (mid - half_chord).max(0.0), mid + half_chord]
    } else {
        let (s, c) = t.sin_cos();
        let edge = d * c + (r * r - d * d * s * s).max(0.0).sqrt();
        [t, 1.0, 0.0, edge]
    }
}

/// The element one item integrates (a point city's centre, or one element of a disk city), and
/// its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CityElement {
    /// Whether the item has an element (unused disk slots have none).
    pub in_use: bool,
    /// Ground distance of the element, km.
    pub distance_km: f32,
    /// Relative azimuth of the line of sight against the element, radians.
    pub beta: f32,
    /// The element's weight in the city's integral.
    pub weight: f32,
}

/// Node `i` of the n-point rule on [a, b] after core's clustering map x = a + (b − a)(3s² − 2s³)
/// (core: `disk::clustered`): the point and its weight, the map's derivative included.
pub fn disk_clustered_node(a: f32, b: f32, n: u32, i: u32) -> [f32; 2] {
    let [x, w] = gauss_legendre_node(n, i);
    let span = b - a;
    let s = 0.5 + 0.5 * x;
    [
        a + span * s * s * (3.0 - 2.0 * s),
        0.5 * w * span * 6.0 * s * (1.0 - s),
    ]
}

/// One element of `Disk::integrate_fixed`: piece `p` of the outer variable, its azimuth node `i`,
/// radial piece `k` and radial node `j`, with its whole weight (both clustered rules, dα/dt, ρ and 1/(π R_c²)), so that the
/// disk integral is the plain sum of its weighted elements.
#[allow(clippy::too_many_arguments)]
pub fn disk_element(
    city: &GpuCity,
    beta: f32,
    crossing: Option<[f32; 2]>,
    outer: &DiskOuter,
    [p, i, k, j]: [u32; 4],
    m: &GpuMethod,
) -> CityElement {
    let none = CityElement {
        in_use: false,
        distance_km: 0.0,
        beta: 0.0,
        weight: 0.0,
    };
    if p + 1 >= outer.count {
        return none;
    }
    let (d, r) = (city.distance_km, city.disk_radius_km);
    let (t0, t1) = (outer.points[p as usize], outer.points[p as usize + 1]);
    let [t, weight_t] = disk_clustered_node(t0, t1, m.disk_azimuth_nodes, i);
    let [alpha, dalpha, rho1, rho2] = disk_chord(d, r, outer.outside, t);
    if dalpha == 0.0 || rho2 <= rho1 {
        return none;
    }
    let Some([rho, weight_rho]) =
        disk_radial_node(rho1, rho2, alpha, beta, crossing, m.disk_radial_nodes, k, j)
    else {
        return none;
    };
    CityElement {
        in_use: true,
        distance_km: rho,
        beta: wrap_angle(beta - alpha),
        weight: weight_t * weight_rho * dalpha * rho / (PI * r * r),
    }
}

/// How many items (line integrals) a city takes per pixel: 1 for a point, and for a disk every
/// element of [`DISK_MAX_PIECES`] pieces, used or not, so that items have fixed slots.
pub fn city_item_count(city: &GpuCity, m: &GpuMethod) -> u32 {
    if city.disk_radius_km > 0.0 {
        DISK_MAX_PIECES * m.disk_azimuth_nodes * m.disk_radial_nodes * disk_radial_pieces(city)
    } else {
        1
    }
}

/// The element of item `item` of `city`, at relative azimuth `beta`.
pub fn city_element(
    city: &GpuCity,
    zenith: f32,
    beta: f32,
    item: u32,
    m: &GpuMethod,
) -> CityElement {
    if city.disk_radius_km <= 0.0 {
        return CityElement {
            in_use: item == 0,
            distance_km: city.distance_km,
            beta,
            weight: 1.0,
        };
    }
    let radial_slots = m.disk_radial_nodes * disk_radial_pieces(city);
    let per_piece = m.disk_azimuth_nodes * radial_slots;
    let p = item / per_piece;
    let i = (item % per_piece) / radial_slots;
    let k = (item % radial_slots) / m.disk_radial_nodes;
    let j = item % m.disk_radial_nodes;
    let crossing = disk_crossing(city, zenith, beta);
    let (d, r) = (city.distance_km, city.disk_radius_km);
    let outer = disk_outer(d, r, beta, zenith, crossing.is_some());
    disk_element(city, beta, crossing, &outer, [p, i, k, j], m)
}

/// Item `item` of `city` at (zenith, relative azimuth `beta`): its line integral times its
/// weight. The city's integral is the sum of its items in order.
pub fn city_item(city: &GpuCity, zenith: f32, beta: f32, item: u32, m: &GpuMethod) -> LineResult {
    let e = city_element(city, zenith, beta, item, m);
    if !e.in_use || zenith > FRAC_PI_2 {
        return LineResult::default();
    }
    let line = method_line_integral(
        &city.optics,
        zenith,
        e.beta,
        e.distance_km,
        city.observer_height_km,
        m,
    );
    LineResult {
        value: line.value * e.weight,
        evaluations: line.evaluations,
        incomplete: line.incomplete,
    }
}

/// Twin of `Disk::integrate_fixed` with the element integral of the city's method: the sum of
/// its elements, in the render's order.
pub fn disk_integrate_fixed(city: &GpuCity, zenith: f32, beta: f32, m: &GpuMethod) -> LineResult {
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut incomplete = 0u32;
    for item in 0..city_item_count(city, m) {
        let e = city_item(city, zenith, beta, item, m);
        kahan_add(&mut total, e.value);
        evaluations = saturating_add(evaluations, e.evaluations);
        incomplete += e.incomplete;
    }
    LineResult {
        value: total.sum,
        evaluations,
        incomplete,
    }
}

// ---------------------------------------------------------------------------------------------
// sky.rs and camera.rs

/// Twin of `PreparedCity::integral`, for a direction above the horizon: the sum of the city's
/// items in order (for a disk, `Disk::integrate_fixed`).
pub fn prepared_city_integral(
    city: &GpuCity,
    zenith: f32,
    azimuth: f32,
    m: &GpuMethod,
) -> LineResult {
    let beta = wrap_angle(azimuth - city.azimuth_rad);
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut incomplete = 0u32;
    for item in 0..city_item_count(city, m) {
        let r = city_item(city, zenith, beta, item, m);
        kahan_add(&mut total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    LineResult {
        value: total.sum,
        evaluations,
        incomplete,
    }
}

/// A pixel's direction (core: `Option<Direction>` from `Camera::direction`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelDirection {
    /// Whether the pixel looks at the sky.
    pub in_sky: bool,
    /// Zenith angle, radians.
    pub zenith: f32,
    /// Azimuth, radians clockwise from north, in [0, 2π).
    pub azimuth: f32,
}

/// The largest f32 zenith angle below π/2 (f32's π/2 is above it, and its cosine negative): a
/// pixel on the horizon looks along it, so that cos z ≥ 0 as in the core, and its line of sight
/// is horizontal (see [`sight_line_new`]).
pub const HORIZON_ZENITH: f32 = 1.570_796_2;

/// a mod 2π into [0, 2π) (core: `rem_euclid(TAU)`).
#[inline]
pub fn rem_euclid_tau(a: f32) -> f32 {
    let r = a - TAU * (a / TAU).floor();
    if r >= TAU { r - TAU } else { r.max(0.0) }
}

/// Twin of `Camera::direction` followed by `Direction::is_above_horizon`, for pixel (x, y) of a
/// width × height image.
pub fn camera_direction(
    cam: &GpuCamera,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
) -> PixelDirection {
    let (w, h) = (width as f32, height as f32);
    let px = x as f32 + 0.5;
    let py = y as f32 + 0.5;
    let none = PixelDirection {
        in_sky: false,
        zenith: 0.0,
        azimuth: 0.0,
    };
    if cam.kind == tag::CAMERA_ALLSKY {
        let radius = 0.5 * w.min(h);
        let ox = px - 0.5 * w;
        let oy = 0.5 * h - py;
        // The disk test on the exact pixel offsets (multiples of 1/2, exact in f32 up to 4096
        // pixels), so that the sky mask is the core's bit for bit.
        if ox * ox + oy * oy > radius * radius {
            return none;
        }
        let (dx, dy) = (ox / radius, oy / radius);
        let r = (dx * dx + dy * dy).sqrt().min(1.0);
        // The centre pixel of an odd image looks at the zenith, where atan2(0, 0) is the
        // driver's choice: the core's is 0.
        let azimuth = if dx == 0.0 && dy == 0.0 {
            0.0
        } else {
            rem_euclid_tau((-dx).atan2(dy))
        };
        PixelDirection {
            in_sky: true,
            zenith: (r * FRAC_PI_2).min(HORIZON_ZENITH),
            azimuth,
        }
    } else if cam.kind == tag::CAMERA_PANORAMA {
        let azimuth = px / w * TAU;
        let top = cam.a_rad;
        let zenith = top + (py / h) * (FRAC_PI_2 - top);
        PixelDirection {
            in_sky: zenith <= FRAC_PI_2,
            zenith,
            azimuth: rem_euclid_tau(azimuth),
        }
    } else {
        let focal = 0.5 * h / (0.5 * cam.c_rad).tan();
        let (sx, sy) = (px - 0.5 * w, 0.5 * h - py);
        let (sin_yaw, cos_yaw) = cam.a_rad.sin_cos();
        let (sin_pitch, cos_pitch) = cam.b_rad.sin_cos();
        let forward = [sin_yaw * cos_pitch, cos_yaw * cos_pitch, sin_pitch];
        let right = [cos_yaw, -sin_yaw, 0.0];
        let up = [-sin_yaw * sin_pitch, -cos_yaw * sin_pitch, cos_pitch];
        let d0 = focal * forward[0] + sx * right[0] + sy * up[0];
        let d1 = focal * forward[1] + sx * right[1] + sy * up[1];
        let d2 = focal * forward[2] + sx * right[2] + sy * up[2];
        if d2 < 0.0 {
            return none;
        }
        // The core's acos(d2/|d|) as atan2, which keeps f32 accuracy near the zenith (and does
        // not depend on a driver's acos).
        PixelDirection {
            in_sky: true,
            zenith: (d0 * d0 + d1 * d1).sqrt().atan2(d2).min(HORIZON_ZENITH),
            azimuth: rem_euclid_tau(d0.atan2(d1)),
        }
    }
}

/// The pixel (x, y) of the virtual image that pixel `pixel` of a tile is.
pub fn render_tile_pixel(frame: &crate::layout::GpuFrame, pixel: u32) -> [u32; 2] {
    let index = frame.tile_first_pixel + pixel;
    [
        frame.x0 + index % frame.width,
        frame.y0 + index / frame.width,
    ]
}

/// u32 addition that stops at the largest u32.
#[inline]
pub fn saturating_add(a: u32, b: u32) -> u32 {
    a.saturating_add(b)
}

/// One pixel: its direction, luminance (cd/m²) and evaluations, over `cities`, as the render
/// kernel's two passes compute it: every item, then per city and over cities the sums in order
/// (core: the per-pixel body of `render::render_rows`).
pub fn render_pixel(
    cam: &GpuCamera,
    m: &GpuMethod,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
    cities: &[GpuCity],
) -> GpuPixel {
    let dir = camera_direction(cam, x, y, width, height);
    if !dir.in_sky {
        return GpuPixel {
            luminance_cd_m2: 0.0,
            evaluations: 0,
            in_sky: 0,
            incomplete: 0,
        };
    }
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut incomplete = 0u32;
    for city in cities {
        let r = prepared_city_integral(city, dir.zenith, dir.azimuth, m);
        kahan_add(&mut total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    GpuPixel {
        luminance_cd_m2: total.sum * CD_M2_PER_CD_KM2,
        evaluations,
        in_sky: 1,
        incomplete,
    }
}

// ---------------------------------------------------------------------------------------------
// fast_tables.wgsl: the fast method from its tables. `data` is the tables buffer
// (crate::tables::TablesUpload::words), `p` the passes' parameters.

use crate::layout::{GpuItem, GpuTablesParams};
use crate::tables::{MEMBER_WORDS, NO_TABLE, field_word as fw, item_status, table_word as tw};

/// Word `i` of the tables buffer read as an f32.
#[inline]
pub fn tables_f32(data: &[u32], i: u32) -> f32 {
    f32::from_bits(data[i as usize])
}

/// Core: `fast::interp::Warp::forward`.
#[inline]
pub fn warp_forward(fine_rad: f32, coarse_rad: f32, angle: f32) -> f32 {
    asinh_f32(angle / fine_rad) + angle / coarse_rad
}

/// Core: `fast::interp::catmull_rom`.
#[inline]
pub fn catmull_rom(t: f32) -> [f32; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// Core: `fast::horizon::edge_elevation`; `tan_chi < 0`: no edge.
pub fn edge_elevation(tan_chi: f32, beta: f32) -> f32 {
    if tan_chi < 0.0 {
        return 0.0;
    }
    (-beta.cos() * tan_chi).max(0.0).atan()
}

/// Core: `fast::horizon::table_edge`.
pub fn table_edge(tan_chi: f32, beta: f32) -> f32 {
    if tan_chi < 0.0 {
        return 0.0;
    }
    let rounding = skyglow_core::fast::horizon::EDGE_ROUNDING as f32;
    let x = -beta.cos();
    let ramp = if x <= 0.0 {
        0.0
    } else if x < 2.0 * rounding {
        x * x / (4.0 * rounding)
    } else {
        x - rounding
    };
    (ramp * tan_chi).atan()
}

/// Core: `CityTable::interpolate`, of the table at header `h`.
pub fn city_table_interpolate(data: &[u32], h: u32, beta: f32, elevation: f32) -> f32 {
    let g = |w: u32| tables_f32(data, h + w);
    let columns = data[(h + tw::COLUMNS) as usize];
    let rows = data[(h + tw::ROWS) as usize];
    let fx = warp_forward(g(tw::WARP_FINE), g(tw::WARP_COARSE), beta) / g(tw::STEP_BETA) + 1.0;
    let fy = warp_forward(
        g(tw::ELEVATION_WARP_FINE),
        g(tw::ELEVATION_WARP_COARSE),
        elevation,
    ) / g(tw::STEP_ELEVATION)
        + 1.0;
    let ix = fx.floor().clamp(1.0, (columns - 3) as f32) as u32;
    let iy = fy.floor().clamp(1.0, (rows - 3) as f32) as u32;
    let wx = catmull_rom((fx - ix as f32).clamp(0.0, 1.0));
    let wy = catmull_rom((fy - iy as f32).clamp(0.0, 1.0));
    let values = data[(h + tw::VALUES) as usize];
    let mut sum = 0.0;
    for (b, wyb) in wy.iter().enumerate() {
        let row = values + (iy - 1 + b as u32) * columns + ix - 1;
        let line = wx[0] * tables_f32(data, row)
            + wx[1] * tables_f32(data, row + 1)
            + wx[2] * tables_f32(data, row + 2)
            + wx[3] * tables_f32(data, row + 3);
        sum += wyb * line;
    }
    sum
}

/// Core: `CityTable::lookup`: `[1, b in cd km⁻²]` from the table at header `h`, or `[0, 0]`
/// where the city is evaluated directly.
pub fn city_table_lookup(data: &[u32], h: u32, zenith: f32, azimuth: f32) -> [f32; 2] {
    let g = |w: u32| tables_f32(data, h + w);
    let direct = [0.0, 0.0];
    if data[(h + tw::BYPASS) as usize] != 0 {
        return direct;
    }
    let beta = wrap_angle(azimuth - g(tw::AZIMUTH)).abs();
    let elevation = (FRAC_PI_2 - zenith).clamp(0.0, FRAC_PI_2);
    let cos_direct = g(tw::COS_DIRECT);
    if cos_direct <= 1.0 {
        let ce = elevation.cos();
        let v = [ce * beta.cos(), ce * beta.sin(), elevation.sin()];
        let d = [g(tw::DIRECTION), g(tw::DIRECTION + 1), g(tw::DIRECTION + 2)];
        if v[0] * d[0] + v[1] * d[1] + v[2] * d[2] > cos_direct {
            return direct;
        }
    }
    let tan_chi = g(tw::EDGE_TAN_CHI);
    let above_edge = elevation - edge_elevation(tan_chi, beta);
    let above_table_edge = elevation - table_edge(tan_chi, beta);
    if above_edge < 0.0 {
        return [1.0, 0.0];
    }
    let low_top = g(tw::LOW_TOP);
    if low_top >= 0.0 && above_edge < low_top && beta < g(tw::LOW_BETA) {
        return direct;
    }
    if above_edge < g(tw::FIRST_ELEVATION) {
        return direct;
    }
    let ln_b = city_table_interpolate(data, h, beta, above_table_edge);
    [1.0, (ln_b.exp() - g(tw::FLOOR)).max(0.0)]
}

/// Core: `Kernel::row_position`, of the field at header `f`.
pub fn kernel_row_position(data: &[u32], f: u32, elevation: f32) -> f32 {
    let g = |w: u32| tables_f32(data, f + w);
    warp_forward(
        g(fw::ELEVATION_WARP_FINE),
        g(fw::ELEVATION_WARP_COARSE),
        elevation.clamp(0.0, FRAC_PI_2),
    ) / g(fw::STEP_ELEVATION)
        + 1.0
}

/// Core: `Kernel::row_stencil`: the first row of the kernel's stencil at `elevation` and its
/// weights, of the field at header `f`.
fn kernel_rows(data: &[u32], f: u32, elevation: f32) -> (u32, [f32; 4]) {
    let rows = data[(f + fw::KERNEL_ROWS) as usize];
    let y = kernel_row_position(data, f, elevation);
    let i = y.floor().clamp(1.0, rows as f32 - 3.0) as u32;
    (i, catmull_rom((y - i as f32).clamp(0.0, 1.0)))
}

/// Core: `Kernel::column_stencil`: the four columns (mirrored at 0 and π) around β and their
/// weights, of the field at header `f`.
fn kernel_columns(data: &[u32], f: u32, beta: f32) -> ([u32; 4], [f32; 4]) {
    let g = |w: u32| tables_f32(data, f + w);
    let columns = data[(f + fw::KERNEL_COLUMNS) as usize];
    let b = wrap_angle(beta).abs();
    let x =
        warp_forward(g(fw::AZIMUTH_WARP_FINE), g(fw::AZIMUTH_WARP_COARSE), b) / g(fw::STEP_AZIMUTH);
    let i = x.floor().clamp(0.0, columns as f32 - 2.0) as i32;
    let last = columns as i32 - 1;
    let j = [0, 1, 2, 3].map(|a| {
        let j = (i - 1 + a).abs();
        (if j > last { 2 * last - j } else { j }) as u32
    });
    (j, catmull_rom((x - i as f32).clamp(0.0, 1.0)))
}

/// Core: `Kernel::ring_ln`: ln(T + floor) of the ring at ring-table entry `entry` in column
/// `column` at `elevation` (the column's rows start at its edge).
pub fn kernel_ring_column(data: &[u32], f: u32, entry: u32, column: u32, elevation: f32) -> f32 {
    let columns = data[(f + fw::KERNEL_COLUMNS) as usize];
    let values = data[(entry + 2) as usize];
    let edge = tables_f32(data, data[(entry + 3) as usize] + column);
    let (i, w) = kernel_rows(data, f, elevation - edge);
    let mut sum = 0.0;
    for (a, wa) in w.iter().enumerate() {
        sum += wa * tables_f32(data, values + (i - 1 + a as u32) * columns + column);
    }
    sum
}

/// Core: `Kernel::ring_at`: T of ring `ring` at (e, β), cd km⁻².
pub fn kernel_ring_value(data: &[u32], f: u32, ring: u32, elevation: f32, beta: f32) -> f32 {
    let entry = data[(f + fw::RING_TABLE) as usize] + fw::RING_WORDS * ring;
    let (columns, w) = kernel_columns(data, f, beta);
    let mut ln = 0.0;
    for (a, wa) in w.iter().enumerate() {
        ln += wa * kernel_ring_column(data, f, entry, columns[a], elevation);
    }
    (ln.exp() - tables_f32(data, entry + 1)).max(0.0)
}

/// Core: `Kernel::ring_weights` and `Kernel::value`: T of a unit city at `distance_km`, (e, β).
pub fn kernel_value(data: &[u32], f: u32, distance_km: f32, elevation: f32, beta: f32) -> f32 {
    let ring_count = data[(f + fw::RING_COUNT) as usize];
    let table = data[(f + fw::RING_TABLE) as usize];
    let x = (distance_km.ln() - tables_f32(data, f + fw::LN_DISTANCE0))
        / tables_f32(data, f + fw::RING_STEP);
    let k = x.floor().clamp(1.0, ring_count as f32 - 3.0) as u32;
    let t = x - k as f32;
    let l = [
        -t * (t - 1.0) * (t - 2.0) / 6.0,
        (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
        -(t + 1.0) * t * (t - 2.0) / 2.0,
        (t + 1.0) * t * (t - 1.0) / 6.0,
    ];
    let mut sum = 0.0;
    for (a, la) in l.iter().enumerate() {
        let ring = k - 1 + a as u32;
        let ratio = tables_f32(data, table + fw::RING_WORDS * ring) / distance_km;
        sum += la * ratio * ratio * kernel_ring_value(data, f, ring, elevation, beta);
    }
    sum.max(0.0)
}

/// Core: `aggregate::periodic` on row `row` of the field at header `f`.
pub fn field_periodic(data: &[u32], f: u32, row: u32, phi: f32) -> f32 {
    let entry = data[(f + fw::ROW_TABLE) as usize] + 2 * row;
    let offset = data[entry as usize];
    let n = data[(entry + 1) as usize] as i32;
    let p = rem_euclid_tau(phi) / TAU * n as f32;
    let i = p.floor();
    let w = catmull_rom(p - i);
    let mut sum = 0.0;
    for (a, wa) in w.iter().enumerate() {
        let j = ((i as i32 - 1 + a as i32) % n + n) % n;
        sum += wa * tables_f32(data, offset + j as u32);
    }
    sum
}

/// Core: `TownField::value`: the field at header `f` from its rows (above its horizon band, or
/// in it where its band is by rows), cd km⁻².
pub fn field_value(data: &[u32], f: u32, zenith: f32, azimuth: f32) -> f32 {
    let rows = data[(f + fw::ROWS) as usize];
    let factor = data[(f + fw::ROW_FACTOR) as usize] as f32;
    let y = (kernel_row_position(data, f, FRAC_PI_2 - zenith) - 1.0) * factor + 1.0;
    let i = y.floor().clamp(1.0, rows as f32 - 3.0) as u32;
    let w = catmull_rom((y - i as f32).clamp(0.0, 1.0));
    let mut ln = 0.0;
    for (a, wa) in w.iter().enumerate() {
        ln += wa * field_periodic(data, f, i - 1 + a as u32, azimuth);
    }
    (ln.exp() - tables_f32(data, f + fw::FLOOR)).max(0.0)
}

/// The place of tile pixel `pixel` in the sorted band list, or its length when it is not there.
pub fn band_slot(band_pixels: &[u32], pixel: u32) -> u32 {
    band_pixels
        .binary_search(&pixel)
        .map_or(band_pixels.len() as u32, |i| i as u32)
}

/// The table branch of `FastSky::luminance` for item `item` of the city in slot `c`: from its
/// table (item 0 carries the value, its status [`item_status::FAINT`] in the faint band) or by
/// the direct rule.
#[allow(clippy::too_many_arguments)]
pub fn fast_table_item(
    data: &[u32],
    p: &GpuTablesParams,
    cities: &[GpuCity],
    c: u32,
    zenith: f32,
    azimuth: f32,
    item: u32,
    m: &GpuMethod,
) -> GpuItem {
    let city = &cities[c as usize];
    let h = data[(p.table_directory + c) as usize];
    if h != NO_TABLE {
        let t = city_table_lookup(data, h, zenith, azimuth);
        if t[0] > 0.0 {
            if item != 0 {
                return GpuItem {
                    value: 0.0,
                    evaluations: 0,
                    incomplete: 0,
                    pad0: item_status::TABLE,
                };
            }
            let faint = t[1] < p.faint_of_peak * tables_f32(data, h + tw::OPEN_PEAK);
            return GpuItem {
                value: t[1],
                evaluations: 0,
                incomplete: 0,
                pad0: if faint {
                    item_status::FAINT
                } else {
                    item_status::TABLE
                },
            };
        }
    }
    let r = city_item(
        city,
        zenith,
        wrap_angle(azimuth - city.azimuth_rad),
        item,
        m,
    );
    GpuItem {
        value: r.value,
        evaluations: r.evaluations,
        incomplete: r.incomplete,
        pad0: item_status::DIRECT,
    }
}

/// The slot and the item within it of item `item` of a pixel, over the first `city_count` slots.
pub fn fast_item_city(cities: &[GpuCity], city_count: u32, item: u32, m: &GpuMethod) -> [u32; 2] {
    let mut rest = item;
    for (c, city) in cities.iter().enumerate().take(city_count as usize) {
        let count = city_item_count(city, m);
        if rest < count {
            return [c as u32, rest];
        }
        rest -= count;
    }
    [city_count, 0]
}

/// The direction of a tile's pixel (the render kernel's `render_tile_pixel` then
/// `camera_direction`).
pub fn tile_pixel_direction(params: &crate::layout::RenderParams, pixel: u32) -> PixelDirection {
    let [x, y] = render_tile_pixel(&params.frame, pixel);
    camera_direction(
        &params.camera,
        x,
        y,
        params.frame.virtual_width,
        params.frame.virtual_height,
    )
}

/// Core: `Kernel::ring_at_linear`: T of ring `ring` at (e, β) by bilinear interpolation of
/// ln(T + floor) on the cell around it (each column's rows from its edge), cd km⁻².
pub fn kernel_ring_linear(data: &[u32], f: u32, ring: u32, elevation: f32, beta: f32) -> f32 {
    let g = |w: u32| tables_f32(data, f + w);
    let rows = data[(f + fw::KERNEL_ROWS) as usize];
    let columns = data[(f + fw::KERNEL_COLUMNS) as usize];
    let entry = data[(f + fw::RING_TABLE) as usize] + fw::RING_WORDS * ring;
    let values = data[(entry + 2) as usize];
    let edges = data[(entry + 3) as usize];
    let x = warp_forward(
        g(fw::AZIMUTH_WARP_FINE),
        g(fw::AZIMUTH_WARP_COARSE),
        wrap_angle(beta).abs(),
    ) / g(fw::STEP_AZIMUTH);
    let j = x.floor().clamp(0.0, columns as f32 - 2.0) as u32;
    let tx = (x - j as f32).clamp(0.0, 1.0);
    let along_rows = |c: u32| {
        let y = kernel_row_position(data, f, elevation - tables_f32(data, edges + c));
        let i = y.floor().clamp(1.0, rows as f32 - 3.0) as u32;
        let ty = (y - i as f32).clamp(0.0, 1.0);
        let v = |r: u32| tables_f32(data, values + r * columns + c);
        (1.0 - ty) * v(i) + ty * v(i + 1)
    };
    let ln = (1.0 - tx) * along_rows(j) + tx * along_rows(j + 1);
    (ln.exp() - tables_f32(data, entry + 1)).max(0.0)
}

/// Core: `Kernel::value_and_spread`: T of a unit city at `distance_km`, (e, β), and its spread
/// (the difference from the linear interpolation in d, e and β).
pub fn kernel_value_and_spread(
    data: &[u32],
    f: u32,
    distance_km: f32,
    elevation: f32,
    beta: f32,
) -> [f32; 2] {
    let cubic = kernel_value(data, f, distance_km, elevation, beta);
    let ring_count = data[(f + fw::RING_COUNT) as usize];
    let table = data[(f + fw::RING_TABLE) as usize];
    let x = (distance_km.ln() - tables_f32(data, f + fw::LN_DISTANCE0))
        / tables_f32(data, f + fw::RING_STEP);
    let k = x.floor().clamp(1.0, ring_count as f32 - 3.0) as u32;
    let t = (x - k as f32).clamp(0.0, 1.0);
    let ring = |r: u32| {
        let ratio = tables_f32(data, table + fw::RING_WORDS * r) / distance_km;
        ratio * ratio * kernel_ring_linear(data, f, r, elevation, beta)
    };
    let linear = (1.0 - t) * ring(k) + t * ring(k + 1);
    [cubic, (cubic - linear).abs()]
}

/// Member `k`'s output times its interpolated kernel value in (zenith, azimuth) (core: the
/// band's light in `TownField::luminance_integral`), its error bound there (the field's spread
/// factor times its spread plus its band noise times its light) and its field.
pub fn member_light(
    data: &[u32],
    p: &GpuTablesParams,
    k: u32,
    zenith: f32,
    azimuth: f32,
) -> [f32; 3] {
    let w = p.members + MEMBER_WORDS * k;
    let field = data[(w + 3) as usize];
    let f = data[(p.field_directory + field) as usize];
    let [t, spread] = kernel_value_and_spread(
        data,
        f,
        tables_f32(data, w + 2),
        FRAC_PI_2 - zenith,
        azimuth - tables_f32(data, w + 1),
    );
    let scale = tables_f32(data, w);
    let bound = scale
        * (tables_f32(data, f + fw::BAND_SPREAD_FACTOR) * spread
            + tables_f32(data, f + fw::BAND_NOISE) * t);
    [scale * t, bound, field as f32]
}

/// The error bound at and above which a field's towns in a band pixel are evaluated directly
/// (core: the loop of `TownField::luminance_integral`; see the WGSL's comment), from that pixel's
/// `towns` (light and bound, one per member of every field), as a [`GpuItem`] (its `incomplete`
/// is for the WGSL's loops stopped short, never here).
pub fn band_threshold(
    data: &[u32],
    p: &GpuTablesParams,
    towns: &[[f32; 2]],
    field: u32,
) -> GpuItem {
    let f = data[(p.field_directory + field) as usize];
    let of_field = |k: usize| data[(p.members + MEMBER_WORDS * k as u32 + 3) as usize] == field;
    let item = |value: f32| GpuItem {
        value,
        evaluations: 0,
        incomplete: 0,
        pad0: 0,
    };
    let mut total = 0.0f32;
    let mut largest = 0.0f32;
    for (k, &[light, bound]) in towns.iter().enumerate() {
        if of_field(k) {
            total += light;
            largest = largest.max(bound);
        }
    }
    if total <= 0.0 {
        return item(HUGE_BOUND);
    }
    let allowed =
        tables_f32(data, f + fw::BAND_SHARE) * total.max(tables_f32(data, f + fw::BAND_FLOOR));
    let (mut lo, mut hi) = (0.0f32, largest * 1.000001);
    for _ in 0..crate::tables::BAND_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        let below: f32 = towns
            .iter()
            .enumerate()
            .filter(|&(k, &[_, bound])| of_field(k) && bound < mid)
            .map(|(_, &[_, bound])| bound)
            .sum();
        if below <= allowed {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    item(lo.max(1e-30))
}

/// The fields' light in tile pixel `pixel` (cd km⁻²), with the evaluations and incomplete lines
/// of its horizon band: where the pixel is in the band, the band's sums (`band_sums`,
/// `field_count + 1` per band pixel, the last the sum) of the fields that sum each town, plus the
/// rows of the fields whose band is by rows; else each field's rows.
pub fn fields_value(
    data: &[u32],
    p: &GpuTablesParams,
    band_pixels: &[u32],
    band_sums: &[GpuItem],
    pixel: u32,
    zenith: f32,
    azimuth: f32,
) -> GpuItem {
    let slot = band_slot(&band_pixels[..p.band_count as usize], pixel);
    let in_band = slot < p.band_count;
    let mut result = if in_band {
        band_sums[(slot * (p.field_count + 1) + p.field_count) as usize]
    } else {
        GpuItem {
            value: 0.0,
            evaluations: 0,
            incomplete: 0,
            pad0: 0,
        }
    };
    for k in 0..p.field_count {
        let f = data[(p.field_directory + k) as usize];
        if !in_band || data[(f + fw::BAND_BY_ROWS) as usize] != 0 {
            result.value += field_value(data, f, zenith, azimuth);
        }
    }
    result
}

/// Core: `CityTable::faint_bound` of the city in slot `c`, cd km⁻².
pub fn faint_bound(data: &[u32], p: &GpuTablesParams, c: u32) -> f32 {
    let h = data[(p.table_directory + c) as usize];
    tables_f32(data, h + tw::FAINT_BOUND)
}
