//! Every layout shared by the host and the shaders: `#[repr(C)]` + `bytemuck::Pod` structs with
//! scalar members only (no `vec3`, no `bool`: WGSL aligns them differently), their WGSL twins
//! (checked member by member by `tests/layout.rs`), and the constants both sides need, which are
//! written here once and emitted into the WGSL prelude by [`crate::shader`].
//!
//! The conversion of each core type from f64 to f32 happens here, in exactly one place per type.

use bytemuck::{Pod, Zeroable};
use skyglow_core::sky::PreparedCity;
use skyglow_core::{Camera, Method};
use skyglow_model::atmosphere::AerosolPhase;
use skyglow_model::geometry::Earth;
use skyglow_model::integrand::Optics;
use skyglow_model::methods::{DiskRule, FastParams, PaperParams, UniformParams, UpperEnd};

/// Invocations per workgroup of every compute entry point (one invocation per pixel or case).
pub const WORKGROUP_SIZE: u32 = 64;
/// The largest Gauss–Legendre order in the uploaded table (orders 1..=this).
pub const GAUSS_LEGENDRE_MAX_ORDER: u32 = 32;
/// Entries of the Gauss–Legendre table: order n starts at n(n−1)/2.
pub const GAUSS_LEGENDRE_TABLE_LEN: u32 =
    GAUSS_LEGENDRE_MAX_ORDER * (GAUSS_LEGENDRE_MAX_ORDER + 1) / 2;
/// Depth of the explicit stack that replaces the paper sampler's recursion; the paper's
/// `max_depth` may be at most this minus one.
pub const PAPER_STACK_SIZE: u32 = 16;
/// Most breakpoints of one line integrand: the start, u*, the element's horizon plane, two phase
/// kinks, two scale heights and the end of a flat atmosphere.
pub const MAX_BREAKPOINTS: u32 = 8;
/// Core's `disk::RIDGE_MAX_HALF_WIDTH`: ridges wider than this get no pieces of their own.
pub const DISK_RIDGE_MAX_HALF_WIDTH: f32 = skyglow_model::disk::RIDGE_MAX_HALF_WIDTH as f32;
/// Core's `disk::RIDGE_LADDER_RATIO`: the ladder of pieces beside a narrow ridge.
pub const DISK_RIDGE_LADDER_RATIO: f32 = skyglow_model::disk::RIDGE_LADDER_RATIO as f32;
/// Core's `disk::RIDGE_LADDER_STEPS`.
pub const DISK_RIDGE_LADDER_STEPS: u32 = skyglow_model::disk::RIDGE_LADDER_STEPS as u32;
/// Most breakpoints of a disk city's outer variable (the observer inside: −π, −π/2, 0, π/2, π, β
/// and both sides of the ridge and of each ladder step, core: `Disk::outer`).
pub const DISK_MAX_BREAKPOINTS: u32 = 6 + 2 * (1 + DISK_RIDGE_LADDER_STEPS);
/// Core's `disk::CROSSING_NEAR_RADII`: a ground crossing this many radii or less from a disk's
/// centre gets the crossing's pieces.
pub const DISK_CROSSING_NEAR_RADII: f32 = skyglow_model::disk::CROSSING_NEAR_RADII as f32;
/// Most pieces of a disk city's outer variable.
pub const DISK_MAX_PIECES: u32 = DISK_MAX_BREAKPOINTS - 1;
/// Most doublings of the far range in the fast method's tail (core: `fast::MAX_DOUBLINGS`).
pub const FAST_MAX_DOUBLINGS: u32 = 40;
/// Stand-in for "no end" (an infinite upper limit): WGSL has no infinity and implementations may
/// assume finite math, so the shaders never make an inf or a NaN.
pub const UNBOUNDED_KM: f32 = 1.0e30;
/// Stand-in for an infinite tail bound.
pub const HUGE_BOUND: f32 = 1.0e30;

/// Enum tags, shared by host and shader.
pub mod tag {
    /// `Earth::Flat`.
    pub const EARTH_FLAT: u32 = 0;
    /// `Earth::Curved`.
    pub const EARTH_CURVED: u32 = 1;
    /// `AerosolPhase::Garstang1986`.
    pub const PHASE_GARSTANG1986: u32 = 0;
    /// `AerosolPhase::Garstang1991`.
    pub const PHASE_GARSTANG1991: u32 = 1;
    /// `Method::Uniform`.
    pub const METHOD_UNIFORM: u32 = 0;
    /// `Method::Paper`.
    pub const METHOD_PAPER: u32 = 1;
    /// `Method::Fast` (for now core's direct rule: sinh-substituted Gauss–Legendre panels).
    pub const METHOD_FAST: u32 = 2;
    /// `Camera::AllSky`.
    pub const CAMERA_ALLSKY: u32 = 0;
    /// `Camera::Panorama`.
    pub const CAMERA_PANORAMA: u32 = 1;
    /// `Camera::Perspective`.
    pub const CAMERA_PERSPECTIVE: u32 = 2;
    /// `UpperEnd::HeightKm`.
    pub const UPPER_END_HEIGHT: u32 = 0;
    /// `UpperEnd::DistanceMultiple`.
    pub const UPPER_END_DISTANCE: u32 = 1;
}

