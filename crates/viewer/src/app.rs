//! The window: controls on the left, the city table and the map on the right, the sky view in the
//! middle and the messages below. It draws the state and turns input into state changes; every
//! render happens on the worker thread.

use crate::backend::Backend;
use crate::display::{DisplayMode, Scale, colour_legend_grey, colourize, colourize_colour};
use crate::map::{self, MapState};
use crate::report::{ReportRun, report_method};
use crate::screenshot::{self, ScreenshotPlan, Sidecar};
use crate::site::{LoadStatus, SiteLoad, SitePicker};
use crate::state::{CityEdit, Effect, ExportKind, MessageKind, ViewerState};
use crate::view::{CameraKind, MAX_ALLSKY_ZOOM, MAX_FOV_DEG, MIN_FOV_DEG, MIN_PITCH_DEG};
use crate::worker::{ColourFrame, RenderRequest, RenderWorker};
use eframe::egui::{
    self, Align2, Color32, ColorImage, FontId, Pos2, Rect, RichText, Sense, Stroke, TextureHandle,
    TextureOptions, Vec2,
};
use skyglow_core::Frame;
use skyglow_core::plan::CityModel;
use skyglow_core::scene::CityPosition;
use skyglow_core::sky::Direction;
use skyglow_core::{AerosolPhase, EffectSetting, KReference, Scene};
use skyglow_model::methods::METHOD_NAMES;
use skyglow_model::spectrum::BUILTIN_LAMPS;
use skyglow_model::units::cd_m2_to_mag_arcsec2;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

/// The most pixels rendered for the sky view (the view is rendered at a lower resolution beyond).
const MAX_FRAME_PIXELS: f64 = 1.5e6;

/// How a run of the app ended, for `main`'s exit status (screenshot runs).
pub type Outcome = Arc<Mutex<Option<Result<String, String>>>>;

/// What the command line asks of the window.
pub struct AppOptions {
    /// Take a screenshot once the full-resolution frame is on screen.
    pub screenshot: Option<ScreenshotPlan>,
    /// Close once the full-resolution frame is on screen (after the screenshot, if any).
    pub exit_after_render: bool,
    /// Give up (and close with an error) if no full-resolution frame came by then.
    pub timeout: Duration,
    /// The window's renderer, for the sidecar ("wgpu (Vulkan)", "glow").
    pub renderer: String,
    /// Where the end of a screenshot run is reported.
    pub outcome: Outcome,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum ShotPhase {
    /// Waiting for the full-resolution frame of the current view.
    Waiting,
    /// It is on screen; let a few frames be painted first.
    Settling(u32),
    /// Asked egui for the screenshot.
    Requested,
    /// Finished.
    Done,
}

type Captured = Arc<Mutex<Option<Arc<ColorImage>>>>;

struct ShotJob {
    phase: ShotPhase,
    started: Instant,
    captured: Captured,
    sidecar: Option<Sidecar>,
}

/// A section of the controls panel.
type Section = fn(&mut ViewerApp, &mut egui::Ui);

/// The sky view's texture and how it was made.
struct SkyTexture {
    handle: TextureHandle,
    scale: Scale,
}

/// Paths typed into the window (there is no file dialog: see the README).
struct Paths {
    scene: String,
    exr: String,
    png: String,
}

/// How smoothly the window runs: the longest `ui` call and the longest gap between frames.
#[derive(Debug, Clone, Copy, Default)]
struct UiTiming {
    frames: u64,
    last_start: Option<Instant>,
    longest_ui: Duration,
    longest_gap: Duration,
}

impl UiTiming {
    fn start(&mut self) -> Instant {
        let now = Instant::now();
        if let Some(last) = self.last_start {
            let gap = now - last;
            // The first frames include the window's creation.
            if self.frames > 3 {
                self.longest_gap = self.longest_gap.max(gap);
            }
        }
        self.last_start = Some(now);
        self.frames += 1;
        now
    }

    fn end(&mut self, started: Instant) {
        if self.frames > 3 {
            self.longest_ui = self.longest_ui.max(started.elapsed());
        }
    }
}

/// The app.
pub struct ViewerApp {
    state: ViewerState,
    worker: Option<RenderWorker>,
    submitted: Option<RenderRequest>,
    texture: Option<SkyTexture>,
    texture_display: Option<crate::display::DisplaySettings>,
    paths: Paths,
    name_draft: Option<(usize, String)>,
    map: MapState,
    pinned: Option<Direction>,
    render_scale: f32,
    /// The sky view's rectangle (points) and the full-resolution frame it shows.
    sky: Option<(Rect, Frame)>,
    exports: Vec<Receiver<Result<String, String>>>,
    /// The site picker's fields, and the site's cities being read.
    site: SitePicker,
    site_load: Option<SiteLoad>,
    /// The report panel's report being computed.
    report_run: Option<ReportRun>,
    options: AppOptions,
    shot: Option<ShotJob>,
    title: String,
    timing: UiTiming,
}

impl ViewerApp {
    /// The app for `state`, rendering with `backend` (`note`: a message for the window, such as
    /// which backend renders and why).
    pub fn new(
        ctx: &egui::Context,
        mut state: ViewerState,
        backend: Box<dyn Backend>,
        note: Option<String>,
        options: AppOptions,
    ) -> Self {
        if let Some(note) = note {
            state.push_message(MessageKind::Info, note);
        }
        let repaint = ctx.clone();
        let worker = match RenderWorker::spawn(backend, Box::new(move || repaint.request_repaint()))
        {
            Ok(w) => Some(w),
            Err(e) => {
                state.push_message(
                    MessageKind::Error,
                    format!("cannot start the render thread: {e}"),
                );
                None
            }
        };
        let scene_path = state
            .scene_path()
            .map_or("scene.toml".to_string(), |p| p.display().to_string());
        let stem = state
            .scene_path()
            .and_then(|p| p.file_stem())
            .map_or("sky".to_string(), |s| s.to_string_lossy().into_owned());
        let shot = (options.screenshot.is_some() || options.exit_after_render).then(|| ShotJob {
            phase: ShotPhase::Waiting,
            started: Instant::now(),
            captured: Arc::default(),
            sidecar: None,
        });
        ViewerApp {
            state,
            worker,
            submitted: None,
            texture: None,
            texture_display: None,
            paths: Paths {
                scene: scene_path,
                exr: format!("{stem}.exr"),
                png: format!("{stem}.png"),
            },
            name_draft: None,
            map: MapState::new(),
            pinned: None,
            render_scale: 1.0,
            sky: None,
            exports: Vec::new(),
            site: SitePicker::default(),
            site_load: None,
            report_run: None,
            options,
            shot,
            title: String::new(),
            timing: UiTiming::default(),
        }
    }

    /// The state (for the screenshot run and tests).
    pub fn state(&self) -> &ViewerState {
        &self.state
    }

    fn poll(&mut self, ctx: &egui::Context) {
        if let Some(worker) = &self.worker {
            for event in worker.poll() {
                self.state.receive(event);
            }
        }
        let mut still = Vec::new();
        for rx in self.exports.drain(..) {
            match rx.try_recv() {
                Ok(Ok(m)) => self.state.push_message(MessageKind::Info, m),
                Ok(Err(m)) => self.state.push_message(MessageKind::Error, m),
                Err(TryRecvError::Empty) => still.push(rx),
                Err(TryRecvError::Disconnected) => self
                    .state
                    .push_message(MessageKind::Error, "an export stopped without finishing"),
            }
        }
        self.exports = still;
        self.poll_site(ctx);
        self.poll_report(ctx);
        let dropped: Vec<PathBuf> = ctx.input(|i| {
            i.raw
                .dropped_files
                .iter()
                .map(|f| f.path().to_path_buf())
                .collect()
        });
        for path in dropped {
            if self.state.open(&path).is_ok() {
                self.paths.scene = path.display().to_string();
            }
        }
    }

