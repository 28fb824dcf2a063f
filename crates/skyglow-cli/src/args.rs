//! Command-line arguments.

use clap::{Args, Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// Render the night sky lit by city lights (Garstang's skyglow model).
#[derive(Debug, Parser)]
#[command(name = "skyglow", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Evaluate the sky luminance in one direction.
    Eval(EvalArgs),
    /// Render an image of the sky to OpenEXR (and optionally a false-colour PNG).
    Render(RenderArgs),
    /// Accuracy against time for every method: results.csv, accuracy_vs_time.png and a table.
    Bench(BenchArgs),
    /// The render plan: which effects and cities a render of the whole sky simulates, and why.
    Plan(PlanArgs),
    /// What observers and planners read: Falchi et al. 2023's indicators, illuminances, SQM,
    /// Bortle class, each city's share.
    Report(ReportArgs),
    /// The least dimming of the cities' light that meets a target (a linear programme).
    Dim(DimArgs),
    /// The built-in observatory sites, one a line: name, latitude, longitude, altitude, source.
    Sites,
    /// The kernel cache (many towns' response kernels kept between runs): where it is and its
    /// size; --clear empties it. SKYGLOW_CACHE_DIR sets the directory (`off`: memory only),
    /// SKYGLOW_CACHE_MAX_MB its size bound (1024 MB; the least recently used files go first).
    Cache(CacheArgs),
}

/// `skyglow cache`.
#[derive(Debug, Args)]
pub struct CacheArgs {
    /// Remove the cached kernels (they are rebuilt when next needed).
    #[arg(long)]
    pub clear: bool,
}

/// `skyglow report`.
#[derive(Debug, Args)]
pub struct ReportArgs {
    /// Scene file (TOML) or built-in scene name; the default scene when omitted.
    pub scene: Option<String>,
    /// The site.
    #[command(flatten)]
    pub site: SiteArgs,
    /// The method (per direction: fast, paper or uniform).
    #[command(flatten)]
    pub method: MethodArgs,
    /// Print one JSON object instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Add the colour of the light at the zenith and the brightest horizon direction: Johnson B,
    /// V, R, scotopic luminance and the scotopic/photopic ratio (each city's lamp spectrum
    /// through the spectral atmosphere).
    #[arg(long)]
    pub colour: bool,
    /// Print on stderr where the time went, each phase in seconds with the counts that explain
    /// it: resolving the scene, the plan's probes (cities kept as points or disks, culled),
    /// preparing the sky, the tables, the grids' directions and the output (`--json` always has
    /// them, as `timings`).
    #[arg(long)]
    pub timings: bool,
}

/// `skyglow dim`.
#[derive(Debug, Args)]
pub struct DimArgs {
    /// Scene file (TOML) or built-in scene name; the default scene when omitted.
    pub scene: Option<String>,
    /// A target, INDICATOR<=VALUE or INDICATOR>=VALUE, e.g. `zenith_ratio<=0.1` or
    /// `allsky_mag>=21.5`; repeat for several. Indicators: zenith, zenith_60, allsky, horizon_10deg
    /// (with _ratio, _cd_m2 or _mag), horizontal_lux, vertical_lux, sqm_mag.
    #[arg(long, required = true)]
    pub target: Vec<String>,
    /// Another observing site (a scene file or built-in name) where the targets must hold too;
    /// cities of the same name are the same city at every site. Repeatable.
    #[arg(long = "site-scene")]
    pub site_scene: Vec<String>,
    /// The site of the scene's observer.
    #[command(flatten)]
    pub site: SiteArgs,
    /// Only these cities may be dimmed (comma-separated names; all when omitted).
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<String>,
    /// The method (per direction: fast, paper or uniform).
    #[command(flatten)]
    pub method: MethodArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
}

/// `--site` and its options (every command that takes a scene).
#[derive(Debug, Clone, Default, Args)]
pub struct SiteArgs {
    /// Observe from a site: a built-in observatory by name (see `skyglow sites`) or
    /// LAT,LON[,ALT_KM] (degrees north, degrees east, km above sea level). The scene's cities
    /// become every city of the built-in dataset (GeoNames) within --radius-km; a SCENE given too
    /// keeps its atmosphere, emission, effects and render settings.
    #[arg(long, allow_hyphen_values = true)]
    pub site: Option<String>,
    /// With --site: take the dataset's cities within this great-circle distance, km [default: 300].
    #[arg(long, requires = "site")]
    pub radius_km: Option<f64>,
    /// With --site: the urban density that gives each city its radius, people per km²
    /// [default: 7500, the world average of Demographia's urban areas; 1150 for the USA].
    #[arg(long, requires = "site")]
    pub people_per_km2: Option<f64>,
}