/// Every constant the WGSL needs from the host, as `(name, WGSL type, value)`, in the order they
/// are emitted.
pub fn shader_constants() -> Vec<(&'static str, &'static str, String)> {
    let u = |v: u32| format!("{v}u");
    let f = |v: f64| wgsl_f32(v as f32);
    let k86 = kink_cotangents_f64(AerosolPhase::Garstang1986);
    let k91 = kink_cotangents_f64(AerosolPhase::Garstang1991);
    let mut constants = vec![
        ("WORKGROUP_SIZE", "u32", u(WORKGROUP_SIZE)),
        (
            "GAUSS_LEGENDRE_MAX_ORDER",
            "u32",
            u(GAUSS_LEGENDRE_MAX_ORDER),
        ),
        ("PAPER_STACK_SIZE", "u32", u(PAPER_STACK_SIZE)),
        ("MAX_BREAKPOINTS", "u32", u(MAX_BREAKPOINTS)),
        ("FAST_MAX_DOUBLINGS", "u32", u(FAST_MAX_DOUBLINGS)),
        ("DISK_MAX_PIECES", "u32", u(DISK_MAX_PIECES)),
        ("DISK_MAX_BREAKPOINTS", "u32", u(DISK_MAX_BREAKPOINTS)),
        ("DISK_RIDGE_LADDER_STEPS", "u32", u(DISK_RIDGE_LADDER_STEPS)),
        (
            "DISK_CROSSING_NEAR_RADII",
            "f32",
            wgsl_f32(DISK_CROSSING_NEAR_RADII),
        ),
        (
            "DISK_RIDGE_LADDER_RATIO",
            "f32",
            wgsl_f32(DISK_RIDGE_LADDER_RATIO),
        ),
        (
            "DISK_RIDGE_MAX_HALF_WIDTH",
            "f32",
            wgsl_f32(DISK_RIDGE_MAX_HALF_WIDTH),
        ),
        ("UNBOUNDED_KM", "f32", wgsl_f32(UNBOUNDED_KM)),
        ("HUGE_BOUND", "f32", wgsl_f32(HUGE_BOUND)),
        (
            "PAPER_MIN_VALUE",
            "f32",
            wgsl_f32(crate::twin::PAPER_MIN_VALUE),
        ),
        ("EARTH_FLAT", "u32", u(tag::EARTH_FLAT)),
        ("EARTH_CURVED", "u32", u(tag::EARTH_CURVED)),
        ("PHASE_GARSTANG1986", "u32", u(tag::PHASE_GARSTANG1986)),
        ("PHASE_GARSTANG1991", "u32", u(tag::PHASE_GARSTANG1991)),
        ("METHOD_UNIFORM", "u32", u(tag::METHOD_UNIFORM)),
        ("METHOD_PAPER", "u32", u(tag::METHOD_PAPER)),
        ("METHOD_FAST", "u32", u(tag::METHOD_FAST)),
        ("CAMERA_ALLSKY", "u32", u(tag::CAMERA_ALLSKY)),
        ("CAMERA_PANORAMA", "u32", u(tag::CAMERA_PANORAMA)),
        ("CAMERA_PERSPECTIVE", "u32", u(tag::CAMERA_PERSPECTIVE)),
        ("UPPER_END_HEIGHT", "u32", u(tag::UPPER_END_HEIGHT)),
        ("UPPER_END_DISTANCE", "u32", u(tag::UPPER_END_DISTANCE)),
        ("PI", "f32", f(std::f64::consts::PI)),
        ("TAU", "f32", f(std::f64::consts::TAU)),
        ("FRAC_PI_2", "f32", f(std::f64::consts::FRAC_PI_2)),
        ("HORIZON_ZENITH", "f32", wgsl_f32(consts::HORIZON_ZENITH)),
        ("DEGREES_PER_RADIAN", "f32", f(180.0 / std::f64::consts::PI)),
        (
            "MIN_MISS_DISTANCE_KM",
            "f32",
            f(skyglow_model::integrand::MIN_MISS_DISTANCE_KM),
        ),
        (
            "RAYLEIGH_PHASE_MAX",
            "f32",
            f(skyglow_model::atmosphere::RAYLEIGH_PHASE_MAX),
        ),
        (
            "RAYLEIGH_PHASE_SCALE",
            "f32",
            f(3.0 / (16.0 * std::f64::consts::PI)),
        ),
        (
            "DOUBLE_SCATTERING_MOLECULAR_WEIGHT",
            "f32",
            f(skyglow_model::atmosphere::DOUBLE_SCATTERING_MOLECULAR_WEIGHT),
        ),
        (
            "CD_M2_PER_CD_KM2",
            "f32",
            f(skyglow_model::units::CD_M2_PER_CD_KM2),
        ),
        ("KINK1_COT_1986", "f32", f(k86[0])),
        ("KINK2_COT_1986", "f32", f(k86[1])),
        ("KINK1_COT_1991", "f32", f(k91[0])),
        ("KINK2_COT_1991", "f32", f(k91[1])),
    ];
    constants.extend(word_constants());
    constants
}