    /// Take in the site's scene once it has been read.
    fn poll_site(&mut self, ctx: &egui::Context) {
        let Some(load) = &self.site_load else {
            return;
        };
        match load.poll() {
            // The reading thread does not wake the window: look again shortly.
            LoadStatus::Running(..) => ctx.request_repaint_after(Duration::from_millis(100)),
            LoadStatus::Done(result) => {
                let site = load.site.clone();
                self.site_load = None;
                match result {
                    Ok(scene) => {
                        self.state.take_site_scene(&site, scene);
                        self.map = MapState::new();
                        self.name_draft = None;
                    }
                    Err(why) => self.state.push_message(
                        MessageKind::Error,
                        format!("cannot load the site {}: {why}", site.name),
                    ),
                }
            }
        }
    }

    fn load_site(&mut self) {
        let started = self
            .site
            .position()
            .and_then(|site| Ok((site, self.site.radius()?)))
            .and_then(|(site, radius)| SiteLoad::start(site, radius, self.state.scene()));
        match started {
            Ok(load) => self.site_load = Some(load),
            Err(why) => self
                .state
                .push_message(MessageKind::Error, format!("loading a site refused: {why}")),
        }
    }

    /// Start the report once the sky has converged; take it in when it is ready.
    fn poll_report(&mut self, ctx: &egui::Context) {
        if let Some(run) = &self.report_run {
            match run.poll() {
                Some(result) => {
                    let revision = run.revision;
                    self.report_run = None;
                    self.state.receive_report(revision, result);
                }
                None => ctx.request_repaint_after(Duration::from_millis(200)),
            }
        }
        if let Some(revision) = self.state.report_due() {
            let scene = self.state.scene().clone();
            let method = report_method(&self.state.method(), &scene);
            let grid = skyglow_core::products::indicators::GridSpec::REPORT;
            match ReportRun::start(scene, method, grid, revision) {
                Ok(run) => {
                    self.state.report_started(revision);
                    self.report_run = Some(run);
                }
                Err(why) => self.state.receive_report(revision, Err(why)),
            }
        }
    }

    fn site_controls(&mut self, ui: &mut egui::Ui) {
        let loading = self.site_load.as_ref().map(SiteLoad::progress);
        if crate::panels::site_picker(ui, &mut self.site, loading) {
            self.load_site();
        }
    }

    fn report_controls(&mut self, ui: &mut egui::Ui) {
        let running = self.report_run.as_ref().map(ReportRun::elapsed);
        crate::panels::report_panel(ui, &mut self.state, running);
    }

    fn update_title(&mut self, ctx: &egui::Context) {
        let title = format!(
            "skyglow viewer — {}{}",
            self.state.scene_name(),
            if self.state.unsaved() { " *" } else { "" }
        );
        if title != self.title {
            ctx.send_viewport_cmd(egui::ViewportCommand::Title(title.clone()));
            self.title = title;
        }
    }

    fn submit_if_changed(&mut self, frame: Frame) {
        let request = self.state.render_request(frame);
        if self.submitted.as_ref() != Some(&request)
            && let Some(worker) = &mut self.worker
        {
            worker.submit(request.clone());
            self.submitted = Some(request);
        }
    }

    /// Whether the full-resolution frame of the current request is on screen (in the colour mode:
    /// its full-resolution colour frame too).
    fn current_frame_is_final(&self) -> bool {
        let (Some(worker), Some(shown)) = (&self.worker, &self.state.render.shown) else {
            return false;
        };
        let latest = worker.latest_generation();
        let colour_done = self.state.display.mode != DisplayMode::Colour
            || self
                .state
                .render
                .colour
                .as_ref()
                .is_some_and(|c| c.report.is_final && c.report.generation == latest);
        shown.is_final && shown.generation == latest && colour_done
    }

    /// The colour frame to draw: in the colour mode, the newest one if it shows the view being
    /// rendered (an edit's stale one included); a frame of another view waits for its own.
    fn colour_on_screen(&self) -> Option<&ColourFrame> {
        let c = self.state.render.colour.as_ref()?;
        let request = self.submitted.as_ref()?;
        (self.state.display.mode == DisplayMode::Colour
            && c.report.frame == request.frame.scaled(c.report.scale))
        .then_some(c)
    }

    fn update_texture(&mut self, ctx: &egui::Context) {
        let display = self.state.display;
        let Some(shown) = &self.state.render.shown else {
            return;
        };
        if !self.state.render.image_changed && self.texture_display == Some(display) {
            return;
        }
        // The colour mode shows the luminance as grey light until its colour frame is there.
        let ((rgba, scale), source) = match self.colour_on_screen() {
            Some(c) => (
                colourize_colour(&c.report.image, Some(&c.bands), &display),
                &c.report.image,
            ),
            None => (colourize(&shown.image, &display), &shown.image),
        };
        let image = ColorImage::from_rgba_unmultiplied([source.width, source.height], &rgba);
        match &mut self.texture {
            Some(t) => {
                t.handle.set(image, TextureOptions::LINEAR);
                t.scale = scale;
            }
            None => {
                self.texture = Some(SkyTexture {
                    handle: ctx.load_texture("sky", image, TextureOptions::LINEAR),
                    scale,
                });
            }
        }
        self.state.render.image_changed = false;
        self.texture_display = Some(display);
    }

    // ---------------------------------------------------------------- left panel

    fn controls(&mut self, ui: &mut egui::Ui) {
        egui::ScrollArea::vertical().show(ui, |ui| {
            let sections: [(&str, Section); 7] = [
                ("Scene file", Self::file_controls),
                ("Site", Self::site_controls),
                ("View", Self::view_controls),
                ("Display", Self::display_controls),
                ("Atmosphere and effects", Self::atmosphere_controls),
                ("Quality", Self::quality_controls),
                ("Report", Self::report_controls),
            ];
            for (title, show) in sections {
                egui::CollapsingHeader::new(title)
                    .default_open(true)
                    .show(ui, |ui| show(self, ui));
            }
        });
    }

    fn file_controls(&mut self, ui: &mut egui::Ui) {
        let name = format!(
            "{}{}",
            self.state.scene_name(),
            if self.state.unsaved() {
                " (unsaved changes)"
            } else {
                ""
            }
        );
        ui.label(RichText::new(name).strong());
        ui.horizontal(|ui| {
            ui.label("TOML");
            ui.add(egui::TextEdit::singleline(&mut self.paths.scene).desired_width(170.0));
        });
        ui.horizontal(|ui| {
            if ui.button("Open").clicked() {
                let path = PathBuf::from(self.paths.scene.trim());
                let _ = self.state.open(&path);
            }
            if ui.button("Save").clicked() {
                let path = PathBuf::from(self.paths.scene.trim());
                let _ = self.state.save(&path);
            }
            if ui
                .button("Default scene")
                .on_hover_text("the paper's Table 1")
                .clicked()
            {
                self.state.replace_scene(Scene::default(), None);
            }
        });
        ui.label(RichText::new("…or drop a scene file on the window.").weak());
        ui.separator();
        ui.horizontal(|ui| {
            ui.label("EXR");
            ui.add(egui::TextEdit::singleline(&mut self.paths.exr).desired_width(120.0));
            if ui.button("Export").clicked() {
                self.export(ExportKind::Exr);
            }
        });
        ui.horizontal(|ui| {
            ui.label("PNG");
            ui.add(egui::TextEdit::singleline(&mut self.paths.png).desired_width(120.0));
            if ui.button("Export").clicked() {
                self.export(ExportKind::Png);
            }
        });
    }

