//! The window: controls on the left, the city table and the map on the right, the sky view in the
//! middle and the messages below. It draws the state and turns input into state changes; every
//! render happens on the worker thread.
//!
//! This file holds the app, its frame loop and what the panels share (the worker, the requests,
//! the background jobs); each panel draws in a module of its own: `controls` (left), `cities`
//! (right), `sky_view` (middle), `messages` (below), and `screenshot_run` drives the
//! `--screenshot` / `--exit-after-render` runs.

mod cities;
mod controls;
mod messages;
mod screenshot_run;
mod sky_view;

use crate::backend::Backend;
use crate::display::{DisplayMode, Scale};
use crate::map::MapState;
use crate::report::{ReportRun, report_method};
use crate::screenshot::ScreenshotPlan;
use crate::site::{LoadStatus, SiteLoad, SitePicker};
use crate::state::{MessageKind, ViewerState};
use crate::worker::{RenderRequest, RenderWorker};
use eframe::egui::{self, Rect, TextureHandle};
use screenshot_run::ShotJob;
use skyglow_core::Frame;
use skyglow_core::sky::Direction;
use std::path::PathBuf;
use std::sync::mpsc::{Receiver, TryRecvError};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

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

/// The sky view's texture and how it was made.
struct SkyTexture {
    handle: TextureHandle,
    scale: Scale,
}

/// Paths typed into the window (there is no file dialog: see GUIDE.md, "The viewer").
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
    /// The cities named on the sky view's rim in the last frame.
    rim: crate::rim::RimShown,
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
        // City names in any script: the system fonts found as fallbacks (fonts.rs).
        let fonts_note = crate::fonts::install_fallbacks(ctx, crate::fonts::SYSTEM_FONTS);
        state.push_message(MessageKind::Info, fonts_note);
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
        let shot = (options.screenshot.is_some() || options.exit_after_render).then(ShotJob::new);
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
            rim: crate::rim::RimShown::default(),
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
mod tests;