/// The override constant holding the Gauss–Legendre order of curved-Earth columns: a constant
/// trip count lets drivers unroll the node loop.
pub const COLUMN_NODES_OVERRIDE: &str = "COLUMN_NODES";
/// The override constant of a column rule: its node count.
pub fn column_overrides(nodes: u32) -> [(&'static str, f64); 1] {
    [(COLUMN_NODES_OVERRIDE, f64::from(nodes))]
}

/// The override declarations of the prelude, with their defaults (core's reference column rule).
pub fn shader_overrides() -> Vec<(&'static str, &'static str, String)> {
    let rule = skyglow_model::extinction::ColumnRule::REFERENCE;
    column_overrides(rule.nodes as u32)
        .into_iter()
        .map(|(name, value)| (name, "u32", format!("{}u", value as u32)))
        .collect()
}

/// The constants in the twin: the same values the WGSL gets (see [`shader_constants`]).
pub mod consts {
    /// The largest f32 zenith angle below π/2 (f32's π/2 is above it, and its cosine negative): a
    /// pixel on the horizon looks along it, so that cos z ≥ 0 as in the core, and its line of sight
    /// is horizontal (see `twin::geometry::sight_line_new`).
    pub const HORIZON_ZENITH: f32 = 1.570_796_2;

    /// π as f32.
    pub const PI: f32 = std::f32::consts::PI;
    /// 2π as f32.
    pub const TAU: f32 = std::f32::consts::TAU;
    /// π/2 as f32.
    pub const FRAC_PI_2: f32 = std::f32::consts::FRAC_PI_2;
    /// 180/π as f32.
    pub const DEGREES_PER_RADIAN: f32 = (180.0 / std::f64::consts::PI) as f32;
    /// core `MIN_MISS_DISTANCE_KM` as f32.
    pub const MIN_MISS_DISTANCE_KM: f32 = skyglow_model::integrand::MIN_MISS_DISTANCE_KM as f32;
    /// core `RAYLEIGH_PHASE_MAX` as f32.
    pub const RAYLEIGH_PHASE_MAX: f32 = skyglow_model::atmosphere::RAYLEIGH_PHASE_MAX as f32;
    /// 3/(16π) as f32.
    pub const RAYLEIGH_PHASE_SCALE: f32 = (3.0 / (16.0 * std::f64::consts::PI)) as f32;
    /// core `DOUBLE_SCATTERING_MOLECULAR_WEIGHT` as f32.
    pub const DOUBLE_SCATTERING_MOLECULAR_WEIGHT: f32 =
        skyglow_model::atmosphere::DOUBLE_SCATTERING_MOLECULAR_WEIGHT as f32;
    /// core `CD_M2_PER_CD_KM2` as f32.
    pub const CD_M2_PER_CD_KM2: f32 = skyglow_model::units::CD_M2_PER_CD_KM2 as f32;
}

/// cot of the two phase-function kinks of `phase` in f64 (so that cot 90° is ~0, as in the core),
/// for the shader constants and the twin's `kink_cotangents`.
pub fn kink_cotangents_f64(phase: AerosolPhase) -> [f64; 2] {
    let k = phase.kinks_rad();
    [k[0].cos() / k[0].sin(), k[1].cos() / k[1].sin()]
}

/// An f32 as a WGSL literal that parses back to the same bits.
pub fn wgsl_f32(v: f32) -> String {
    // `{:e}` prints the shortest representation that round-trips.
    format!("{v:e}f")
}

/// The optics of one city element (core: [`Optics`]), as the shaders read them.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuOptics {
    /// `Emission::lambertian_cd`, cd.
    pub lambertian_cd: f32,
    /// `Emission::psi4_cd`, cd.
    pub psi4_cd: f32,
    /// `Coefficients::molecular_per_km`, km⁻¹.
    pub molecular_per_km: f32,
    /// `Coefficients::aerosol_scattering_per_km`, km⁻¹.
    pub aerosol_scattering_per_km: f32,
    /// `Coefficients::aerosol_extinction_per_km`, km⁻¹.
    pub aerosol_extinction_per_km: f32,
    /// `Coefficients::molecular_scale_per_km`, km⁻¹.
    pub molecular_scale_per_km: f32,
    /// `Coefficients::aerosol_scale_per_km`, km⁻¹.
    pub aerosol_scale_per_km: f32,
    /// `Earth::Curved::sphere_radius_km`, km (0 on a flat Earth).
    pub sphere_radius_km: f32,
    /// `Optics::flat_top_km`, km.
    pub flat_top_km: f32,
    /// `ColumnRule::max_efolds`.
    pub column_max_efolds: f32,
    /// `ColumnRule::nodes` (1..=[`GAUSS_LEGENDRE_MAX_ORDER`]).
    pub column_nodes: u32,
    /// `Optics::aerosol_phase` as a [`tag`].
    pub aerosol_phase: u32,
    /// `Optics::double_scattering`: 1 on, 0 off.
    pub double_scattering: u32,
    /// `Optics::earth` as a [`tag`].
    pub earth: u32,
    /// Padding to 16 bytes.
    pub pad0: u32,
    /// Padding to 16 bytes.
    pub pad1: u32,
}

