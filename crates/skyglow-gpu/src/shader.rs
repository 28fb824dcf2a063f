//! The WGSL sources: a prelude of constants emitted from Rust (so that host and shader share one
//! definition of each), the library files (one per core module, each function named after its
//! Rust twin) and the entry points. Sources are assembled by concatenation; WGSL needs no
//! declaration order.

use crate::layout::shader_constants;

/// The library, in dependency order (for people; WGSL does not care).
const LIBRARY: [(&str, &str); 8] = [
    ("layout.wgsl", include_str!("../shaders/layout.wgsl")),
    ("common.wgsl", include_str!("../shaders/common.wgsl")),
    ("geometry.wgsl", include_str!("../shaders/geometry.wgsl")),
    (
        "extinction.wgsl",
        include_str!("../shaders/extinction.wgsl"),
    ),
    (
        "atmosphere.wgsl",
        include_str!("../shaders/atmosphere.wgsl"),
    ),
    ("integrand.wgsl", include_str!("../shaders/integrand.wgsl")),
    ("methods.wgsl", include_str!("../shaders/methods.wgsl")),
    ("sky.wgsl", include_str!("../shaders/sky.wgsl")),
];

/// The render kernel's entry file.
const RENDER: &str = include_str!("../shaders/render.wgsl");
/// The fast method's table passes (in the render module only: they read its bindings).
const FAST_TABLES: &str = include_str!("../shaders/fast_tables.wgsl");
/// The leaf-function harness's entry file.
const LEAF: &str = include_str!("../shaders/leaf.wgsl");

/// The render kernel's first pass: one invocation per item of each pixel.
pub const RENDER_ITEMS_ENTRY: &str = "render_items_main";
/// The render kernel's second pass: one invocation per pixel, summing its items.
pub const RENDER_PIXELS_ENTRY: &str = "render_pixels_main";
/// The fast method's table passes, in the order a tile runs them (see `fast_tables.wgsl`).
pub const FAST_TABLE_ENTRIES: [&str; 8] = [
    "band_light_main",
    "band_select_main",
    "band_direct_main",
    "band_sum_main",
    "fast_items_main",
    "fast_faint_main",
    "fast_redo_main",
    "fast_pixels_main",
];
/// Name of the leaf harness's entry point.
pub const LEAF_ENTRY: &str = "leaf_main";
/// The override constant that specialises the leaf harness to one function.
pub const LEAF_FUNCTION_OVERRIDE: &str = "LEAF_FUNCTION";
/// The override constant that specialises the render pipeline to one method.
pub const METHOD_KIND_OVERRIDE: &str = "METHOD_KIND";