    fn export(&mut self, kind: ExportKind) {
        let text = match kind {
            ExportKind::Exr => &self.paths.exr,
            ExportKind::Png => &self.paths.png,
        };
        let path = PathBuf::from(text.trim());
        let Ok(job) = self.state.export_job(kind, &path) else {
            return;
        };
        let (tx, rx) = std::sync::mpsc::channel();
        // Off the UI thread: big images take a moment to compress.
        std::thread::spawn(move || {
            let _ = tx.send(job());
        });
        self.exports.push(rx);
    }

    fn view_controls(&mut self, ui: &mut egui::Ui) {
        let view = &mut self.state.view;
        ui.horizontal(|ui| {
            ui.label("Camera");
            for kind in CameraKind::ALL {
                ui.selectable_value(&mut view.kind, kind, kind.name());
            }
        });
        match view.kind {
            CameraKind::Perspective => {
                egui::Grid::new("perspective")
                    .num_columns(2)
                    .show(ui, |ui| {
                        ui.label("Azimuth (yaw)");
                        ui.add(
                            egui::DragValue::new(&mut view.yaw_deg)
                                .range(0.0..=360.0)
                                .suffix("°"),
                        );
                        ui.end_row();
                        ui.label("Elevation (pitch)");
                        ui.add(
                            egui::DragValue::new(&mut view.pitch_deg)
                                .range(MIN_PITCH_DEG..=90.0)
                                .suffix("°"),
                        );
                        ui.end_row();
                        ui.label("Field of view");
                        ui.add(
                            egui::Slider::new(&mut view.fov_deg, MIN_FOV_DEG..=MAX_FOV_DEG)
                                .suffix("°"),
                        );
                        ui.end_row();
                    });
            }
            CameraKind::AllSky => {
                ui.horizontal(|ui| {
                    ui.label("Zoom");
                    let mut zoom = view.zoom;
                    if ui
                        .add(egui::Slider::new(&mut zoom, 1.0..=MAX_ALLSKY_ZOOM).logarithmic(true))
                        .changed()
                        && let Some((_, frame)) = self.sky
                    {
                        view.zoom_by(zoom / view.zoom, frame.width, frame.height);
                    }
                });
            }
        }
        ui.horizontal(|ui| {
            if ui.button("Reset view").clicked() {
                *view = crate::view::SkyView {
                    kind: view.kind,
                    ..Default::default()
                };
            }
            ui.label("Resolution");
            ui.add(egui::Slider::new(&mut self.render_scale, 0.25..=1.0).show_value(true));
        });
        ui.label(
            RichText::new("Drag the sky to look around, scroll to zoom, click to pin a direction.")
                .weak(),
        );
    }

    fn display_controls(&mut self, ui: &mut egui::Ui) {
        let display = &mut self.state.display;
        for mode in DisplayMode::ALL {
            ui.radio_value(&mut display.mode, mode, mode.label());
        }
        match display.mode {
            DisplayMode::FalseColour | DisplayMode::Colour => {
                if display.mode == DisplayMode::Colour {
                    ui.label(
                        RichText::new(
                            "brightness logarithmic over the range, the light's own hue \
                             (as --colour-png); lamps: the city table",
                        )
                        .weak(),
                    );
                }
                ui.checkbox(&mut display.auto_range, "Fit the range to the image");
                ui.add_enabled_ui(!display.auto_range, |ui| {
                    ui.horizontal(|ui| {
                        ui.label("Bright");
                        ui.add(egui::DragValue::new(&mut display.range.bright).speed(0.05));
                        ui.label("Faint");
                        ui.add(egui::DragValue::new(&mut display.range.faint).speed(0.05));
                        ui.label("mag/arcsec²");
                    });
                });
                if display.range.faint <= display.range.bright + 0.1 {
                    display.range.faint = display.range.bright + 0.1;
                }
            }
            DisplayMode::ToneMapped => {
                ui.add(
                    egui::Slider::new(&mut display.exposure_ev, -8.0..=8.0)
                        .text("exposure (EV from auto)"),
                );
            }
        }
    }

    fn atmosphere_controls(&mut self, ui: &mut egui::Ui) {
        let atmosphere = self.state.scene().atmosphere;
        let mut k = atmosphere.k;
        if ui
            .add(egui::Slider::new(&mut k, 0.0..=10.0).text("K (aerosol clarity)"))
            .changed()
        {
            let _ = self.state.set_k(k);
        }
        let phases =
            [AerosolPhase::Garstang1986, AerosolPhase::Garstang1991].map(|p| (p, p.name()));
        if let Some(phase) = ui
            .horizontal(|ui| choose(ui, "Phase function", &phases, atmosphere.aerosol_phase))
            .inner
        {
            let _ = self.state.set_phase(phase);
        }
        let references = [KReference::SeaLevel, KReference::City].map(|r| (r, r.name()));
        if let Some(r) = ui
            .horizontal(|ui| choose(ui, "K refers to", &references, atmosphere.k_reference))
            .inner
        {
            let _ = self.state.set_k_reference(r);
        }
        ui.separator();
        let plan = self
            .state
            .render
            .plan
            .as_ref()
            .filter(|(revision, _)| *revision == self.state.revision())
            .map(|(_, p)| p.clone());
        egui::Grid::new("effects")
            .num_columns(3)
            .striped(true)
            .show(ui, |ui| {
                for effect in Effect::ALL {
                    let settings = [
                        (EffectSetting::Auto, "auto"),
                        (EffectSetting::On, "on"),
                        (EffectSetting::Off, "off"),
                    ];
                    let current = effect.setting(self.state.scene());
                    let label = effect.key().replace('_', " ");
                    if let Some(setting) = choose(ui, &label, &settings, current) {
                        let _ = self.state.set_effect(effect, setting);
                    }
                    match &plan {
                        Some(plan) => {
                            let d = effect.decision(plan);
                            let (mark, colour) = if d.enabled {
                                ("simulated", Color32::from_rgb(120, 200, 120))
                            } else {
                                ("left out", Color32::from_rgb(220, 160, 90))
                            };
                            let error = if d.estimated_error.is_nan() {
                                "error unknown".to_string()
                            } else {
                                format!("est. error {:.2} %", 100.0 * d.estimated_error)
                            };
                            ui.colored_label(colour, mark)
                                .on_hover_text(format!("{}; {error}", d.reason));
                        }
                        None => {
                            ui.label(RichText::new("planning…").weak());
                        }
                    }
                    ui.end_row();
                }
            });
        if let Some(plan) = &plan {
            ui.label(format!(
                "Plan: estimated error {:.3} % (tolerance {:.2} %)",
                100.0 * plan.estimated_error(),
                100.0 * plan.tolerance
            ))
            .on_hover_text("the sum of the estimates of what the plan leaves out; hover an effect for its reason");
            ui.label(RichText::new("Plan for the cities").strong());
            for c in &plan.cities {
                let model = match c.model {
                    CityModel::Point => "point",
                    CityModel::Disk => "disk",
                    CityModel::Culled => "culled",
                };
                ui.label(format!("{}: {model}", c.name))
                    .on_hover_text(format!(
                        "{} (est. error {:.2} %)",
                        c.reason,
                        100.0 * c.estimated_error
                    ));
            }
        }
    }