impl From<&Optics> for GpuOptics {
    fn from(o: &Optics) -> Self {
        let c = &o.coefficients;
        let (earth, sphere_radius_km) = match o.earth {
            Earth::Flat => (tag::EARTH_FLAT, 0.0),
            Earth::Curved { sphere_radius_km } => (tag::EARTH_CURVED, sphere_radius_km as f32),
        };
        GpuOptics {
            lambertian_cd: o.emission.lambertian_cd as f32,
            psi4_cd: o.emission.psi4_cd as f32,
            molecular_per_km: c.molecular_per_km as f32,
            aerosol_scattering_per_km: c.aerosol_scattering_per_km as f32,
            aerosol_extinction_per_km: c.aerosol_extinction_per_km as f32,
            molecular_scale_per_km: c.molecular_scale_per_km as f32,
            aerosol_scale_per_km: c.aerosol_scale_per_km as f32,
            sphere_radius_km,
            flat_top_km: o.flat_top_km as f32,
            column_max_efolds: o.column_rule.max_efolds as f32,
            column_nodes: o.column_rule.nodes as u32,
            aerosol_phase: match o.aerosol_phase {
                AerosolPhase::Garstang1986 => tag::PHASE_GARSTANG1986,
                AerosolPhase::Garstang1991 => tag::PHASE_GARSTANG1991,
            },
            double_scattering: u32::from(o.double_scattering),
            earth,
            pad0: 0,
            pad1: 0,
        }
    }
}

/// One prepared city (core: [`PreparedCity`]), as the shaders read it.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuCity {
    /// Azimuth from the observer, radians clockwise from north.
    pub azimuth_rad: f32,
    /// Ground distance of the centre, km.
    pub distance_km: f32,
    /// Height of the observer above the city's ground, km.
    pub observer_height_km: f32,
    /// Disk radius, km; 0 for a point city.
    pub disk_radius_km: f32,
    /// The optics.
    pub optics: GpuOptics,
}

impl From<&PreparedCity> for GpuCity {
    fn from(c: &PreparedCity) -> Self {
        GpuCity {
            azimuth_rad: c.azimuth_rad as f32,
            distance_km: c.distance_km as f32,
            observer_height_km: c.observer_height_km as f32,
            disk_radius_km: c.disk_radius_km.unwrap_or(0.0) as f32,
            optics: GpuOptics::from(&c.optics),
        }
    }
}

/// A camera (core: [`Camera`]) with its angles in radians.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuCamera {
    /// [`tag`] `CAMERA_*`.
    pub kind: u32,
    /// Panorama: zenith angle of the top edge; perspective: yaw. Radians.
    pub a_rad: f32,
    /// Perspective: pitch, radians.
    pub b_rad: f32,
    /// Perspective: vertical field of view, radians.
    pub c_rad: f32,
}

impl From<&Camera> for GpuCamera {
    fn from(c: &Camera) -> Self {
        match *c {
            Camera::AllSky => GpuCamera {
                kind: tag::CAMERA_ALLSKY,
                a_rad: 0.0,
                b_rad: 0.0,
                c_rad: 0.0,
            },
            Camera::Panorama { top_zenith_deg } => GpuCamera {
                kind: tag::CAMERA_PANORAMA,
                a_rad: top_zenith_deg.to_radians() as f32,
                b_rad: 0.0,
                c_rad: 0.0,
            },
            Camera::Perspective {
                yaw_deg,
                pitch_deg,
                fov_deg,
            } => GpuCamera {
                kind: tag::CAMERA_PERSPECTIVE,
                a_rad: yaw_deg.to_radians() as f32,
                b_rad: pitch_deg.to_radians() as f32,
                c_rad: fov_deg.to_radians() as f32,
            },
        }
    }
}

/// The settings of a sampling method (core: [`Method`] minus `Reference`), flattened.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuMethod {
    /// [`tag`] `METHOD_*`.
    pub kind: u32,
    /// `DiskRule::azimuth_nodes`.
    pub disk_azimuth_nodes: u32,
    /// `DiskRule::radial_nodes`.
    pub disk_radial_nodes: u32,
    /// `UniformParams::samples`.
    pub uniform_samples: u32,
    /// `UniformParams::spacing_fraction_of_distance`.
    pub uniform_spacing_fraction: f32,
    /// `PaperParams::threshold`.
    pub paper_threshold: f32,
    /// `PaperParams::horizon_rule`: 1 on, 0 off.
    pub paper_horizon_rule: u32,
    /// `PaperParams::horizon_zenith_deg`, in radians.
    pub paper_horizon_zenith_rad: f32,
    /// `PaperParams::horizon_beta_deg`, in radians.
    pub paper_horizon_beta_rad: f32,
    /// `PaperParams::interval_fraction_of_distance`.
    pub paper_interval_fraction: f32,
    /// `PaperParams::max_depth` (< [`PAPER_STACK_SIZE`]).
    pub paper_max_depth: u32,
    /// `PaperParams::upper_end` kind, [`tag`] `UPPER_END_*`.
    pub paper_upper_end: u32,
    /// `PaperParams::upper_end` value (km, or a multiple of D).
    pub paper_upper_end_value: f32,
    /// `PaperParams::max_path_km`.
    pub paper_max_path_km: f32,
    /// `PaperParams::max_initial_intervals`.
    pub paper_max_initial_intervals: u32,
    /// `DirectRule::nodes`.
    pub fast_nodes: u32,
    /// `DirectRule::max_panel_width`.
    pub fast_max_panel_width: f32,
    /// `DirectRule::tail_fraction`.
    pub fast_tail_fraction: f32,
    /// `UniformParams::spread_to` is set: the samples spread to the end that the `paper_*`
    /// fields describe (1), or keep the spacing D · fraction (0).
    pub uniform_spread: u32,
    /// `DirectRule::ladder_ratio`, at least 1.1 (the core's floor).
    pub fast_ladder_ratio: f32,
    /// `PaperParams::midpoint_kept`: 1 integrates an unsplit midpoint (two trapezoids), 0 not.
    pub paper_midpoint_kept: u32,
    /// Padding to a multiple of 16 bytes.
    pub pad0: u32,
    /// Padding.
    pub pad1: u32,
    /// Padding.
    pub pad2: u32,
}

