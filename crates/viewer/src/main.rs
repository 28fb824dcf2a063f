//! `skyglow-viewer [SCENE]`: the desktop viewer. It parses the command line into options, opens
//! the scene (or the default scene) and runs the window.

use anyhow::{Context as _, anyhow};
use clap::Parser;
use eframe::egui;
use skyglow_core::load::scene_arg::SceneArg;
use skyglow_model::methods::METHOD_NAMES;
use skyglow_viewer::app::{AppOptions, Outcome, ViewerApp};
use skyglow_viewer::backend::{CpuBackend, select_backend};
use skyglow_viewer::display::DisplayMode;
use skyglow_viewer::screenshot::ScreenshotPlan;
use skyglow_viewer::state::ViewerState;
use skyglow_viewer::view::CameraKind;
use std::path::PathBuf;
use std::process::ExitCode;
use std::sync::Arc;
use std::time::Duration;

/// Look around the night sky lit by cities (Garstang's model), and edit the cities, live.
#[derive(Debug, Parser)]
#[command(name = "skyglow-viewer", version, args_override_self = true)]
struct Args {
    /// Scene file (TOML) or built-in scene name (`skyglow-viewer towns-10000`); without one, the
    /// built-in default scene (the paper's Table 1).
    scene: Option<String>,
    /// Observe from a site: a built-in observatory by name or LAT,LON[,ALT_KM]; the scene's cities
    /// become the dataset's within --radius-km, under the SCENE's settings.
    #[arg(long, allow_hyphen_values = true)]
    site: Option<String>,
    /// With --site: take the dataset's cities within this great-circle distance, km [default: 300].
    #[arg(long, requires = "site")]
    radius_km: Option<f64>,
    /// With --site: the urban density that gives each city its radius, people per km²
    /// [default: 7500].
    #[arg(long, requires = "site")]
    people_per_km2: Option<f64>,
    /// Once the full-resolution frame is on screen, save a screenshot of the window to this PNG,
    /// with a JSON sidecar that locates the sky view in it.
    #[arg(long, value_name = "PNG")]
    screenshot: Option<PathBuf>,
    /// Where the screenshot's sidecar goes (default: the PNG's name with .json).
    #[arg(long, value_name = "JSON", requires = "screenshot")]
    sidecar: Option<PathBuf>,
    /// Close once the full-resolution frame is on screen (after the screenshot, if any); the
    /// exit status says whether it all worked.
    #[arg(long)]
    exit_after_render: bool,
    /// With --screenshot or --exit-after-render: fail if no full-resolution frame came by then.
    #[arg(long, value_name = "SECONDS", default_value_t = 600)]
    timeout_s: u64,
    /// The window's renderer.
    #[arg(long, default_value = "wgpu", value_parser = ["wgpu", "glow"])]
    renderer: String,
    /// Where the sky is rendered: auto (a hardware GPU on Vulkan, Metal or DX12, else the CPU),
    /// gpu (any usable adapter, lavapipe too; never OpenGL) or cpu. The window says what was
    /// chosen and why.
    #[arg(long, default_value = "auto", value_parser = skyglow_gpu::BACKEND_NAMES)]
    backend: String,
    /// The camera to start with.
    #[arg(long, default_value = "allsky", value_parser = ["allsky", "perspective"])]
    camera: String,
    /// The method to start with.
    #[arg(long, default_value = "fast", value_parser = METHOD_NAMES)]
    method: String,
    /// The display to start with.
    #[arg(long, default_value = "false-colour", value_parser = ["false-colour", "tone-mapped", "colour"])]
    display: String,
    /// Threads that render and build tables (default: all cores but one, which is left to the
    /// window).
    #[arg(long, value_name = "N")]
    threads: Option<usize>,
    /// Window size in points, WIDTHxHEIGHT.
    #[arg(long, default_value = "1280x800", value_parser = parse_size)]
    window: (f32, f32),
}

fn parse_size(text: &str) -> Result<(f32, f32), String> {
    let (w, h) = text
        .split_once('x')
        .ok_or_else(|| format!("expected WIDTHxHEIGHT, got {text:?}"))?;
    let parse = |s: &str| {
        s.trim()
            .parse::<f32>()
            .ok()
            .filter(|v| v.is_finite() && *v >= 200.0 && *v <= 16384.0)
            .ok_or_else(|| format!("{s:?} is not a size between 200 and 16384"))
    };
    Ok((parse(w)?, parse(h)?))
}

/// The device eframe creates is also the one the GPU backend will compute on: ask for the
/// adapter's own limits, not egui's defaults, which have no compute on GL (platform.md, P4).
fn wgpu_options() -> eframe::egui_wgpu::WgpuConfiguration {
    use eframe::egui_wgpu::{WgpuSetup, WgpuSetupCreateNew};
    use eframe::wgpu;
    eframe::egui_wgpu::WgpuConfiguration {
        wgpu_setup: WgpuSetup::CreateNew(WgpuSetupCreateNew {
            device_descriptor: Arc::new(|adapter: &wgpu::Adapter| wgpu::DeviceDescriptor {
                label: Some("skyglow-viewer: egui and compute"),
                required_features: adapter.features()
                    & (wgpu::Features::TIMESTAMP_QUERY | wgpu::Features::SHADER_F64),
                required_limits: adapter.limits(),
                ..Default::default()
            }),
            ..WgpuSetupCreateNew::without_display_handle()
        }),
        ..Default::default()
    }
}