    fn quality_controls(&mut self, ui: &mut egui::Ui) {
        let method = self.state.method();
        ui.horizontal(|ui| {
            ui.label("Method");
            egui::ComboBox::from_id_salt("method")
                .selected_text(method.name())
                .show_ui(ui, |ui| {
                    for name in METHOD_NAMES {
                        if ui.selectable_label(method.name() == name, name).clicked() {
                            let _ = self.state.set_method(name);
                        }
                    }
                });
        });
        let mut tolerance = self.state.scene().render.tolerance;
        if ui
            .add(
                egui::Slider::new(&mut tolerance, 1e-4..=0.5)
                    .logarithmic(true)
                    .text("target error"),
            )
            .on_hover_text("the scene's [render] tolerance: the plan keeps to it, and it is the fast method's knob")
            .changed()
        {
            let _ = self.state.set_tolerance(tolerance);
        }
        if let Some(knob) = self.state.knob() {
            let mut value = knob.value;
            if ui
                .add(
                    egui::Slider::new(&mut value, knob.min..=knob.max)
                        .logarithmic(knob.logarithmic)
                        .text(knob.label),
                )
                .changed()
            {
                let _ = self.state.set_knob(value);
            }
        }
        ui.label(RichText::new(method.describe()).weak());
        ui.separator();
        let render = &self.state.render;
        if let Some(f) = &render.last_final {
            let per_px = f.render_time.as_secs_f64()
                / f.image.width.max(1) as f64
                / f.image.height.max(1) as f64;
            ui.label(format!(
                "Full frame: {}×{} in {} ({:.2} µs/pixel)",
                f.image.width,
                f.image.height,
                format_duration(f.render_time),
                per_px * 1e6
            ));
            ui.label(format!(
                "Request to full frame: {} · {:.3e} evaluations",
                format_duration(f.since_request),
                f.evaluations as f64
            ));
        }
        if let Some(p) = &render.preparation {
            let error = p.estimated_error.map_or(String::new(), |e| {
                format!(", self-checked to {:.3} %", 100.0 * e)
            });
            ui.label(format!(
                "Prepared ({}) in {}{error}{}",
                p.stage,
                format_duration(p.prepare_time),
                if p.more_to_come {
                    "; building the fast tables…"
                } else {
                    ""
                }
            ));
        }
        match (&render.probes, method.name()) {
            (_, "reference") => {
                ui.label("Estimated error: the reference is the ground truth");
            }
            (Some(p), _) => {
                ui.label(format!(
                    "Estimated error: max {:.3} %, mean {:.3} % ({} pixels checked against the reference)",
                    100.0 * p.max_relative_error,
                    100.0 * p.mean_relative_error,
                    p.probes
                ));
            }
            (None, _) => {
                ui.label(format!(
                    "Estimated error: target {:.2} % (checking…)",
                    100.0 * self.state.scene().render.tolerance
                ));
            }
        }
        if let Some(worker) = &self.worker {
            ui.label(RichText::new(format!("Backend: {}", worker.backend_name())).weak());
        }
        ui.label(RichText::new(format!("Window: {}", self.options.renderer)).weak());
        let t = &self.timing;
        ui.label(
            RichText::new(format!(
                "UI: longest frame {:.1} ms, longest gap {:.0} ms",
                t.longest_ui.as_secs_f64() * 1e3,
                t.longest_gap.as_secs_f64() * 1e3
            ))
            .weak(),
        )
        .on_hover_text("the window's own work per frame; renders run on the worker thread");
    }

    // ---------------------------------------------------------------- right panel