pub use crate::error::UnsupportedMethod;

impl GpuMethod {
    fn base(kind: u32, disk: DiskRule) -> GpuMethod {
        GpuMethod {
            kind,
            disk_azimuth_nodes: disk.azimuth_nodes as u32,
            disk_radial_nodes: disk.radial_nodes as u32,
            ..GpuMethod::zeroed()
        }
    }

    fn uniform(p: &UniformParams) -> GpuMethod {
        // Spread samples end where the paper sampler's default range (with this end) ends.
        let range = match p.spread_to {
            Some(end) => GpuMethod::paper(&PaperParams {
                upper_end: end,
                ..PaperParams::default()
            }),
            None => GpuMethod::zeroed(),
        };
        GpuMethod {
            kind: tag::METHOD_UNIFORM,
            disk_azimuth_nodes: p.disk.azimuth_nodes as u32,
            disk_radial_nodes: p.disk.radial_nodes as u32,
            uniform_samples: p.samples.min(u32::MAX as usize) as u32,
            uniform_spacing_fraction: p.spacing_fraction_of_distance as f32,
            uniform_spread: u32::from(p.spread_to.is_some()),
            ..range
        }
    }

    fn paper(p: &PaperParams) -> GpuMethod {
        let (upper_end, value) = match p.upper_end {
            UpperEnd::HeightKm(h) => (tag::UPPER_END_HEIGHT, h),
            UpperEnd::DistanceMultiple(m) => (tag::UPPER_END_DISTANCE, m),
        };
        GpuMethod {
            paper_threshold: p.threshold as f32,
            paper_horizon_rule: u32::from(p.horizon_rule),
            paper_horizon_zenith_rad: p.horizon_zenith_deg.to_radians() as f32,
            paper_horizon_beta_rad: p.horizon_beta_deg.to_radians() as f32,
            paper_interval_fraction: p.interval_fraction_of_distance as f32,
            paper_max_depth: p.max_depth,
            paper_upper_end: upper_end,
            paper_upper_end_value: value as f32,
            paper_max_path_km: p.max_path_km.min(f64::from(UNBOUNDED_KM)) as f32,
            paper_max_initial_intervals: p.max_initial_intervals.min(u32::MAX as usize) as u32,
            paper_midpoint_kept: u32::from(p.midpoint_kept),
            ..GpuMethod::base(tag::METHOD_PAPER, p.disk)
        }
    }

    fn fast(p: &FastParams) -> GpuMethod {
        let rule = p.rule();
        GpuMethod {
            fast_nodes: rule.nodes as u32,
            fast_max_panel_width: rule.max_panel_width as f32,
            fast_tail_fraction: rule.tail_fraction as f32,
            fast_ladder_ratio: rule.ladder_ratio.max(1.1) as f32,
            ..GpuMethod::base(tag::METHOD_FAST, p.disk_rule())
        }
    }

    /// The GPU form of `method`, or why it has none.
    pub fn new(method: &Method) -> Result<GpuMethod, UnsupportedMethod> {
        let m = match method {
            Method::Reference(_) => return Err(UnsupportedMethod::Reference),
            Method::Uniform(p) => GpuMethod::uniform(p),
            Method::Paper(p) => GpuMethod::paper(p),
            Method::Fast(p) => GpuMethod::fast(p),
        };
        m.check()?;
        Ok(m)
    }

    fn check(&self) -> Result<(), UnsupportedMethod> {
        let order = |name: &str, n: u32| {
            if (1..=GAUSS_LEGENDRE_MAX_ORDER).contains(&n) {
                Ok(())
            } else {
                Err(UnsupportedMethod::Setting(format!(
                    "{name} = {n} is outside the GPU's Gauss–Legendre table (1..={GAUSS_LEGENDRE_MAX_ORDER})"
                )))
            }
        };
        order("disk azimuth_nodes", self.disk_azimuth_nodes)?;
        order("disk radial_nodes", self.disk_radial_nodes)?;
        if self.kind == tag::METHOD_FAST {
            order("fast nodes", self.fast_nodes)?;
        }
        if self.kind == tag::METHOD_PAPER && self.paper_max_depth >= PAPER_STACK_SIZE {
            return Err(UnsupportedMethod::Setting(format!(
                "paper max_depth = {} is deeper than the GPU's stack allows (at most {})",
                self.paper_max_depth,
                PAPER_STACK_SIZE - 1
            )));
        }
        Ok(())
    }
}

/// Where the frame's pixels are: a window of a larger (virtual) image, so that a zoomed view
/// renders only what it shows; and which rows of the window this dispatch covers (a tile).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    /// Width of the whole (virtual) image, pixels.
    pub virtual_width: u32,
    /// Height of the whole (virtual) image, pixels.
    pub virtual_height: u32,
    /// Left edge of the window in the virtual image.
    pub x0: u32,
    /// Top edge of the window in the virtual image.
    pub y0: u32,
    /// Width of the window, pixels.
    pub width: u32,
    /// Height of the window, pixels.
    pub height: u32,
    /// First pixel of this tile (row-major in the window).
    pub tile_first_pixel: u32,
    /// Pixels in this tile.
    pub tile_pixels: u32,
}