/// `skyglow plan`.
#[derive(Debug, Args)]
pub struct PlanArgs {
    /// Scene file (TOML) or built-in scene name; the default scene when omitted.
    pub scene: Option<String>,
    /// Print the plan as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// The site.
    #[command(flatten)]
    pub site: SiteArgs,
}

/// `skyglow bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Scene file (TOML) or built-in scene name (`default`/`paper-table1`, `hard`).
    pub scene: Option<String>,
    /// The site of the scene's observer.
    #[command(flatten)]
    pub site: SiteArgs,
    /// Directory for results.csv and accuracy_vs_time.png.
    #[arg(short, long, default_value = "bench-results")]
    pub output: PathBuf,
    /// A short ladder on a 32x32 image, for CI.
    #[arg(long)]
    pub quick: bool,
    /// Image size, WIDTHxHEIGHT (default 256x256; 32x32 with --quick).
    #[arg(long)]
    pub size: Option<String>,
    /// A per-direction method whose frame would take longer than this is timed on the compared
    /// pixels and extrapolated, seconds.
    #[arg(long, default_value_t = 120.0)]
    pub frame_budget_s: f64,
    /// With disk cities (whose reference costs seconds a pixel), compare about this many pixels on
    /// a stratified grid instead of every pixel.
    #[arg(long, default_value_t = 200)]
    pub compare_pixels: usize,
    /// The reference's relative tolerance (default 1e-7; 1e-5 with disk cities, whose nested
    /// reference costs about 6x more at 1e-7, and with --quick).
    #[arg(long)]
    pub reference_tolerance: Option<f64>,
    /// Do not time the GPU's samplers (they are timed when an adapter is found).
    #[arg(long)]
    pub no_gpu: bool,
    /// Instead of the image ladder: the far-site table, one city of 10,000,000 at 50 to 1000 km,
    /// every method's error and time per direction (far_sites.csv and far_sites.md in -o DIR).
    #[arg(long)]
    pub far_sites: bool,
    /// Instead of the image ladder: time against the number of towns, n = 10, 100, ... up to
    /// --max-towns, all-sky at --size with `fast` at 1 %, the error against the reference on a
    /// stratified sample of pixels (scale.csv, scale.md and scale.png in -o DIR).
    #[arg(long)]
    pub scale: bool,
    /// With --scale: the largest number of towns.
    #[arg(long, default_value_t = 100_000)]
    pub max_towns: usize,
    /// With --scale: towns of a region (5 to 200 km, area-uniform: most of them far) instead of
    /// the default's log-uniform 3 to 500 km (a quarter of them within 10 km).
    #[arg(long, requires = "scale")]
    pub region: bool,
}

/// How the line-of-sight integral is computed.
#[derive(Debug, Clone, Args)]
pub struct MethodArgs {
    /// Method: reference (ground truth), paper (the paper's adaptive sampler), uniform (the paper's
    /// baseline) or fast (tabulated).
    #[arg(long, default_value = "fast")]
    pub method: String,
    /// Target relative error: of each integral for `reference` (default 1e-8), of each pixel for
    /// `fast` (default 0.01).
    #[arg(long)]
    pub tolerance: Option<f64>,
    /// `uniform`: number of samples along the line of sight (default 30).
    #[arg(long)]
    pub samples: Option<usize>,
    /// `paper`: the midpoint test's threshold as a fraction (default 0.30).
    #[arg(long)]
    pub threshold: Option<f64>,
    /// `paper`: switch off the forced refinement near the horizon.
    #[arg(long)]
    pub no_horizon_rule: bool,
}