    fn cities(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.heading("Cities");
            if ui.button("+ Add city").clicked() {
                let _ = self.state.add_city();
            }
        });
        let mut edits: Vec<(usize, CityEdit)> = Vec::new();
        let mut remove = None;
        let scene = self.state.scene().clone();
        ui.horizontal(|ui| {
            ui.label("Lamp of cities without their own");
            let default = scene.emission.lamp.name.as_str();
            if let Some(Some(name)) = lamp_choice(ui, "default lamp", Some(default), None) {
                let _ = self.state.set_default_lamp(&name);
            }
        })
        .response
        .on_hover_text("[emission] lamp: the spectrum of the light (the colour display mode; the luminance is the lumens' whatever the lamp)");
        egui::ScrollArea::vertical()
            .max_height(0.45 * ui.available_height())
            .id_salt("cities")
            .show(ui, |ui| {
                egui::Grid::new("city table")
                    .num_columns(8)
                    .striped(true)
                    .spacing([6.0, 3.0])
                    .show(ui, |ui| {
                        for h in [
                            "name",
                            "east / lat",
                            "north / lon",
                            "people / lm",
                            "radius km",
                            "lm/person",
                            "lamp",
                            "",
                        ] {
                            ui.label(RichText::new(h).small().strong());
                        }
                        ui.end_row();
                        for (i, city) in scene.cities.iter().enumerate() {
                            self.city_row(ui, i, city, &scene, &mut edits, &mut remove);
                            ui.end_row();
                        }
                    });
            });
        for (i, edit) in edits {
            let _ = self.state.edit_city(i, edit);
        }
        if let Some(i) = remove {
            let _ = self.state.remove_city(i);
            self.name_draft = None;
        }
        ui.separator();
        ui.label(RichText::new("Map (north up; drag a city to move it, scroll to zoom)").weak());
        map::show(ui, &mut self.state, &mut self.map);
    }

    fn city_row(
        &mut self,
        ui: &mut egui::Ui,
        i: usize,
        city: &skyglow_core::City,
        scene: &Scene,
        edits: &mut Vec<(usize, CityEdit)>,
        remove: &mut Option<usize>,
    ) {
        let mut name = match &self.name_draft {
            Some((j, text)) if *j == i => text.clone(),
            _ => city.name.clone(),
        };
        let r = ui.add(egui::TextEdit::singleline(&mut name).desired_width(56.0));
        if r.changed() {
            self.name_draft = Some((i, name));
        }
        if r.lost_focus()
            && let Some((j, text)) = self.name_draft.take()
            && j == i
        {
            edits.push((i, CityEdit::Name(text)));
        }
        let number = |ui: &mut egui::Ui, value: f64, speed: f64, edit: fn(f64) -> CityEdit| {
            let mut v = value;
            let r = ui.add(egui::DragValue::new(&mut v).speed(speed).max_decimals(4));
            r.changed().then(|| edit(v))
        };
        let mut row: Vec<Option<CityEdit>> = Vec::new();
        match city.position {
            CityPosition::Local { east_km, north_km } => {
                row.push(number(ui, east_km, 0.05, CityEdit::EastKm));
                row.push(number(ui, north_km, 0.05, CityEdit::NorthKm));
            }
            CityPosition::Geographic {
                latitude_deg,
                longitude_deg,
            } => {
                row.push(number(ui, latitude_deg, 0.001, CityEdit::LatitudeDeg));
                row.push(number(ui, longitude_deg, 0.001, CityEdit::LongitudeDeg));
            }
        }
        match city.output {
            skyglow_core::scene::CityOutput::Population { population } => {
                row.push(number(
                    ui,
                    population,
                    (population * 0.005).max(1.0),
                    CityEdit::Population,
                ));
            }
            skyglow_core::scene::CityOutput::UpwardFlux { upward_flux_lm } => {
                row.push(number(
                    ui,
                    upward_flux_lm,
                    (upward_flux_lm * 0.005).max(1.0),
                    CityEdit::UpwardFluxLm,
                ));
            }
        }
        row.push(number(ui, city.radius_km, 0.02, CityEdit::RadiusKm));
        match city.output {
            skyglow_core::scene::CityOutput::Population { .. } => {
                let effective = city
                    .lumens_per_person
                    .unwrap_or(scene.emission.lumens_per_person);
                let r = number(ui, effective, 5.0, |v| CityEdit::LumensPerPerson(Some(v)));
                row.push(r);
            }
            skyglow_core::scene::CityOutput::UpwardFlux { .. } => {
                ui.label("—");
            }
        }
        let own = city.lamp.as_ref().map(|l| l.name.as_str());
        if let Some(choice) = lamp_choice(ui, ("lamp", i), own, Some("default")) {
            row.push(Some(CityEdit::Lamp(choice)));
        }
        if ui.small_button("×").on_hover_text("remove").clicked() {
            *remove = Some(i);
        }
        edits.extend(row.into_iter().flatten().map(|e| (i, e)));
    }

    // ---------------------------------------------------------------- sky view

    fn sky_view(&mut self, ui: &mut egui::Ui) {
        let legend_width = 96.0;
        // Three lines of readouts; the colour mode's line of its own, and room for its longer
        // readouts to wrap.
        let info_height = if self.state.display.mode == DisplayMode::Colour {
            96.0
        } else {
            58.0
        };
        let area = ui.available_rect_before_wrap();
        let rect = Rect::from_min_max(
            area.min,
            Pos2::new(
                (area.max.x - legend_width).max(area.min.x + 32.0),
                (area.max.y - info_height).max(area.min.y + 32.0),
            ),
        );
        let response = ui.allocate_rect(rect, Sense::click_and_drag());
        let ppp = ui.ctx().pixels_per_point();
        let mut px = f64::from(rect.width() * ppp * self.render_scale);
        let mut py = f64::from(rect.height() * ppp * self.render_scale);
        let limit = (MAX_FRAME_PIXELS / (px * py)).sqrt();
        if limit < 1.0 {
            px *= limit;
            py *= limit;
        }
        let (w, h) = ((px.round() as usize).max(8), (py.round() as usize).max(8));
        let to_frame_px = f64::from(w as f32 / rect.width().max(1.0));
        // Input first, so that this frame already asks for the new view.
        if response.dragged() {
            let d = response.drag_delta();
            self.state.view.drag(
                f64::from(d.x) * to_frame_px,
                f64::from(d.y) * to_frame_px,
                w,
                h,
            );
        }
        if response.hovered() {
            let (scroll, pinch) = ui.input(|i| (i.smooth_scroll_delta.y, i.zoom_delta()));
            let factor = f64::from((scroll * 0.003).exp() * pinch);
            if factor != 1.0 {
                self.state.view.zoom_by(factor, w, h);
            }
        }
        let frame = self.state.view.frame(w, h);
        self.sky = Some((rect, frame));
        self.submit_if_changed(frame);
        self.update_texture(ui.ctx());

        let painter = ui.painter_at(rect);
        painter.rect_filled(rect, 0.0, Color32::from_rgb(10, 10, 14));
        if let Some(t) = &self.texture {
            let uv = Rect::from_min_max(Pos2::ZERO, Pos2::new(1.0, 1.0));
            painter.image(t.handle.id(), rect, uv, Color32::WHITE);
        }
        let uv_of = |p: Pos2| {
            (
                f64::from((p.x - rect.min.x) / rect.width()),
                f64::from((p.y - rect.min.y) / rect.height()),
            )
        };
        let at = |uv: [f64; 2]| {
            Pos2::new(
                rect.min.x + uv[0] as f32 * rect.width(),
                rect.min.y + uv[1] as f32 * rect.height(),
            )
        };
        // Compass points on the horizon, and each city's azimuth just above it.
        let font = FontId::proportional(13.0);
        for (label, az) in [("N", 0.0), ("E", 90.0), ("S", 180.0), ("W", 270.0)] {
            if let Some(uv) = frame.position_of(Direction::from_degrees(86.0, az)) {
                painter.text(
                    at(uv),
                    Align2::CENTER_CENTER,
                    label,
                    font.clone(),
                    Color32::WHITE,
                );
            }
        }
        // Every city's azimuth is marked; the names only of those that light the sky most and do
        // not overlap a brighter one's (a site's scene has hundreds).
        let scene = self.state.scene();
        let cyan = Color32::from_rgb(120, 220, 255);
        let small = FontId::proportional(11.0);
        let mut names = Vec::new();
        for city in &scene.cities {
            let b = scene.bearing(city);
            if let Some(uv) =
                frame.position_of(Direction::from_degrees(80.0, b.azimuth_rad.to_degrees()))
            {
                let p = at(uv);
                painter.circle_stroke(p, 3.0, Stroke::new(1.0, cyan));
                names.push((
                    p,
                    city,
                    map::label_importance(map::city_light(city), b.distance_km),
                ));
            }
        }
        names.sort_by(|a, b| b.2.total_cmp(&a.2));
        let laid: Vec<_> = names
            .iter()
            .take(8 * map::MAX_LABELS)
            .map(|&(p, city, importance)| {
                let galley = painter.layout_no_wrap(city.name.clone(), small.clone(), cyan);
                let size = galley.size();
                let candidate = map::LabelCandidate {
                    anchor: p + Vec2::new(-0.5 * size.x, -5.0 - 0.5 * size.y),
                    size,
                    importance,
                };
                (candidate, galley)
            })
            .collect();
        let candidates: Vec<map::LabelCandidate> = laid.iter().map(|(c, _)| *c).collect();
        for k in map::place_labels(&candidates, rect, map::MAX_LABELS) {
            let (c, galley) = &laid[k];
            painter.galley(
                c.anchor - Vec2::new(0.0, 0.5 * c.size.y),
                galley.clone(),
                cyan,
            );
        }
        if let Some(dir) = self.pinned
            && let Some(uv) = frame.position_of(dir)
        {
            let p = at(uv);
            painter.circle_stroke(p, 6.0, Stroke::new(2.0, Color32::from_rgb(80, 255, 120)));
        }
        let hover = response.hover_pos().and_then(|p| {
            let (u, v) = uv_of(p);
            frame.direction_at(u, v)
        });
        if response.clicked()
            && let Some(p) = response.interact_pointer_pos()
        {
            let (u, v) = uv_of(p);
            self.pinned = frame.direction_at(u, v);
        }
        self.legend(
            ui,
            Rect::from_min_max(
                Pos2::new(rect.max.x + 6.0, rect.min.y),
                Pos2::new(area.max.x, rect.max.y),
            ),
        );

        // The readouts under the view.
        let info = Rect::from_min_max(Pos2::new(area.min.x, rect.max.y + 4.0), area.max);
        let mut info_ui = ui.new_child(egui::UiBuilder::new().max_rect(info));
        info_ui.label(self.readout("Pointer", hover));
        info_ui.label(self.readout("Pinned", self.pinned));
        info_ui.label(self.progress_line());
        if let Some(line) = self.colour_line() {
            info_ui.label(line);
        }
    }

    /// "zenith …, azimuth …: … cd/m² = … mag/arcsec²" for `dir`, read from the image on screen.
    fn readout(&self, what: &str, dir: Option<Direction>) -> String {
        let Some(dir) = dir else {
            return format!("{what}: —");
        };
        let place = format!(
            "{what}: zenith {:.1}°, azimuth {:.1}°",
            dir.zenith_rad.to_degrees(),
            dir.azimuth_rad.to_degrees()
        );
        let Some(shown) = &self.state.render.shown else {
            return place;
        };
        match screenshot::sample(shown, dir) {
            Some((l, _)) => {
                let mag = cd_m2_to_mag_arcsec2(l)
                    .map_or("no light".to_string(), |m| format!("{m:.2} mag/arcsec²"));
                let preview = if shown.scale > 1 {
                    format!(" (1/{} preview)", shown.scale)
                } else {
                    String::new()
                };
                format!(
                    "{place}: {l:.4e} cd/m² = {mag}{preview}{}",
                    self.bands_at(dir)
                )
            }
            None => format!("{place}: not in the image"),
        }
    }

    /// "; B … V … mag/arcsec², scotopic/photopic …" of the colour frame on screen in `dir` (empty without one).
    fn bands_at(&self, dir: Direction) -> String {
        let Some(c) = self.colour_on_screen() else {
            return String::new();
        };
        let Some(b) = screenshot::pixel_of(&c.report, dir).and_then(|(i, _)| c.bands.get(i)) else {
            return String::new();
        };
        let [mb, mv, _] = b.johnson_mag_arcsec2();
        let mag = |m: Option<f64>| m.map_or("—".to_string(), |m| format!("{m:.2}"));
        format!(
            "; B {} V {} mag/arcsec², scotopic/photopic {:.2}",
            mag(mb),
            mag(mv),
            b.scotopic_photopic_ratio()
        )
    }

    /// What the colour mode is doing: the level in progress, or the frame on screen and whether
    /// it is of the scene as it is now.
    fn colour_line(&self) -> Option<String> {
        if self.state.display.mode != DisplayMode::Colour {
            return None;
        }
        let latest = self.worker.as_ref().map(|w| w.latest_generation());
        let progress = self
            .state
            .render
            .colour_progress
            .filter(|(g, _, _)| Some(*g) == latest);
        let shown = self.state.shown_colour();
        let on_screen = match shown {
            Some((c, current)) => format!(
                "colour: {} in {} ({} node skies{}{})",
                if c.report.scale > 1 {
                    format!("1/{} preview", c.report.scale)
                } else {
                    "full resolution".to_string()
                },
                format_duration(c.report.render_time),
                c.skies,
                if current {
                    ""
                } else {
                    ", of an earlier version of the scene"
                },
                if self.colour_on_screen().is_some() {
                    ""
                } else {
                    ", another view"
                },
            ),
            None => "colour: none yet (grey: the luminance)".to_string(),
        };
        Some(match progress {
            Some((_, scale, fraction)) => format!(
                "{on_screen} · rendering the {} colour level… {:.0} %",
                if scale > 1 {
                    format!("1/{scale}")
                } else {
                    "full-resolution".to_string()
                },
                100.0 * fraction
            ),
            None => on_screen,
        })
    }

    fn progress_line(&self) -> String {
        let Some(shown) = &self.state.render.shown else {
            return "rendering…".to_string();
        };
        let waiting =
            self.state.render.waiting == self.worker.as_ref().map(|w| w.latest_generation());
        let status = if self.current_frame_is_final() {
            "done".to_string()
        } else if waiting && shown.generation == self.state.render.waiting.unwrap_or(0) {
            format!(
                "1/{} preview; full resolution once the fast tables are built…",
                shown.scale
            )
        } else if shown.is_final {
            "updating…".to_string()
        } else {
            format!("refining (1/{} resolution)…", shown.scale)
        };
        format!(
            "Frame {}×{} in {} · {} · {status}",
            shown.image.width,
            shown.image.height,
            format_duration(shown.render_time),
            shown.method
        )
    }

    fn legend(&self, ui: &mut egui::Ui, rect: Rect) {
        let Some(t) = &self.texture else {
            return;
        };
        let painter = ui.painter_at(rect);
        let text = ui.visuals().text_color();
        let bar = Rect::from_min_max(
            Pos2::new(rect.min.x + 4.0, rect.min.y + 34.0),
            Pos2::new(rect.min.x + 22.0, rect.max.y - 12.0),
        );
        let steps = 128;
        let colour_at = |t: f64| -> Color32 {
            match &self.texture.as_ref().map(|t| t.scale) {
                Some(Scale::ToneMap { .. }) => {
                    let v = (t.powf(1.0 / 2.2) * 255.0).round() as u8;
                    Color32::from_gray(v)
                }
                Some(Scale::Colour(range)) => Color32::from_gray(colour_legend_grey(t, *range)),
                _ => {
                    let [r, g, b] = skyglow_output::magma(t);
                    Color32::from_rgb(r, g, b)
                }
            }
        };
        for k in 0..steps {
            let t0 = k as f32 / steps as f32;
            let y1 = bar.max.y - t0 * bar.height();
            let y0 = bar.max.y - (k + 1) as f32 / steps as f32 * bar.height();
            let band = Rect::from_min_max(Pos2::new(bar.min.x, y0), Pos2::new(bar.max.x, y1 + 0.5));
            painter.rect_filled(band, 0.0, colour_at(f64::from(t0) + 0.5 / f64::from(steps)));
        }
        let font = FontId::proportional(11.0);
        let tick = |t: f64, label: String| {
            let y = bar.max.y - t as f32 * bar.height();
            painter.line_segment(
                [Pos2::new(bar.max.x, y), Pos2::new(bar.max.x + 4.0, y)],
                Stroke::new(1.0, text),
            );
            painter.text(
                Pos2::new(bar.max.x + 6.0, y),
                Align2::LEFT_CENTER,
                label,
                font.clone(),
                text,
            );
        };
        match t.scale {
            Scale::Magnitudes(range) | Scale::Colour(range) => {
                painter.text(
                    rect.min,
                    Align2::LEFT_TOP,
                    "mag/\narcsec²",
                    font.clone(),
                    text,
                );
                let span = range.faint - range.bright;
                let step = if span > 12.0 {
                    2.0
                } else if span > 0.0 {
                    1.0
                } else {
                    return;
                };
                let mut m = range.bright.ceil();
                while m <= range.faint + 1e-9 {
                    tick((range.faint - m) / span, format!("{m:.0}"));
                    m += step;
                }
            }
            Scale::ToneMap { exposure_per_cd_m2 } => {
                painter.text(rect.min, Align2::LEFT_TOP, "cd/m²", font.clone(), text);
                for v in [0.1, 0.3, 0.5, 0.7, 0.9] {
                    let l = Scale::tone_map_luminance(exposure_per_cd_m2, v);
                    tick(v, format!("{l:.1e}"));
                }
            }
        }
    }

    // ---------------------------------------------------------------- messages

    fn messages(&mut self, ui: &mut egui::Ui) {
        ui.horizontal(|ui| {
            ui.label(RichText::new("Messages").strong());
            if ui.small_button("clear").clicked() {
                self.state.clear_messages();
            }
        });
        egui::ScrollArea::vertical()
            .stick_to_bottom(true)
            .max_height(70.0)
            .show(ui, |ui| {
                if self.state.messages().is_empty() {
                    ui.label(RichText::new("none").weak());
                }
                for m in self.state.messages() {
                    let colour = match m.kind {
                        MessageKind::Info => ui.visuals().text_color(),
                        MessageKind::Error => Color32::from_rgb(255, 110, 100),
                    };
                    let text = if m.count > 1 {
                        format!("{} (×{})", m.text, m.count)
                    } else {
                        m.text.clone()
                    };
                    ui.colored_label(colour, text);
                }
            });
    }

    // ---------------------------------------------------------------- screenshot runs

    fn screenshot_step(&mut self, ctx: &egui::Context) {
        let Some(mut job) = self.shot.take() else {
            return;
        };
        ctx.request_repaint();
        if job.phase != ShotPhase::Done && job.started.elapsed() > self.options.timeout {
            self.finish(
                ctx,
                Err(format!(
                    "no full-resolution frame within {} s",
                    self.options.timeout.as_secs()
                )),
            );
            job.phase = ShotPhase::Done;
        }
        match job.phase {
            ShotPhase::Waiting => {
                if self.current_frame_is_final() && !self.state.render.image_changed {
                    job.phase = ShotPhase::Settling(0);
                }
            }
            ShotPhase::Settling(n) if n < 3 => job.phase = ShotPhase::Settling(n + 1),
            ShotPhase::Settling(_) => match &self.options.screenshot {
                None => {
                    self.finish(ctx, Ok("the full-resolution frame is on screen".into()));
                    job.phase = ShotPhase::Done;
                }
                Some(_) => {
                    job.sidecar = self.sidecar(ctx);
                    let captured = job.captured.clone();
                    let repaint = ctx.clone();
                    ctx.request_screenshot(move |image| {
                        if let Ok(mut slot) = captured.lock() {
                            *slot = Some(image);
                        }
                        repaint.request_repaint();
                    });
                    job.phase = ShotPhase::Requested;
                }
            },
            ShotPhase::Requested => {
                let image = job.captured.lock().ok().and_then(|mut slot| slot.take());
                if let (Some(image), Some(plan)) = (image, self.options.screenshot.clone()) {
                    let result = match &mut job.sidecar {
                        Some(sidecar) => {
                            sidecar.image_size = image.size;
                            let rgba: Vec<u8> =
                                image.pixels.iter().flat_map(|c| c.to_array()).collect();
                            screenshot::save(&plan, image.size, &rgba, sidecar)
                        }
                        None => Err("the sky view was not drawn".into()),
                    };
                    self.finish(ctx, result);
                    job.phase = ShotPhase::Done;
                }
            }
            ShotPhase::Done => {}
        }
        self.shot = Some(job);
    }

    fn finish(&mut self, ctx: &egui::Context, result: Result<String, String>) {
        match &result {
            Ok(m) => self.state.push_message(MessageKind::Info, m.clone()),
            Err(m) => self.state.push_message(MessageKind::Error, m.clone()),
        }
        if let Ok(mut slot) = self.options.outcome.lock() {
            *slot = Some(result);
        }
        if self.options.exit_after_render {
            ctx.send_viewport_cmd(egui::ViewportCommand::Close);
        }
    }

    fn sidecar(&self, ctx: &egui::Context) -> Option<Sidecar> {
        let (rect, _) = self.sky?;
        let shown = self.state.render.shown.as_ref()?;
        let plan = self.options.screenshot.as_ref()?;
        let ppp = ctx.pixels_per_point();
        let rect_px = [
            f64::from(rect.min.x * ppp),
            f64::from(rect.min.y * ppp),
            f64::from(rect.width() * ppp),
            f64::from(rect.height() * ppp),
        ];
        let scene = self.state.scene();
        let found = screenshot::bright_and_opposite(scene, shown);
        let (bright_city, toward, away) = match found {
            Some((name, [t, a])) => (Some(name), Some(t.locate(rect_px)), Some(a.locate(rect_px))),
            None => (None, None, None),
        };
        Some(Sidecar {
            screenshot: plan.path.display().to_string(),
            image_size: [0, 0],
            pixels_per_point: ppp,
            sky_rect: rect_px,
            camera: self.state.view.kind.name().to_string(),
            display: self.state.display.mode.name().to_string(),
            method: shown.method.clone(),
            backend: shown.backend.clone(),
            renderer: self.options.renderer.clone(),
            scene: self.state.scene_name().to_string(),
            frame_size: [shown.image.width, shown.image.height],
            render_ms: shown.render_time.as_secs_f64() * 1e3,
            since_request_ms: shown.since_request.as_secs_f64() * 1e3,
            bright_city,
            toward,
            away,
            ui_frames: self.timing.frames,
            ui_longest_frame_ms: self.timing.longest_ui.as_secs_f64() * 1e3,
            ui_longest_gap_ms: self.timing.longest_gap.as_secs_f64() * 1e3,
        })
    }
}