/// Everything one dispatch of the render kernel reads from its uniform buffer.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct RenderParams {
    /// The window and the tile.
    pub frame: GpuFrame,
    /// The camera.
    pub camera: GpuCamera,
    /// The method.
    pub method: GpuMethod,
    /// Number of cities in the cities buffer.
    pub city_count: u32,
    /// Items (weighted line integrals) per pixel: the sum of the cities' item counts.
    pub items_per_pixel: u32,
    /// Padding to 16 bytes.
    pub pad0: u32,
    /// Padding to 16 bytes.
    pub pad1: u32,
}

/// What the fast method's table passes read besides [`RenderParams`]: where the parts of the
/// tables buffer start (see [`crate::tables`]) and the tile's horizon band.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuTablesParams {
    /// Word offset of the table directory (one word per item city).
    pub table_directory: u32,
    /// Word offset of each item city's first item.
    pub item_first: u32,
    /// Word offset of the faint order (item cities with a table, largest bound first).
    pub faint_order: u32,
    /// Cities in the faint order.
    pub faint_count: u32,
    /// Word offset of the field directory.
    pub field_directory: u32,
    /// Fields.
    pub field_count: u32,
    /// Word offset of the fields' members.
    pub members: u32,
    /// Members of all fields.
    pub member_count: u32,
    /// Pixels of the tile in a field's horizon band (listed in the band buffer).
    pub band_count: u32,
    /// The core's FAINT_OF_PEAK.
    pub faint_of_peak: f32,
    /// The share of the tolerance for the faint band (a field's horizon band has its own, a field word).
    pub share: f32,
    /// Padding to 16 bytes.
    pub pad0: u32,
}

/// One item of a pixel: a city's line integral, or one element of a disk city, with its weight
/// applied (the first render pass writes them, the second sums them per pixel).
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuItem {
    /// The weighted line integral, cd km⁻².
    pub value: f32,
    /// Integrand evaluations.
    pub evaluations: u32,
    /// 1 when the line integral stopped early (see `twin::LineResult::incomplete`).
    pub incomplete: u32,
    /// Padding to 16 bytes.
    pub pad0: u32,
}

/// One pixel of output.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct GpuPixel {
    /// Luminance, cd/m² (0 off the sky).
    pub luminance_cd_m2: f32,
    /// Integrand evaluations spent on this pixel (saturating).
    pub evaluations: u32,
    /// 1 when the pixel looks at the sky.
    pub in_sky: u32,
    /// Line integrals of this pixel that stopped early (see `twin::LineResult::incomplete`).
    pub incomplete: u32,
}

/// The uniform of the leaf-function harness: which function, over how many cases.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, Pod, Zeroable)]
pub struct LeafParams {
    /// Which leaf function, a [`crate::shader::Leaf`] tag.
    pub function: u32,
    /// Number of cases.
    pub count: u32,
    /// Number of cities in the cities buffer.
    pub city_count: u32,
    /// Padding to 16 bytes.
    pub pad0: u32,
    /// The camera (for `camera_direction`).
    pub camera: GpuCamera,
    /// The method (for the samplers).
    pub method: GpuMethod,
}

/// The Gauss–Legendre rules of orders 1..=[`GAUSS_LEGENDRE_MAX_ORDER`] as (node, weight) pairs,
/// order n at offset n(n−1)/2, taken from core's rules and rounded once.
pub fn gauss_legendre_table() -> Vec<[f32; 2]> {
    let mut table = Vec::with_capacity(GAUSS_LEGENDRE_TABLE_LEN as usize);
    for n in 1..=GAUSS_LEGENDRE_MAX_ORDER as usize {
        let rule = skyglow_model::quadrature::GaussLegendre::of_order(n);
        for (x, w) in rule.nodes.iter().zip(&rule.weights) {
            table.push([*x as f32, *w as f32]);
        }
    }
    table
}

// The words of the fast method's tables buffer (`crate::tables` writes it).

/// A directory entry of a city slot without a table: the city is evaluated directly.
pub const NO_TABLE: u32 = u32::MAX;