/// One complete shader module.
#[derive(Debug, Clone)]
pub struct ShaderModuleSource {
    /// A name for messages.
    pub name: &'static str,
    /// The WGSL.
    pub source: String,
    /// Its compute entry points.
    pub entry_points: Vec<&'static str>,
    /// The override constants it declares, with a value that tests may give them.
    pub overrides: Vec<(&'static str, f64)>,
}

/// The generated prelude: every shared constant, and the harness's function tags.
pub fn prelude() -> String {
    let mut s = String::from("// Generated from src/layout.rs and src/harness.rs: do not edit.\n");
    for (name, ty, value) in shader_constants() {
        s.push_str(&format!("const {name}: {ty} = {value};\n"));
    }
    s.push_str(&format!("override {METHOD_KIND_OVERRIDE}: u32 = 0u;\n"));
    for (name, ty, value) in crate::layout::shader_overrides() {
        s.push_str(&format!("override {name}: {ty} = {value};\n"));
    }
    for leaf in Leaf::ALL {
        s.push_str(&format!(
            "const {}: u32 = {}u;\n",
            leaf.wgsl_name(),
            leaf as u32
        ));
    }
    s
}

fn assemble(entries: &[(&str, &str)]) -> String {
    let mut s = prelude();
    for (name, text) in LIBRARY.iter().chain(entries) {
        s.push_str(&format!("\n// ---- {name}\n"));
        s.push_str(text);
    }
    s
}

/// The render kernel: a pass over the items of a tile's pixels, and a pass summing them; and the
/// fast method's table passes.
pub fn render_module() -> ShaderModuleSource {
    ShaderModuleSource {
        name: "render",
        source: assemble(&[("render.wgsl", RENDER), ("fast_tables.wgsl", FAST_TABLES)]),
        entry_points: [RENDER_ITEMS_ENTRY, RENDER_PIXELS_ENTRY]
            .into_iter()
            .chain(FAST_TABLE_ENTRIES)
            .collect(),
        overrides: vec![(METHOD_KIND_OVERRIDE, 0.0)],
    }
}

/// The leaf-function harness: one invocation per case of an input table.
pub fn leaf_module() -> ShaderModuleSource {
    ShaderModuleSource {
        name: "leaf",
        source: assemble(&[("leaf.wgsl", LEAF)]),
        entry_points: vec![LEAF_ENTRY],
        overrides: vec![(LEAF_FUNCTION_OVERRIDE, 0.0), (METHOD_KIND_OVERRIDE, 0.0)],
    }
}

/// Every shader module this crate builds.
pub fn all_modules() -> Vec<ShaderModuleSource> {
    vec![render_module(), leaf_module()]
}

/// The library files by name (for tests that check every WGSL function has a Rust twin).
pub fn library_files() -> impl Iterator<Item = (&'static str, &'static str)> {
    LIBRARY.into_iter().chain([
        ("render.wgsl", RENDER),
        ("fast_tables.wgsl", FAST_TABLES),
        ("leaf.wgsl", LEAF),
    ])
}

/// Which function the leaf harness (`crate::harness`) evaluates. In inputs, `city` is `b.w` (an index into the cities).
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Leaf {
    /// x = a.x → sinh_f32, cosh_f32, asinh_f32, wrap_angle, rem_euclid_tau, one_minus_exp_ratio,
    /// rayleigh_phase (as cos ω = x).
    Scalars = 0,
    /// (k, h0, L, μ) = a → flat_column_km.
    FlatColumn = 1,
    /// (k, R, h0, L) = a, (μ, nodes, max_efolds) = b → curved_column_km (the GPU uses its
    /// COLUMN_NODES, the core's reference rule).
    CurvedColumn = 2,
    /// (ω rad, phase tag, ω deg) = a → aerosol_phase_value, _sup_beyond, _value_deg.
    Phase = 3,
    /// (ψ, cos ψ) = a, city → emission_intensity_cd, emission_max_intensity_cd.
    Emission = 4,
    /// (z, β, D, A) = a, (earth tag, R, u) = b → the SightLine fields, sight_line_at(u),
    /// sight_line_height_km(u), sight_line_distance_at_scattering_angle(cot ω = R).
    SightLine = 5,
    /// (z, β, D, A) = a, (u, U) = b, city → line_integrand_value(u), _tail_bound(U), end_km,
    /// end_bounded; both legs' columns at u; optical depth, DS, scattering, intensity at u.
    Integrand = 6,
    /// (z, β, D, A) = a, city → count and up to 7 breakpoints.
    Breakpoints = 7,
    /// (z, β, D, A) = a, (u) = b, city → method_line_integral (value, evaluations),
    /// paper_range_end, fast_to_w(u); incomplete.
    LineIntegral = 8,
    /// (z, β, t) = a, city (a disk) → disk_integrate_fixed (value, evaluations, incomplete),
    /// disk_outer, disk_chord(t).
    Disk = 9,
    /// (x, y, width, height) = a → camera_direction (in_sky, zenith, azimuth).
    Camera = 10,
    /// (z, azimuth) = a, city → prepared_city_integral (value, evaluations, incomplete).
    City = 11,
    /// (x, y, width, height) = a, all cities → render_pixel (luminance, evaluations, in_sky,
    /// incomplete).
    Pixel = 12,
    /// (z, β, D, A) = a, (ratio) = b, city → the walk of line_integrand_ladder / ladder_next up
    /// to fast_first_far: the number of points, first_far, the points after the start (up to
    /// ten), the last three and the sum of all.
    Ladder = 13,
}

impl Leaf {
    /// Every leaf.
    pub const ALL: [Leaf; 14] = [
        Leaf::Scalars,
        Leaf::FlatColumn,
        Leaf::CurvedColumn,
        Leaf::Phase,
        Leaf::Emission,
        Leaf::SightLine,
        Leaf::Integrand,
        Leaf::Breakpoints,
        Leaf::LineIntegral,
        Leaf::Disk,
        Leaf::Camera,
        Leaf::City,
        Leaf::Pixel,
        Leaf::Ladder,
    ];

    /// The WGSL constant naming this leaf's tag.
    pub fn wgsl_name(self) -> &'static str {
        match self {
            Leaf::Scalars => "LEAF_SCALARS",
            Leaf::FlatColumn => "LEAF_FLAT_COLUMN",
            Leaf::CurvedColumn => "LEAF_CURVED_COLUMN",
            Leaf::Phase => "LEAF_PHASE",
            Leaf::Emission => "LEAF_EMISSION",
            Leaf::SightLine => "LEAF_SIGHT_LINE",
            Leaf::Integrand => "LEAF_INTEGRAND",
            Leaf::Breakpoints => "LEAF_BREAKPOINTS",
            Leaf::LineIntegral => "LEAF_LINE_INTEGRAL",
            Leaf::Disk => "LEAF_DISK",
            Leaf::Camera => "LEAF_CAMERA",
            Leaf::City => "LEAF_CITY",
            Leaf::Pixel => "LEAF_PIXEL",
            Leaf::Ladder => "LEAF_LADDER",
        }
    }
}