/// The lamp combo boxes' width, points: the longest built-in name fits, the city table stays
/// narrow enough to leave the sky view its room.
const LAMP_COMBO_WIDTH: f32 = 76.0;

/// A combo box of the built-in lamps (and `current`, a lamp file's name, if it is not one of
/// them), with "the scene's default" (`None`) first when `default` labels it; the lamp picked, if
/// it is not `current`.
fn lamp_choice(
    ui: &mut egui::Ui,
    id: impl egui::AsIdSalt,
    current: Option<&str>,
    default: Option<&str>,
) -> Option<Option<String>> {
    let mut options: Vec<(Option<&str>, &str, &str)> = Vec::new();
    if let Some(label) = default {
        options.push((None, label, "the scene's [emission] lamp"));
    }
    options.extend(
        BUILTIN_LAMPS
            .iter()
            .map(|(n, _, what)| (Some(*n), *n, *what)),
    );
    if let Some(name) = current
        && !options.iter().any(|(n, _, _)| *n == Some(name))
    {
        options.push((Some(name), name, "a lamp file"));
    }
    let selected = options
        .iter()
        .find(|(n, _, _)| *n == current)
        .map_or("?", |(_, label, _)| *label);
    let mut chosen = None;
    egui::ComboBox::from_id_salt(id)
        .width(LAMP_COMBO_WIDTH)
        .selected_text(selected)
        .show_ui(ui, |ui| {
            for &(name, label, what) in &options {
                if ui
                    .selectable_label(name == current, label)
                    .on_hover_text(what)
                    .clicked()
                    && name != current
                {
                    chosen = Some(name.map(str::to_string));
                }
            }
        });
    chosen
}