/// The words of a city table's header (core: `tables::CityTable`'s members).
pub mod table_word {
    /// The city's azimuth, rad.
    pub const AZIMUTH: u32 = 0;
    /// Columns of nodes, ghosts included.
    pub const COLUMNS: u32 = 1;
    /// Rows of nodes, ghosts included.
    pub const ROWS: u32 = 2;
    /// Warped step along β.
    pub const STEP_BETA: u32 = 3;
    /// Warped step along the elevation.
    pub const STEP_ELEVATION: u32 = 4;
    /// The β warp's fine and coarse angles, rad.
    pub const WARP_FINE: u32 = 5;
    /// See [`WARP_FINE`].
    pub const WARP_COARSE: u32 = 6;
    /// The elevation warp's fine and coarse angles, rad.
    pub const ELEVATION_WARP_FINE: u32 = 7;
    /// See [`ELEVATION_WARP_FINE`].
    pub const ELEVATION_WARP_COARSE: u32 = 8;
    /// tan χ of the horizon edge; −1 when there is none.
    pub const EDGE_TAN_CHI: u32 = 9;
    /// Elevation above the edge of the first row of nodes, rad.
    pub const FIRST_ELEVATION: u32 = 10;
    /// The low band's top elevation above the edge (−1: no low band) and its largest |β|, rad.
    pub const LOW_TOP: u32 = 11;
    /// See [`LOW_TOP`].
    pub const LOW_BETA: u32 = 12;
    /// The floor under ln b, cd km⁻².
    pub const FLOOR: u32 = 13;
    /// The open-sky peak, cd km⁻².
    pub const OPEN_PEAK: u32 = 14;
    /// The city's direction, three words.
    pub const DIRECTION: u32 = 15;
    /// cos of the direct zone's radius (> 1: none).
    pub const COS_DIRECT: u32 = 18;
    /// 1 when the table is bypassed (every lookup direct).
    pub const BYPASS: u32 = 19;
    /// The absolute error bound of a lookup in the faint band, cd km⁻².
    pub const FAINT_BOUND: u32 = 20;
    /// Word offset of the values.
    pub const VALUES: u32 = 21;
    /// Words of a header.
    pub const LEN: u32 = 22;
}

/// The words of a field's header (core: `aggregate::TownField` and its kernel).
pub mod field_word {
    /// Rows of the field, ghosts included.
    pub const ROWS: u32 = 0;
    /// The floor under ln S, cd km⁻².
    pub const FLOOR: u32 = 1;
    /// In the band, a town's error bound as a multiple of its kernel spread...
    pub const BAND_SPREAD_FACTOR: u32 = 2;
    /// Word offset of the row table: (samples offset, samples) per row.
    pub const ROW_TABLE: u32 = 3;
    /// ln d of ring 0.
    pub const LN_DISTANCE0: u32 = 4;
    /// Step of the rings in ln d.
    pub const RING_STEP: u32 = 5;
    /// Rings of the kernel.
    pub const RING_COUNT: u32 = 6;
    /// Columns (β from 0 to π) of the kernel.
    pub const KERNEL_COLUMNS: u32 = 7;
    /// Warped steps of the kernel's rows and columns.
    pub const STEP_ELEVATION: u32 = 8;
    /// See [`STEP_ELEVATION`].
    pub const STEP_AZIMUTH: u32 = 9;
    /// The kernel's elevation warp, fine and coarse, rad.
    pub const ELEVATION_WARP_FINE: u32 = 10;
    /// See [`ELEVATION_WARP_FINE`].
    pub const ELEVATION_WARP_COARSE: u32 = 11;
    /// The kernel's azimuth warp, fine and coarse, rad.
    pub const AZIMUTH_WARP_FINE: u32 = 12;
    /// See [`AZIMUTH_WARP_FINE`].
    pub const AZIMUTH_WARP_COARSE: u32 = 13;
    /// Word offset of the ring table: [`RING_WORDS`] per ring.
    pub const RING_TABLE: u32 = 14;
    /// The slot of the field's unit city (its template) in the cities buffer.
    pub const TEMPLATE: u32 = 15;
    /// The sky below which the band's towns are held to an absolute error, cd km⁻².
    pub const BAND_FLOOR: u32 = 16;
    /// ... plus this fraction of its light (see [`BAND_SPREAD_FACTOR`]).
    pub const BAND_NOISE: u32 = 17;
    /// The bounds left unevaluated in a band pixel are at most this fraction of its sky.
    pub const BAND_SHARE: u32 = 18;
    /// 1 when its horizon band comes from its rows (core: `BandRule::Rows`; its towns are then
    /// not among the members), 0 when from each town.
    pub const BAND_BY_ROWS: u32 = 19;
    /// Rows of the kernel, ghosts included.
    pub const KERNEL_ROWS: u32 = 20;
    /// Field rows to a kernel row: field row j is at the kernel's fractional row
    /// 1 + (j − 1) / ROW_FACTOR.
    pub const ROW_FACTOR: u32 = 21;
    /// Words of a header.
    pub const LEN: u32 = 22;
    /// Words of a ring in the ring table: distance (km), floor, values offset, edges offset (a
    /// word a column: where its rows start above the horizon, rad).
    pub const RING_WORDS: u32 = 4;
}

/// Bisections of the horizon band's threshold (the error bound above which a field's towns are
/// evaluated directly): the threshold to 2⁻²⁴ of the largest bound, an f32's precision.
pub const BAND_BISECTIONS: u32 = 24;

/// Words of a member: output scale, azimuth (rad), distance (km), field index.
pub const MEMBER_WORDS: u32 = 4;

/// The item status a fast item leaves in its `pad0` (core: the three cases of
/// `FastSky::luminance`): from the table, from the table in its faint band, evaluated directly,
/// marked for the direct rule by the faint pass.
pub mod item_status {
    /// From the table.
    pub const TABLE: u32 = 0;
    /// From the table, in its faint band.
    pub const FAINT: u32 = 1;
    /// By the direct rule.
    pub const DIRECT: u32 = 2;
    /// Marked by the faint pass: the redo pass evaluates it directly.
    pub const REDO: u32 = 3;
}