/// `skyglow eval`.
#[derive(Debug, Args)]
pub struct EvalArgs {
    /// Scene file (TOML) or built-in scene name; the default scene when omitted.
    pub scene: Option<String>,
    /// Zenith angle of the view, degrees (0 = zenith, 90 = horizon).
    #[arg(long, allow_negative_numbers = true)]
    pub zenith: f64,
    /// Azimuth of the view, degrees clockwise from north.
    #[arg(long, allow_negative_numbers = true)]
    pub azimuth: f64,
    /// The method.
    #[command(flatten)]
    pub method: MethodArgs,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// Add the colour of the light: Johnson B, V, R, scotopic luminance, the scotopic/photopic
    /// ratio and linear sRGB (each city's lamp spectrum through the spectral atmosphere).
    #[arg(long)]
    pub colour: bool,
    /// Print on stderr where the time went, each phase in seconds with the counts that explain
    /// it: resolving the scene, the plan's probes (cities kept as points or disks, culled),
    /// preparing the sky, the evaluation and the output (`--json` always has them, as
    /// `timings`).
    #[arg(long)]
    pub timings: bool,
    /// The site.
    #[command(flatten)]
    pub site: SiteArgs,
}

/// Cameras.
#[derive(Debug, Clone, Copy, ValueEnum)]
pub enum CameraName {
    /// Equidistant fisheye of the whole sky, zenith at the centre, north up, east left.
    Allsky,
    /// Equirectangular: azimuth across, zenith angle down.
    Panorama,
    /// Pinhole camera (see --yaw, --pitch, --fov).
    Perspective,
}

/// `skyglow render`.
#[derive(Debug, Args)]
pub struct RenderArgs {
    /// Scene file (TOML) or built-in scene name; the default scene when omitted.
    pub scene: Option<String>,
    /// Output OpenEXR file (luminance in cd/m2).
    #[arg(short, long, default_value = "sky.exr")]
    pub output: PathBuf,
    /// Also write a false-colour PNG (mag/arcsec2, with a legend).
    #[arg(long)]
    pub png: Option<PathBuf>,
    /// Render in colour: each city's lamp spectrum through the spectral atmosphere at a few
    /// wavelength nodes; the EXR's Y becomes the photopic luminance of that light and gains the
    /// channels R, G, B (linear sRGB), scotopic.Y and johnson.B/V/R (README, "Colour").
    #[arg(long)]
    pub colour: bool,
    /// Also write a tone-mapped colour PNG of the sky (implies --colour).
    #[arg(long)]
    pub colour_png: Option<PathBuf>,
    /// The camera.
    #[arg(long, value_enum, default_value = "allsky")]
    pub camera: CameraName,
    /// Perspective camera: azimuth of the view centre, degrees.
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub yaw: f64,
    /// Perspective camera: elevation of the view centre, degrees.
    #[arg(long, default_value_t = 20.0, allow_negative_numbers = true)]
    pub pitch: f64,
    /// Perspective camera: vertical field of view, degrees.
    #[arg(long, default_value_t = 60.0)]
    pub fov: f64,
    /// Image size, WIDTHxHEIGHT.
    #[arg(long, default_value = "512x512")]
    pub size: String,
    /// Draw on the PNG the names of the N brightest cities (by Walker's law, P d^-2.5) at their
    /// azimuth, 1° above the horizon (above the point, or below it where there is no room); a name
    /// that would overlap a brighter one in each of its six rows is left out.
    #[arg(long, value_name = "N", default_value_t = 0, requires = "png")]
    pub label_cities: usize,
    /// The method.
    #[command(flatten)]
    pub method: MethodArgs,
    /// Where to render: `auto` on a hardware GPU (Vulkan, Metal or DX12) when there is one, else
    /// on the CPU; `gpu` on any usable GPU adapter, software ones (lavapipe) too, never OpenGL;
    /// `cpu` on all cores. One line on stderr says which, and why.
    #[arg(long, default_value = "auto", value_parser = parse_backend)]
    pub backend: skyglow_gpu::Backend,
    /// Print on stderr where the time went, each phase in seconds with the counts that explain
    /// it: resolving the scene, the plan's probes (cities kept as points or disks, culled),
    /// preparing the sky, the tables (town fields and their kernels included), the pixels and
    /// writing the files.
    #[arg(long)]
    pub timings: bool,
    /// The site.
    #[command(flatten)]
    pub site: SiteArgs,
}

fn parse_backend(name: &str) -> Result<skyglow_gpu::Backend, String> {
    skyglow_gpu::Backend::from_name(name).ok_or_else(|| {
        format!(
            "`{name}` is not a backend: one of {}",
            skyglow_gpu::BACKEND_NAMES.join(", ")
        )
    })
}