/// A label and a row of exclusive choices; the one clicked, if it is not `current`.
fn choose<T: Copy + PartialEq>(
    ui: &mut egui::Ui,
    label: &str,
    options: &[(T, &str)],
    current: T,
) -> Option<T> {
    ui.label(label);
    let mut chosen = None;
    ui.horizontal(|ui| {
        for &(value, text) in options {
            if ui.selectable_label(current == value, text).clicked() && value != current {
                chosen = Some(value);
            }
        }
    });
    chosen
}

/// "12 ms", "1.25 s".
fn format_duration(d: Duration) -> String {
    let s = d.as_secs_f64();
    if s < 1.0 {
        format!("{:.0} ms", s * 1e3)
    } else {
        format!("{s:.2} s")
    }
}

impl eframe::App for ViewerApp {
    fn ui(&mut self, ui: &mut egui::Ui, _frame: &mut eframe::Frame) {
        let started = self.timing.start();
        let ctx = ui.ctx().clone();
        self.poll(&ctx);
        egui::Panel::left("controls")
            .resizable(true)
            .default_size(300.0)
            .show(ui, |ui| self.controls(ui));
        egui::Panel::right("cities")
            .resizable(true)
            .default_size(350.0)
            .show(ui, |ui| self.cities(ui));
        egui::Panel::bottom("messages")
            .resizable(true)
            .default_size(90.0)
            .show(ui, |ui| self.messages(ui));
        egui::CentralPanel::default().show(ui, |ui| self.sky_view(ui));
        self.screenshot_step(&ctx);
        self.update_title(&ctx);
        self.timing.end(started);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::CpuBackend;
    use skyglow_core::scene::CityPosition;

    /// The app without a window: egui runs headless, input is made up.
    struct Harness {
        ctx: egui::Context,
        app: ViewerApp,
        frame: eframe::Frame,
        time: f64,
    }

    impl Harness {
        fn new(state: ViewerState) -> Self {
            let ctx = egui::Context::default();
            let options = AppOptions {
                screenshot: None,
                exit_after_render: false,
                timeout: Duration::from_secs(600),
                renderer: "none (headless)".into(),
                outcome: Outcome::default(),
            };
            let app = ViewerApp::new(&ctx, state, Box::new(CpuBackend::default()), None, options);
            let mut h = Harness {
                ctx,
                app,
                frame: eframe::Frame::_new_kittest(),
                time: 0.0,
            };
            for _ in 0..3 {
                h.step(Vec::new());
            }
            h
        }

        fn step(&mut self, events: Vec<egui::Event>) {
            let raw = egui::RawInput {
                screen_rect: Some(Rect::from_min_size(Pos2::ZERO, Vec2::new(1280.0, 800.0))),
                time: Some(self.time),
                events,
                ..Default::default()
            };
            self.time += 1.0 / 30.0;
            let (app, frame) = (&mut self.app, &mut self.frame);
            let mut output = self.ctx.run_ui(raw, |ui| eframe::App::ui(app, ui, frame));
            // No renderer takes the textures here.
            output.textures_delta.clear();
        }

        /// Press at `from`, move to `to` in a few steps, release.
        fn drag(&mut self, from: Pos2, to: Pos2) {
            let button = |pos, pressed| egui::Event::PointerButton {
                pos,
                button: egui::PointerButton::Primary,
                pressed,
                modifiers: egui::Modifiers::NONE,
            };
            self.step(vec![egui::Event::PointerMoved(from)]);
            self.step(vec![button(from, true)]);
            for k in 1..=6 {
                let p = from + (to - from) * (k as f32 / 6.0);
                self.step(vec![egui::Event::PointerMoved(p)]);
            }
            self.step(vec![button(to, false)]);
            self.step(Vec::new());
        }
    }

    #[test]
    fn dragging_a_city_on_the_map_moves_it_and_asks_for_a_new_render() {
        let mut h = Harness::new(ViewerState::new(Scene::default(), None));
        let projection = h.app.map.last.expect("the map was drawn");
        let CityPosition::Local { east_km, north_km } = h.app.state.scene().cities[0].position
        else {
            panic!("the default cities are placed in km");
        };
        let from = projection.to_screen(east_km, north_km);
        let revision = h.app.state.revision();
        h.drag(from, from + Vec2::new(30.0, 0.0));
        let CityPosition::Local {
            east_km: e,
            north_km: n,
        } = h.app.state.scene().cities[0].position
        else {
            panic!("still placed in km");
        };
        let moved = f64::from(30.0 / projection.points_per_km);
        assert!(
            (e - east_km - moved).abs() < 0.2 * moved,
            "{east_km} -> {e}, expected +{moved}"
        );
        assert!(
            (n - north_km).abs() < 0.2 * moved,
            "north: {north_km} -> {n}"
        );
        assert!(h.app.state.revision() > revision);
        let submitted = h.app.submitted.as_ref().expect("a request");
        assert_eq!(
            submitted.scene_revision,
            h.app.state.revision(),
            "the new scene is rendering"
        );
    }

    #[test]
    fn dragging_the_sky_turns_the_perspective_camera_and_scrolling_zooms() {
        let mut state = ViewerState::new(Scene::default(), None);
        state.view.kind = CameraKind::Perspective;
        let mut h = Harness::new(state);
        let (rect, _) = h.app.sky.expect("the sky view was drawn");
        let yaw = h.app.state.view.yaw_deg;
        h.drag(rect.center(), rect.center() + Vec2::new(-60.0, 0.0));
        let turned = (h.app.state.view.yaw_deg - yaw).rem_euclid(360.0);
        assert!(
            turned > 5.0 && turned < 90.0,
            "dragging left looks right: {yaw} -> {}",
            h.app.state.view.yaw_deg
        );
        let fov = h.app.state.view.fov_deg;
        h.step(vec![egui::Event::PointerMoved(rect.center())]);
        h.step(vec![egui::Event::MouseWheel {
            unit: egui::MouseWheelUnit::Point,
            delta: Vec2::new(0.0, 200.0),
            modifiers: egui::Modifiers::NONE,
            phase: egui::TouchPhase::Move,
            source: egui::MouseWheelSource::Wheel,
        }]);
        for _ in 0..20 {
            h.step(Vec::new());
        }
        assert!(
            h.app.state.view.fov_deg < fov,
            "scrolling up zooms in: {fov} -> {}",
            h.app.state.view.fov_deg
        );
    }

    #[test]
    fn the_readout_gives_the_direction_and_the_luminance_in_both_units() {
        let mut h = Harness::new(ViewerState::new(Scene::default(), None));
        // Wait for a frame from the worker (a failure, not a timing, if it never comes).
        for _ in 0..3000 {
            h.step(Vec::new());
            if h.app.state.render.shown.is_some() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(h.app.state.render.shown.is_some(), "no frame came");
        assert!(h.app.texture.is_some(), "the frame became a texture");
        let text = h
            .app
            .readout("Pointer", Some(Direction::from_degrees(60.0, 45.0)));
        for part in ["zenith 60.0°", "azimuth 45.0°", "cd/m²", "mag/arcsec²"] {
            assert!(text.contains(part), "{text:?} lacks {part:?}");
        }
        assert_eq!(h.app.readout("Pinned", None), "Pinned: —");
    }

    #[test]
    fn the_colour_mode_draws_the_colour_frame_reads_out_its_bands_and_marks_it_stale_after_a_lamp_change()
     {
        let mut state = ViewerState::new(Scene::default(), None);
        // A loose tolerance and a quarter of the resolution keep the node skies' tables quick.
        state.set_tolerance(0.1).expect("valid");
        state.display.mode = DisplayMode::Colour;
        let mut h = Harness::new(state);
        h.app.render_scale = 0.25;
        // Wait for the full-resolution colour frame (a failure, not a timing, if it never comes).
        for _ in 0..60_000 {
            h.step(Vec::new());
            if h.app.current_frame_is_final() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        assert!(h.app.current_frame_is_final(), "no colour frame came");
        h.step(Vec::new());
        let texture = h.app.texture.as_ref().expect("a texture");
        assert!(
            matches!(texture.scale, Scale::Colour(_)),
            "{:?}",
            texture.scale
        );
        let text = h
            .app
            .readout("Pointer", Some(Direction::from_degrees(60.0, 45.0)));
        for part in ["cd/m²", "; B ", " V ", "scotopic/photopic"] {
            assert!(text.contains(part), "{text:?} lacks {part:?}");
        }
        let line = h.app.colour_line().expect("the colour mode's line");
        assert!(line.contains("full resolution"), "{line}");
        assert!(!line.contains("earlier"), "{line}");
        h.app
            .state
            .edit_city(0, CityEdit::Lamp(Some("led-5000k".into())))
            .expect("valid");
        h.step(Vec::new());
        let line = h.app.colour_line().expect("the colour mode's line");
        assert!(
            line.contains("of an earlier version of the scene"),
            "{line}"
        );
    }

    #[test]
    fn loading_a_site_reads_its_cities_off_the_ui_thread_and_makes_them_the_scene() {
        let mut h = Harness::new(ViewerState::new(Scene::default(), None));
        h.app.site.radius_km = 50.0;
        h.app.load_site();
        assert!(
            h.app.site_load.is_some(),
            "the dataset is read on its own thread"
        );
        for _ in 0..6000 {
            if h.app.site_load.is_none() {
                break;
            }
            std::thread::sleep(Duration::from_millis(10));
            h.step(Vec::new());
        }
        assert!(h.app.site_load.is_none(), "the load finished");
        let scene = h.app.state().scene();
        let kitt_peak = &skyglow_core::world::sites::SITES[0];
        assert_eq!(scene.observer.latitude_deg, Some(kitt_peak.latitude_deg));
        // The README's 50 km row: three cities, Valencia West the largest.
        assert_eq!(scene.cities.len(), 3, "{:?}", scene.cities);
        assert!(scene.cities.iter().any(|c| c.name == "Valencia West"));
        assert!(h.app.state().scene_name().contains("Kitt Peak"));
    }

    #[test]
    fn durations_read_naturally() {
        assert_eq!(format_duration(Duration::from_millis(12)), "12 ms");
        assert_eq!(format_duration(Duration::from_millis(1250)), "1.25 s");
    }
}