/// The constants of this module for the WGSL prelude.
pub fn word_constants() -> Vec<(&'static str, &'static str, String)> {
    let u = |v: u32| format!("{v}u");
    use field_word as fw;
    use table_word as tw;
    vec![
        ("NO_TABLE", "u32", u(NO_TABLE)),
        ("TABLE_AZIMUTH", "u32", u(tw::AZIMUTH)),
        ("TABLE_COLUMNS", "u32", u(tw::COLUMNS)),
        ("TABLE_ROWS", "u32", u(tw::ROWS)),
        ("TABLE_STEP_BETA", "u32", u(tw::STEP_BETA)),
        ("TABLE_STEP_ELEVATION", "u32", u(tw::STEP_ELEVATION)),
        ("TABLE_WARP_FINE", "u32", u(tw::WARP_FINE)),
        ("TABLE_WARP_COARSE", "u32", u(tw::WARP_COARSE)),
        (
            "TABLE_ELEVATION_WARP_FINE",
            "u32",
            u(tw::ELEVATION_WARP_FINE),
        ),
        (
            "TABLE_ELEVATION_WARP_COARSE",
            "u32",
            u(tw::ELEVATION_WARP_COARSE),
        ),
        ("TABLE_EDGE_TAN_CHI", "u32", u(tw::EDGE_TAN_CHI)),
        ("TABLE_FIRST_ELEVATION", "u32", u(tw::FIRST_ELEVATION)),
        ("TABLE_LOW_TOP", "u32", u(tw::LOW_TOP)),
        ("TABLE_LOW_BETA", "u32", u(tw::LOW_BETA)),
        ("TABLE_FLOOR", "u32", u(tw::FLOOR)),
        ("TABLE_OPEN_PEAK", "u32", u(tw::OPEN_PEAK)),
        ("TABLE_DIRECTION", "u32", u(tw::DIRECTION)),
        ("TABLE_COS_DIRECT", "u32", u(tw::COS_DIRECT)),
        ("TABLE_BYPASS", "u32", u(tw::BYPASS)),
        ("TABLE_FAINT_BOUND", "u32", u(tw::FAINT_BOUND)),
        ("TABLE_VALUES", "u32", u(tw::VALUES)),
        ("FIELD_ROWS", "u32", u(fw::ROWS)),
        ("FIELD_FLOOR", "u32", u(fw::FLOOR)),
        ("FIELD_BAND_SPREAD_FACTOR", "u32", u(fw::BAND_SPREAD_FACTOR)),
        ("FIELD_BAND_NOISE", "u32", u(fw::BAND_NOISE)),
        ("FIELD_BAND_SHARE", "u32", u(fw::BAND_SHARE)),
        ("FIELD_BAND_FLOOR", "u32", u(fw::BAND_FLOOR)),
        ("FIELD_BAND_BY_ROWS", "u32", u(fw::BAND_BY_ROWS)),
        ("FIELD_ROW_TABLE", "u32", u(fw::ROW_TABLE)),
        ("FIELD_LN_DISTANCE0", "u32", u(fw::LN_DISTANCE0)),
        ("FIELD_RING_STEP", "u32", u(fw::RING_STEP)),
        ("FIELD_RING_COUNT", "u32", u(fw::RING_COUNT)),
        ("FIELD_KERNEL_COLUMNS", "u32", u(fw::KERNEL_COLUMNS)),
        ("FIELD_STEP_ELEVATION", "u32", u(fw::STEP_ELEVATION)),
        ("FIELD_STEP_AZIMUTH", "u32", u(fw::STEP_AZIMUTH)),
        (
            "FIELD_ELEVATION_WARP_FINE",
            "u32",
            u(fw::ELEVATION_WARP_FINE),
        ),
        (
            "FIELD_ELEVATION_WARP_COARSE",
            "u32",
            u(fw::ELEVATION_WARP_COARSE),
        ),
        ("FIELD_AZIMUTH_WARP_FINE", "u32", u(fw::AZIMUTH_WARP_FINE)),
        (
            "FIELD_AZIMUTH_WARP_COARSE",
            "u32",
            u(fw::AZIMUTH_WARP_COARSE),
        ),
        ("FIELD_RING_TABLE", "u32", u(fw::RING_TABLE)),
        ("FIELD_KERNEL_ROWS", "u32", u(fw::KERNEL_ROWS)),
        ("FIELD_ROW_FACTOR", "u32", u(fw::ROW_FACTOR)),
        ("FIELD_RING_WORDS", "u32", u(fw::RING_WORDS)),
        ("FIELD_TEMPLATE", "u32", u(fw::TEMPLATE)),
        ("MEMBER_WORDS", "u32", u(MEMBER_WORDS)),
        ("BAND_BISECTIONS", "u32", u(BAND_BISECTIONS)),
        ("ITEM_TABLE", "u32", u(item_status::TABLE)),
        ("ITEM_FAINT", "u32", u(item_status::FAINT)),
        ("ITEM_DIRECT", "u32", u(item_status::DIRECT)),
        ("ITEM_REDO", "u32", u(item_status::REDO)),
        (
            "EDGE_ROUNDING",
            "f32",
            wgsl_f32(skyglow_core::fast::horizon::EDGE_ROUNDING as f32),
        ),
        (
            "HORIZON_BAND_RAD",
            "f32",
            wgsl_f32(skyglow_core::fast::field::HORIZON_BAND_RAD as f32),
        ),
    ]
}