/// The scene the viewer starts with, named as every `skyglow` command takes it: a scene file (one
/// that cannot be used leaves the default scene and the reason in the window's messages), a
/// built-in scene's name, or a site.
fn initial_state(args: &Args) -> anyhow::Result<ViewerState> {
    let scene = args.scene.as_deref();
    if args.site.is_none() && scene.is_none_or(|s| std::path::Path::new(s).exists()) {
        return Ok(ViewerState::open_or_default(
            scene.map(std::path::Path::new),
        ));
    }
    let named = SceneArg {
        scene,
        site: args.site.as_deref(),
        radius_km: args.radius_km,
        people_per_km2: args.people_per_km2,
    }
    .resolve()?;
    for note in &named.notes {
        eprintln!("skyglow-viewer: {note}");
    }
    Ok(ViewerState::named(named.scene, named.name))
}

fn run(args: Args) -> anyhow::Result<Option<String>> {
    let mut state = initial_state(&args)?;
    if let Some(m) = state
        .messages()
        .iter()
        .find(|m| m.kind == skyglow_viewer::state::MessageKind::Error)
    {
        eprintln!("skyglow-viewer: {}", m.text);
    }
    state.view.kind = CameraKind::from_name(&args.camera).ok_or_else(|| anyhow!("camera"))?;
    state.display.mode = DisplayMode::from_name(&args.display).ok_or_else(|| anyhow!("display"))?;
    state
        .set_method(&args.method)
        .map_err(|e| anyhow!("--method: {e}"))?;
    let choice =
        skyglow_gpu::Backend::from_name(&args.backend).ok_or_else(|| anyhow!("backend"))?;
    let threads = args.threads.unwrap_or_else(|| {
        std::thread::available_parallelism().map_or(1, |n| n.get().saturating_sub(1).max(1))
    });
    let cpu = CpuBackend::with_threads(threads).map_err(|e| anyhow!("--threads: {e}"))?;
    let screenshot = args.screenshot.map(|path| ScreenshotPlan {
        sidecar_path: args
            .sidecar
            .clone()
            .unwrap_or_else(|| ScreenshotPlan::default_sidecar(&path)),
        path,
        exit_after: args.exit_after_render,
    });
    let waits = screenshot.is_some() || args.exit_after_render;
    let outcome: Outcome = Arc::default();
    let renderer = match args.renderer.as_str() {
        "glow" => eframe::Renderer::Glow,
        _ => eframe::Renderer::Wgpu,
    };
    let options = eframe::NativeOptions {
        viewport: egui::ViewportBuilder::default()
            .with_inner_size([args.window.0, args.window.1])
            .with_min_inner_size([640.0, 400.0])
            .with_title("skyglow viewer")
            .with_drag_and_drop(true),
        renderer,
        wgpu_options: wgpu_options(),
        ..Default::default()
    };
    let shared = outcome.clone();
    let timeout = Duration::from_secs(args.timeout_s);
    let exit_after_render = args.exit_after_render;
    eframe::run_native(
        "skyglow-viewer",
        options,
        Box::new(move |cc| {
            let wgpu = cc.wgpu_render_state.as_ref();
            let renderer_name = match wgpu {
                Some(w) => {
                    let info = w.adapter.get_info();
                    format!("wgpu ({:?}, {})", info.backend, info.name)
                }
                None => "glow".to_string(),
            };
            let (backend, said) = select_backend(choice, wgpu, cpu);
            eprintln!("skyglow-viewer: {said}");
            let app_options = AppOptions {
                screenshot,
                exit_after_render,
                timeout,
                renderer: renderer_name,
                outcome: shared,
            };
            Ok(Box::new(ViewerApp::new(
                &cc.egui_ctx,
                state,
                backend,
                Some(said),
                app_options,
            )))
        }),
    )
    .map_err(|e| {
        anyhow!(
            "cannot open the window ({e}); under X without a GPU try `--renderer glow`, \
             and in CI run under xvfb-run"
        )
    })?;
    if !waits {
        return Ok(None);
    }
    let result = outcome
        .lock()
        .map_err(|_| anyhow!("the window's outcome was lost"))?
        .clone()
        .unwrap_or_else(|| Err("the window closed before the full-resolution frame".into()));
    result
        .map(Some)
        .map_err(|e| anyhow!(e))
        .context("screenshot run")
}

fn main() -> ExitCode {
    let args = Args::parse();
    // The kernels many towns share are kept between runs in the user's cache directory.
    skyglow_core::fast::cache::KernelCache::user().install();
    match run(args) {
        Ok(Some(message)) => {
            println!("skyglow-viewer: {message}");
            ExitCode::SUCCESS
        }
        Ok(None) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("skyglow-viewer: {e:#}");
            ExitCode::FAILURE
        }
    }
}
