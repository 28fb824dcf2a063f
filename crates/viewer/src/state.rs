//! The viewer's state, apart from any drawing: the scene being edited (always valid: every edit is
//! validated and a refused one leaves a message instead), the view, the display, the method and
//! its knob, the latest render and the messages. The window only reads it and calls its methods.

use crate::display::{DisplayMode, DisplaySettings};
use crate::view::SkyView;
use crate::worker::{
    ColourFrame, FrameReport, PreparedReport, ProbeReport, RenderRequest, WorkerEvent,
};
use skyglow_core::Frame;
use skyglow_core::products::report::Report;
use skyglow_core::render::output::write_exr;
use skyglow_core::scene::{CityOutput, CityPosition};
use skyglow_core::world::sites::{SitePosition, SiteScene};
use skyglow_core::{AerosolPhase, City, EffectSetting, KReference, Method, RenderPlan, Scene};
use skyglow_core::{Problem, SceneError};
use skyglow_model::methods::{FastParams, PaperParams, ReferenceParams, UniformParams};
use skyglow_model::spectrum::{Lamp, builtin_lamp_names};
use skyglow_output::{MagnitudeRange, write_colour_png, write_false_colour_png};
use std::path::{Path, PathBuf};

/// How serious a message is.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MessageKind {
    /// Something done (opened, saved, exported).
    Info,
    /// Something refused or failed.
    Error,
}

/// A message shown in the window.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Message {
    /// How serious it is.
    pub kind: MessageKind,
    /// The text.
    pub text: String,
    /// How many times in a row it was given (a refused drag repeats itself).
    pub count: usize,
}

/// What an export writes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ExportKind {
    /// OpenEXR: luminance in cd/m² (Y) and the sky mask (A), with attributes.
    Exr,
    /// The false-colour PNG in mag/arcsec² with its legend; in the colour mode, the colour PNG
    /// (as `--colour-png`).
    Png,
}

/// An export, ready to run on another thread; its message.
pub type ExportJob = Box<dyn FnOnce() -> Result<String, String> + Send>;

/// The most messages kept.
const MAX_MESSAGES: usize = 50;

/// One change to one city.
#[derive(Debug, Clone, PartialEq)]
pub enum CityEdit {
    /// A new name.
    Name(String),
    /// Kilometres east of the observer (cities placed in km only).
    EastKm(f64),
    /// Kilometres north of the observer (cities placed in km only).
    NorthKm(f64),
    /// Latitude, degrees (cities placed by latitude and longitude only).
    LatitudeDeg(f64),
    /// Longitude, degrees (cities placed by latitude and longitude only).
    LongitudeDeg(f64),
    /// Moved to this point of the observer's frame, km (as dragged on the map); a city placed by
    /// latitude and longitude keeps that form, moved along the local tangent plane.
    MoveTo {
        /// Kilometres east.
        east_km: f64,
        /// Kilometres north.
        north_km: f64,
    },
    /// The number of inhabitants (cities given by population only).
    Population(f64),
    /// The upward flux, lumens (cities given by flux only).
    UpwardFluxLm(f64),
    /// The disk radius, km (0 = a point).
    RadiusKm(f64),
    /// Lumens per person (`None`: the scene's default).
    LumensPerPerson(Option<f64>),
    /// The lamp, by its scene name (`None`: the scene's `[emission]` lamp): a built-in lamp, or
    /// the city's own lamp file as it is.
    Lamp(Option<String>),
}

/// The effects of the `[effects]` table, by name.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Effect {
    /// Aerosol scattering and extinction.
    AerosolScattering,
    /// Double scattering.
    DoubleScattering,
    /// Curved Earth.
    EarthCurvature,
    /// Extended (disk) cities.
    ExtendedCities,
}

impl Effect {
    /// Every effect, in the order of the scene file.
    pub const ALL: [Effect; 4] = [
        Effect::AerosolScattering,
        Effect::DoubleScattering,
        Effect::EarthCurvature,
        Effect::ExtendedCities,
    ];

    /// The key in the scene file.
    pub fn key(self) -> &'static str {
        match self {
            Effect::AerosolScattering => "aerosol_scattering",
            Effect::DoubleScattering => "double_scattering",
            Effect::EarthCurvature => "earth_curvature",
            Effect::ExtendedCities => "extended_cities",
        }
    }

    /// The setting of this effect in `scene`.
    pub fn setting(self, scene: &Scene) -> EffectSetting {
        let fx = &scene.effects;
        match self {
            Effect::AerosolScattering => fx.aerosol_scattering,
            Effect::DoubleScattering => fx.double_scattering,
            Effect::EarthCurvature => fx.earth_curvature,
            Effect::ExtendedCities => fx.extended_cities,
        }
    }

    fn setting_mut(self, scene: &mut Scene) -> &mut EffectSetting {
        let fx = &mut scene.effects;
        match self {
            Effect::AerosolScattering => &mut fx.aerosol_scattering,
            Effect::DoubleScattering => &mut fx.double_scattering,
            Effect::EarthCurvature => &mut fx.earth_curvature,
            Effect::ExtendedCities => &mut fx.extended_cities,
        }
    }

    /// The decision of `plan` on this effect.
    pub fn decision(self, plan: &RenderPlan) -> &skyglow_core::plan::EffectDecision {
        let fx = &plan.effects;
        match self {
            Effect::AerosolScattering => &fx.aerosol_scattering,
            Effect::DoubleScattering => &fx.double_scattering,
            Effect::EarthCurvature => &fx.earth_curvature,
            Effect::ExtendedCities => &fx.extended_cities,
        }
    }
}

/// The knob of a method other than `fast` (whose knob is the scene's tolerance).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Knob {
    /// What it is.
    pub label: &'static str,
    /// Its value.
    pub value: f64,
    /// Smallest allowed value.
    pub min: f64,
    /// Largest allowed value.
    pub max: f64,
    /// Whether a slider should be logarithmic.
    pub logarithmic: bool,
}

/// What the window knows of the renders.
#[derive(Debug, Clone, Default)]
pub struct RenderStatus {
    /// The frame on screen (the newest that arrived; possibly a coarse level).
    pub shown: Option<FrameReport>,
    /// The newest full-resolution frame (what an export writes).
    pub last_final: Option<FrameReport>,
    /// The plan of the newest prepared sky, with its scene revision.
    pub plan: Option<(u64, RenderPlan)>,
    /// The newest preparation (direct at once, then the fast method's tables).
    pub preparation: Option<PreparedReport>,
    /// The generation whose finer levels wait for the slow preparation.
    pub waiting: Option<u64>,
    /// The measured error of the newest full-resolution frame.
    pub probes: Option<ProbeReport>,
    /// The newest colour level (the colour display mode's image).
    pub colour: Option<ColourFrame>,
    /// The colour level in progress: its generation, 1/scale and the fraction done.
    pub colour_progress: Option<(u64, usize, f64)>,
    /// Set when `shown` or `colour` changed and the texture must be made again.
    pub image_changed: bool,
}

/// What the window knows of the report panel's report (core's [`Report`]).
#[derive(Debug, Clone, Default)]
pub struct ReportStatus {
    /// Whether a report is kept up to date (the panel's switch): one is computed each time the
    /// sky of a new scene revision has converged (its full-resolution frame is on screen).
    pub wanted: bool,
    /// The newest report and the scene revision it is of.
    pub latest: Option<(u64, Report)>,
    /// The revision of the report being computed.
    pub running: Option<u64>,
    /// The revision whose report failed, and why (it is not tried again).
    pub failed: Option<(u64, String)>,
}

/// The viewer's state.
#[derive(Debug, Clone)]
pub struct ViewerState {
    scene: Scene,
    revision: u64,
    scene_name: String,
    scene_path: Option<PathBuf>,
    unsaved: bool,
    method: Method,
    /// How the sky is looked at.
    pub view: SkyView,
    /// How it is shown.
    pub display: DisplaySettings,
    /// The renders.
    pub render: RenderStatus,
    /// The report panel's report.
    pub report: ReportStatus,
    messages: Vec<Message>,
}

/// Problems as one line each, without the generated file's name and line.
fn describe(error: &SceneError) -> String {
    match error {
        SceneError::Io { .. } => error.to_string(),
        SceneError::Invalid { problems, .. } => problems
            .iter()
            .map(|p| {
                if p.key.is_empty() {
                    p.message.clone()
                } else {
                    format!("`{}` {}", p.key, p.message)
                }
            })
            .collect::<Vec<_>>()
            .join("; "),
    }
}

/// Problems of a file as they are (with the file and the line).
fn describe_file(error: &SceneError) -> String {
    let lines: Vec<String> = error.problems().iter().map(Problem::to_string).collect();
    lines.join("\n")
}

fn finite(what: &str, v: f64) -> Result<f64, String> {
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("{what} must be a finite number, not {v}"))
    }
}

impl ViewerState {
    /// A state showing `scene`, read from `path` if any.
    pub fn new(scene: Scene, path: Option<PathBuf>) -> Self {
        let scene_name = match &path {
            Some(p) => p.display().to_string(),
            None => Scene::DEFAULT_NAME.to_string(),
        };
        let method = Method::Fast(FastParams {
            tolerance: scene.render.tolerance,
        });
        ViewerState {
            scene,
            revision: 1,
            scene_name,
            scene_path: path,
            unsaved: false,
            method,
            view: SkyView::default(),
            display: DisplaySettings::default(),
            render: RenderStatus::default(),
            report: ReportStatus::default(),
            messages: Vec::new(),
        }
    }

    /// The state for a scene that came from no file (a built-in scene, a site), under `name`.
    pub fn named(scene: Scene, name: String) -> Self {
        ViewerState {
            scene_name: name,
            ..ViewerState::new(scene, None)
        }
    }

    /// The state for `skyglow-viewer [SCENE]`: the scene file, or the default scene. A file that
    /// cannot be used leaves the default scene and the reason in the messages.
    pub fn open_or_default(path: Option<&Path>) -> Self {
        let mut state = ViewerState::new(Scene::default(), None);
        if let Some(path) = path {
            // The error (if any) is already in the messages.
            let _ = state.open(path);
        }
        state
    }

    /// The scene (always valid).
    pub fn scene(&self) -> &Scene {
        &self.scene
    }

    /// Bumped by every accepted scene change.
    pub fn revision(&self) -> u64 {
        self.revision
    }

    /// The scene's name: its file, or the default scene's name.
    pub fn scene_name(&self) -> &str {
        &self.scene_name
    }

    /// The file the scene came from or was saved to.
    pub fn scene_path(&self) -> Option<&Path> {
        self.scene_path.as_deref()
    }

    /// Whether the scene has changed since it was opened or saved.
    pub fn unsaved(&self) -> bool {
        self.unsaved
    }

    /// The messages, oldest first.
    pub fn messages(&self) -> &[Message] {
        &self.messages
    }

    /// Forget the messages.
    pub fn clear_messages(&mut self) {
        self.messages.clear();
    }

    /// Add a message (a repeat of the last one counts up instead).
    pub fn push_message(&mut self, kind: MessageKind, text: impl Into<String>) {
        let text = text.into();
        if let Some(last) = self.messages.last_mut()
            && last.kind == kind
            && last.text == text
        {
            last.count += 1;
            return;
        }
        self.messages.push(Message {
            kind,
            text,
            count: 1,
        });
        if self.messages.len() > MAX_MESSAGES {
            self.messages.remove(0);
        }
    }

    /// Change the scene with `change`, then validate it; on any error keep the old scene and say
    /// why in a message (and in the returned error), naming the edit by `what`.
    pub fn edit_scene(
        &mut self,
        what: &str,
        change: impl FnOnce(&mut Scene) -> Result<(), String>,
    ) -> Result<(), String> {
        let mut candidate = self.scene.clone();
        let outcome =
            change(&mut candidate).and_then(|()| candidate.validate().map_err(|e| describe(&e)));
        match outcome {
            Ok(()) => {
                if candidate != self.scene {
                    self.scene = candidate;
                    self.revision += 1;
                    self.unsaved = true;
                }
                Ok(())
            }
            Err(why) => {
                self.push_message(MessageKind::Error, format!("{what} refused: {why}"));
                Err(why)
            }
        }
    }

    /// Add a city (a point of 20 000 people 15 km away, in a direction not yet used); its index.
    pub fn add_city(&mut self) -> Result<usize, String> {
        let n = self.scene.cities.len();
        let mut k = n + 1;
        let name = loop {
            let candidate = format!("City {k}");
            if self.scene.cities.iter().all(|c| c.name != candidate) {
                break candidate;
            }
            k += 1;
        };
        let azimuth = (200.0 + 47.0 * n as f64).to_radians();
        let city = City::point(&name, 15.0 * azimuth.sin(), 15.0 * azimuth.cos(), 20000.0);
        self.edit_scene("adding a city", |scene| {
            scene.cities.push(city);
            Ok(())
        })?;
        Ok(n)
    }

    /// Remove city `index`.
    pub fn remove_city(&mut self, index: usize) -> Result<(), String> {
        self.edit_scene("removing a city", |scene| {
            if index >= scene.cities.len() {
                return Err(format!("there is no city {index}"));
            }
            scene.cities.remove(index);
            Ok(())
        })
    }

    /// Apply `edit` to city `index`.
    pub fn edit_city(&mut self, index: usize, edit: CityEdit) -> Result<(), String> {
        let label = match self.scene.cities.get(index) {
            Some(c) => format!("editing city \"{}\"", c.name),
            None => "editing a city".to_string(),
        };
        let (lat0, lon0) = (
            self.scene.observer.latitude_deg.unwrap_or(0.0),
            self.scene.observer.longitude_deg.unwrap_or(0.0),
        );
        let earth_radius_km = self.scene.atmosphere.earth_radius_km;
        self.edit_scene(&label, |scene| {
            let city = scene
                .cities
                .get_mut(index)
                .ok_or_else(|| format!("there is no city {index}"))?;
            apply_city_edit(city, edit, [lat0, lon0], earth_radius_km)
        })
    }

    /// Set Garstang's K.
    pub fn set_k(&mut self, k: f64) -> Result<(), String> {
        self.edit_scene("setting K", |scene| {
            scene.atmosphere.k = finite("K", k)?;
            Ok(())
        })
    }

    /// Set the aerosol phase function.
    pub fn set_phase(&mut self, phase: AerosolPhase) -> Result<(), String> {
        self.edit_scene("setting the phase function", |scene| {
            scene.atmosphere.aerosol_phase = phase;
            Ok(())
        })
    }

    /// Set the level K refers to.
    pub fn set_k_reference(&mut self, reference: KReference) -> Result<(), String> {
        self.edit_scene("setting the K reference", |scene| {
            scene.atmosphere.k_reference = reference;
            Ok(())
        })
    }

    /// Set one effect to auto, on or off.
    pub fn set_effect(&mut self, effect: Effect, setting: EffectSetting) -> Result<(), String> {
        self.edit_scene(&format!("setting {}", effect.key()), |scene| {
            *effect.setting_mut(scene) = setting;
            Ok(())
        })
    }

    /// Set the target relative error (the scene's `[render] tolerance`, the fast method's knob).
    pub fn set_tolerance(&mut self, tolerance: f64) -> Result<(), String> {
        self.edit_scene("setting the tolerance", |scene| {
            scene.render.tolerance = finite("the tolerance", tolerance)?;
            Ok(())
        })
    }

    /// The method with its knob (the fast method follows the scene's tolerance).
    pub fn method(&self) -> Method {
        match &self.method {
            Method::Fast(_) => Method::Fast(FastParams {
                tolerance: self.scene.render.tolerance,
            }),
            other => other.clone(),
        }
    }

    /// Use the method called `name` with its default settings.
    pub fn set_method(&mut self, name: &str) -> Result<(), String> {
        match Method::from_name(name) {
            Some(m) => {
                if m.name() != self.method.name() {
                    self.method = m;
                }
                Ok(())
            }
            None => {
                let why = format!("no method called \"{name}\"");
                self.push_message(MessageKind::Error, why.clone());
                Err(why)
            }
        }
    }

    /// The knob of the method (`None` for `fast`: its knob is [`Self::set_tolerance`]).
    pub fn knob(&self) -> Option<Knob> {
        match &self.method {
            Method::Fast(_) => None,
            Method::Paper(p) => Some(Knob {
                label: "split threshold",
                value: p.threshold,
                min: 0.01,
                max: 1.0,
                logarithmic: true,
            }),
            Method::Uniform(p) => Some(Knob {
                label: "samples per line",
                value: p.samples as f64,
                min: 2.0,
                max: 2000.0,
                logarithmic: true,
            }),
            Method::Reference(p) => Some(Knob {
                label: "relative tolerance",
                value: p.rel_tol,
                min: 1e-10,
                max: 1e-2,
                logarithmic: true,
            }),
        }
    }

    /// Set the method's knob; a value outside its range is refused with a message.
    pub fn set_knob(&mut self, value: f64) -> Result<(), String> {
        let Some(knob) = self.knob() else {
            return self.set_tolerance(value);
        };
        if !(value.is_finite() && (knob.min..=knob.max).contains(&value)) {
            let why = format!(
                "{} must be between {} and {}, not {value}",
                knob.label, knob.min, knob.max
            );
            self.push_message(
                MessageKind::Error,
                format!("setting the knob refused: {why}"),
            );
            return Err(why);
        }
        self.method = match &self.method {
            Method::Paper(p) => Method::Paper(PaperParams {
                threshold: value,
                ..*p
            }),
            Method::Uniform(p) => Method::Uniform(UniformParams {
                samples: value.round() as usize,
                ..*p
            }),
            Method::Reference(_) => Method::Reference(ReferenceParams { rel_tol: value }),
            Method::Fast(p) => Method::Fast(*p),
        };
        Ok(())
    }

    /// What the worker should render for a frame.
    pub fn render_request(&self, frame: Frame) -> RenderRequest {
        RenderRequest {
            scene: self.scene.clone(),
            scene_revision: self.revision,
            method: self.method(),
            frame,
            colour: self.display.mode == DisplayMode::Colour,
        }
    }

    /// Take in an event of the render worker.
    pub fn receive(&mut self, event: WorkerEvent) {
        match event {
            WorkerEvent::Prepared(report) => {
                if let Some(plan) = &report.plan {
                    self.render.plan = Some((report.scene_revision, plan.clone()));
                }
                self.render.preparation = Some(*report);
            }
            WorkerEvent::Waiting { generation } => self.render.waiting = Some(generation),
            WorkerEvent::Frame(frame) => {
                // A frame older than the one on screen arrived late: drop it.
                if let Some(shown) = &self.render.shown
                    && frame.generation < shown.generation
                {
                    return;
                }
                if frame.is_final {
                    self.render.last_final = Some((*frame).clone());
                    self.render.probes = None;
                }
                self.render.shown = Some(*frame);
                self.render.image_changed = true;
            }
            WorkerEvent::Probes(probes) => {
                if self
                    .render
                    .last_final
                    .as_ref()
                    .is_some_and(|f| f.generation == probes.generation)
                {
                    self.render.probes = Some(probes);
                }
            }
            WorkerEvent::Colour(colour) => {
                if let Some(held) = &self.render.colour
                    && colour.report.generation < held.report.generation
                {
                    return;
                }
                let r = &colour.report;
                if self.render.colour_progress.is_some_and(|(g, scale, _)| {
                    g == r.generation && (scale == r.scale || r.is_final)
                }) {
                    self.render.colour_progress = None;
                }
                self.render.colour = Some(*colour);
                self.render.image_changed = true;
            }
            WorkerEvent::ColourProgress {
                generation,
                scale,
                fraction,
            } => self.render.colour_progress = Some((generation, scale, fraction)),
            WorkerEvent::Failed { message, .. } => {
                self.push_message(MessageKind::Error, message);
            }
        }
    }

    /// The colour frame on screen and whether it is of the scene as it is now (an edit makes it
    /// stale until the next one arrives).
    pub fn shown_colour(&self) -> Option<(&ColourFrame, bool)> {
        self.render
            .colour
            .as_ref()
            .map(|c| (c, c.report.scene_revision == self.revision))
    }

    /// Set the scene's `[emission]` lamp (of every city that names none) to the built-in lamp
    /// called `name`, or keep the scene's own lamp file of that name.
    pub fn set_default_lamp(&mut self, name: &str) -> Result<(), String> {
        self.edit_scene("setting the default lamp", |scene| {
            scene.emission.lamp = lamp_called(name, Some(&scene.emission.lamp))?;
            Ok(())
        })
    }

    /// The scene revision whose report should be started now, if any: reports are wanted, the
    /// full-resolution frame of this revision has arrived (the sky has converged), and neither a
    /// report of it nor any other report is running or done.
    pub fn report_due(&self) -> Option<u64> {
        let r = &self.report;
        let converged = self
            .render
            .last_final
            .as_ref()
            .is_some_and(|f| f.scene_revision == self.revision);
        let done = r
            .latest
            .as_ref()
            .is_some_and(|(rev, _)| *rev == self.revision)
            || r.failed
                .as_ref()
                .is_some_and(|(rev, _)| *rev == self.revision);
        (r.wanted && converged && !done && r.running.is_none()).then_some(self.revision)
    }

    /// A report of `revision` was started.
    pub fn report_started(&mut self, revision: u64) {
        self.report.running = Some(revision);
    }

    /// A report of `revision` has finished.
    pub fn receive_report(&mut self, revision: u64, result: Result<Report, String>) {
        self.report.running = None;
        match result {
            Ok(report) => self.report.latest = Some((revision, report)),
            Err(why) => {
                self.push_message(MessageKind::Error, format!("the report failed: {why}"));
                self.report.failed = Some((revision, why));
            }
        }
    }

    /// The newest report and whether it is of the scene as it is now.
    pub fn shown_report(&self) -> Option<(&Report, bool)> {
        self.report
            .latest
            .as_ref()
            .map(|(rev, r)| (r, *rev == self.revision))
    }

    /// Replace the scene (with the file it came from, if any), as opening a file does.
    pub fn replace_scene(&mut self, scene: Scene, path: Option<PathBuf>) {
        self.scene_name = match &path {
            Some(p) => p.display().to_string(),
            None => Scene::DEFAULT_NAME.to_string(),
        };
        self.scene = scene;
        self.scene_path = path;
        self.revision += 1;
        self.unsaved = false;
    }

    /// Replace the scene with a site's (the dataset's cities around it, read by
    /// [`crate::site::SiteLoad`] or [`crate::site::load`]): it is edited like any other, and saved
    /// as a scene file with every city in it.
    pub fn take_site_scene(&mut self, site: &SitePosition, loaded: SiteScene) {
        let line = loaded.describe(site);
        let name = format!(
            "site {} ({} GeoNames cities within {} km)",
            site.name,
            loaded.scene.cities.len(),
            loaded.radius_km
        );
        self.replace_scene(loaded.scene, None);
        self.scene_name = name;
        // Not yet in any file.
        self.unsaved = true;
        self.push_message(MessageKind::Info, line);
    }

    /// Replace the scene with the file at `path`; on error keep the scene and say why.
    pub fn open(&mut self, path: &Path) -> Result<(), String> {
        match Scene::load(path) {
            Ok(scene) => {
                let n = scene.cities.len();
                self.replace_scene(scene, Some(path.to_path_buf()));
                self.push_message(
                    MessageKind::Info,
                    format!("opened {} ({n} cities)", path.display()),
                );
                Ok(())
            }
            Err(e) => {
                let why = describe_file(&e);
                self.push_message(
                    MessageKind::Error,
                    format!("cannot open {}:\n{why}", path.display()),
                );
                Err(why)
            }
        }
    }

    /// Write the scene to `path` as TOML (whole or not at all).
    pub fn save(&mut self, path: &Path) -> Result<(), String> {
        let text = self.scene.to_toml();
        let outcome = skyglow_core::render::output::write_atomically(path, |w| {
            std::io::Write::write_all(w, text.as_bytes()).map_err(|e| e.to_string())
        });
        match outcome {
            Ok(()) => {
                self.scene_name = path.display().to_string();
                self.scene_path = Some(path.to_path_buf());
                self.unsaved = false;
                self.push_message(MessageKind::Info, format!("saved {}", path.display()));
                Ok(())
            }
            Err(e) => {
                let why = e.to_string();
                self.push_message(MessageKind::Error, why.clone());
                Err(why)
            }
        }
    }

    /// The export of the newest full-resolution frame to `path`, to be run off the UI thread; a
    /// message (and `Err`) when there is nothing to export yet.
    pub fn export_job(&mut self, kind: ExportKind, path: &Path) -> Result<ExportJob, String> {
        if kind == ExportKind::Png && self.display.mode == DisplayMode::Colour {
            return self.colour_png_job(path);
        }
        let Some(frame) = self.render.last_final.clone() else {
            let why = "nothing to export yet: wait for the full-resolution frame".to_string();
            self.push_message(MessageKind::Error, why.clone());
            return Err(why);
        };
        let attributes: Vec<(&'static str, String)> = vec![
            ("scene", self.scene_name.clone()),
            ("method", frame.method.clone()),
            ("camera", frame.frame.camera.name().to_string()),
            ("units", "cd/m2".to_string()),
            ("natural_sky", "not added".to_string()),
            ("generator", "skyglow-viewer".to_string()),
        ];
        // The PNG keeps the window's fixed range; an automatic one is fitted to the image.
        let display = self.display;
        let range = if display.mode == DisplayMode::FalseColour && !display.auto_range {
            display.range
        } else {
            MagnitudeRange::covering(&frame.image)
        };
        let title = format!("{} · {}", self.scene_name, frame.method);
        let path = path.to_path_buf();
        Ok(Box::new(move || {
            let image = &frame.image;
            match kind {
                ExportKind::Exr => write_exr(&path, image, &attributes),
                ExportKind::Png => write_false_colour_png(&path, image, range, &title),
            }
            .map(|()| exported(&path, image))
            .map_err(|e| e.to_string())
        }))
    }

    /// The colour PNG of the full-resolution colour frame of the scene as it is now, as
    /// `skyglow render --colour-png` writes it (skyglow-output's `write_colour_png`).
    fn colour_png_job(&mut self, path: &Path) -> Result<ExportJob, String> {
        let Some(colour) = self
            .render
            .colour
            .clone()
            .filter(|c| c.report.is_final && c.report.scene_revision == self.revision)
        else {
            let why = "no colour picture to export yet: wait for the full-resolution colour frame"
                .to_string();
            self.push_message(MessageKind::Error, why.clone());
            return Err(why);
        };
        let path = path.to_path_buf();
        Ok(Box::new(move || {
            let rgb: Vec<[f32; 3]> = colour
                .bands
                .iter()
                .map(|b| b.linear_srgb().map(|v| v as f32))
                .collect();
            let image = &colour.report.image;
            write_colour_png(&path, image, &rgb)
                .map(|()| exported(&path, image))
                .map_err(|e| e.to_string())
        }))
    }
}

/// The message of an export of `image` to `path`.
fn exported(path: &Path, image: &skyglow_core::Image) -> String {
    format!(
        "exported {} ({}×{})",
        path.display(),
        image.width,
        image.height
    )
}

/// The lamp called `name`: `current` if it has that name (a lamp file stays as it was read), else
/// the built-in lamp; an unknown name is refused with the list of built-in lamps.
fn lamp_called(name: &str, current: Option<&Lamp>) -> Result<Lamp, String> {
    if let Some(lamp) = current.filter(|l| l.name == name) {
        return Ok(lamp.clone());
    }
    Lamp::builtin(name)
        .ok_or_else(|| format!("unknown lamp \"{name}\" (lamps: {})", builtin_lamp_names()))
}

/// Move a geographic position by (east, north) km along the tangent plane at (lat0, lon0).
fn tangent_to_geographic(
    east_km: f64,
    north_km: f64,
    origin: [f64; 2],
    radius_km: f64,
) -> [f64; 2] {
    let lat = origin[0] + (north_km / radius_km).to_degrees();
    let cos = origin[0].to_radians().cos().max(1e-6);
    let lon = origin[1] + (east_km / (radius_km * cos)).to_degrees();
    [lat, lon]
}

fn apply_city_edit(
    city: &mut City,
    edit: CityEdit,
    origin: [f64; 2],
    earth_radius_km: f64,
) -> Result<(), String> {
    let placed_by_km = || format!("\"{}\" is placed by latitude and longitude", city.name);
    let placed_by_angle = || format!("\"{}\" is placed in km", city.name);
    match edit {
        CityEdit::Name(name) => {
            if name.trim().is_empty() {
                return Err("a city's name must not be empty".into());
            }
            city.name = name;
        }
        CityEdit::EastKm(v) | CityEdit::NorthKm(v) => {
            let v = finite("a position", v)?;
            let CityPosition::Local { east_km, north_km } = &mut city.position else {
                return Err(placed_by_km());
            };
            if matches!(edit, CityEdit::EastKm(_)) {
                *east_km = v;
            } else {
                *north_km = v;
            }
        }
        CityEdit::LatitudeDeg(v) | CityEdit::LongitudeDeg(v) => {
            let v = finite("a latitude or longitude", v)?;
            let CityPosition::Geographic {
                latitude_deg,
                longitude_deg,
            } = &mut city.position
            else {
                return Err(placed_by_angle());
            };
            if matches!(edit, CityEdit::LatitudeDeg(_)) {
                *latitude_deg = v;
            } else {
                *longitude_deg = v;
            }
        }
        CityEdit::MoveTo { east_km, north_km } => {
            let (e, n) = (
                finite("a position", east_km)?,
                finite("a position", north_km)?,
            );
            city.position = match city.position {
                CityPosition::Local { .. } => CityPosition::Local {
                    east_km: e,
                    north_km: n,
                },
                CityPosition::Geographic { .. } => {
                    let [latitude_deg, longitude_deg] =
                        tangent_to_geographic(e, n, origin, earth_radius_km);
                    CityPosition::Geographic {
                        latitude_deg,
                        longitude_deg,
                    }
                }
            };
        }
        CityEdit::Population(v) => {
            let v = finite("a population", v)?;
            let CityOutput::Population { population } = &mut city.output else {
                return Err(format!("\"{}\" is given by its upward flux", city.name));
            };
            *population = v;
        }
        CityEdit::UpwardFluxLm(v) => {
            let v = finite("a flux", v)?;
            let CityOutput::UpwardFlux { upward_flux_lm } = &mut city.output else {
                return Err(format!("\"{}\" is given by its population", city.name));
            };
            *upward_flux_lm = v;
        }
        CityEdit::RadiusKm(v) => city.radius_km = finite("a radius", v)?,
        CityEdit::LumensPerPerson(v) => {
            if let Some(v) = v {
                finite("lumens per person", v)?;
            }
            city.lumens_per_person = v;
        }
        CityEdit::Lamp(name) => {
            city.lamp = match name {
                Some(name) => Some(lamp_called(&name, city.lamp.as_ref())?),
                None => None,
            };
        }
    }
    Ok(())
}

/// Where a city is on the map: (east, north) km from the observer.
pub fn city_east_north_km(scene: &Scene, city: &City) -> [f64; 2] {
    match city.position {
        CityPosition::Local { east_km, north_km } => [east_km, north_km],
        CityPosition::Geographic { .. } => {
            let b = scene.bearing(city);
            [
                b.distance_km * b.azimuth_rad.sin(),
                b.distance_km * b.azimuth_rad.cos(),
            ]
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::{Backend, CpuBackend};
    use skyglow_core::{Camera, Image, Sky};

    /// A small panorama of what the state would render (the worker's path, run here directly).
    fn render(state: &ViewerState) -> Image {
        let frame = Frame::whole(
            Camera::Panorama {
                top_zenith_deg: 60.0,
            },
            36,
            6,
        );
        let request = state.render_request(frame);
        let sky = std::sync::Arc::new(Sky::prepare(
            &request.scene,
            &skyglow_core::RenderPlan::for_scene(&request.scene),
        ));
        let prepared = CpuBackend::default()
            .prepare(&sky, &request.method)
            .expect("prepared");
        prepared
            .render(&request.frame, &skyglow_core::render::no_progress, &|| {
                false
            })
            .expect("rendered")
            .image
    }

    /// Mean luminance of the panorama's columns looking between `from` and `to` degrees azimuth.
    fn towards(image: &Image, from: f64, to: f64) -> f64 {
        let (mut sum, mut n) = (0.0, 0);
        for y in 0..image.height {
            for x in 0..image.width {
                let az = (x as f64 + 0.5) / image.width as f64 * 360.0;
                if (from..to).contains(&az) {
                    sum += f64::from(image.get(x, y));
                    n += 1;
                }
            }
        }
        sum / f64::from(n)
    }

    fn last_error(state: &ViewerState) -> &str {
        state
            .messages()
            .iter()
            .rev()
            .find(|m| m.kind == MessageKind::Error)
            .map(|m| m.text.as_str())
            .unwrap_or("")
    }

    #[test]
    fn adding_a_city_brightens_the_sky_towards_it_and_removing_it_restores_the_render() {
        let mut state = ViewerState::new(Scene::default(), None);
        let before = render(&state);
        let south_before = towards(&before, 160.0, 200.0);
        let index = state.add_city().expect("a valid new city");
        state
            .edit_city(
                index,
                CityEdit::MoveTo {
                    east_km: 0.0,
                    north_km: -8.0,
                },
            )
            .expect("a valid position");
        state
            .edit_city(index, CityEdit::Population(200000.0))
            .expect("a valid population");
        let with_city = render(&state);
        let south_with = towards(&with_city, 160.0, 200.0);
        assert!(
            south_with > 10.0 * south_before,
            "south: {south_before:e} -> {south_with:e} cd/m2"
        );
        state.remove_city(index).expect("removing is valid");
        assert_eq!(
            render(&state),
            before,
            "removing the city gives the first render back"
        );
    }

    #[test]
    fn editing_population_radius_and_lumens_changes_the_render() {
        let mut state = ViewerState::new(Scene::default(), None);
        let base = render(&state);
        // City A of the default scene is north-east, at azimuth 45 degrees.
        let ne = |img: &Image| towards(img, 30.0, 60.0);
        state
            .edit_city(0, CityEdit::Population(50000.0))
            .expect("valid");
        let bigger = render(&state);
        assert!(
            ne(&bigger) > 3.0 * ne(&base),
            "10x the people: {} -> {}",
            ne(&base),
            ne(&bigger)
        );
        state
            .edit_city(0, CityEdit::LumensPerPerson(Some(100.0)))
            .expect("valid");
        let dimmer = render(&state);
        assert!(ne(&dimmer) < ne(&bigger), "fewer lumens per person");
        let revision = state.revision();
        state.edit_city(0, CityEdit::RadiusKm(3.0)).expect("valid");
        assert_eq!(state.revision(), revision + 1);
        assert_ne!(
            render(&state),
            dimmer,
            "a disk city renders differently from a point"
        );
        state
            .edit_city(0, CityEdit::Name("Alpha".into()))
            .expect("valid");
        assert_eq!(state.scene().cities[0].name, "Alpha");
        assert!(state.unsaved());
    }

    #[test]
    fn invalid_edits_are_refused_with_a_message_and_leave_the_scene_alone() {
        let mut state = ViewerState::new(Scene::default(), None);
        let scene = state.scene().clone();
        let revision = state.revision();
        let refusals = [
            (state.edit_city(0, CityEdit::Population(-5.0)), "population"),
            (state.edit_city(1, CityEdit::RadiusKm(f64::NAN)), "finite"),
            (state.edit_city(2, CityEdit::Name("  ".into())), "empty"),
            (
                state.edit_city(
                    2,
                    CityEdit::MoveTo {
                        east_km: 0.0,
                        north_km: 0.0,
                    },
                ),
                "validity",
            ),
            (
                state.edit_city(0, CityEdit::LatitudeDeg(10.0)),
                "placed in km",
            ),
            (state.edit_city(7, CityEdit::EastKm(1.0)), "no city 7"),
            (state.set_k(-1.0), "atmosphere.k"),
            (state.set_tolerance(0.0), "tolerance"),
            (state.remove_city(9), "no city 9"),
        ];
        for (outcome, expected) in refusals {
            let why = outcome.expect_err("must be refused");
            assert!(
                why.contains(expected),
                "{why:?} should mention {expected:?}"
            );
        }
        assert_eq!(state.scene(), &scene, "no refused edit got through");
        assert_eq!(state.revision(), revision);
        assert!(!state.unsaved());
        assert!(
            last_error(&state).contains("refused"),
            "{:?}",
            state.messages()
        );
        assert_eq!(
            state
                .messages()
                .iter()
                .filter(|m| m.kind == MessageKind::Error)
                .count(),
            9,
            "one message per refusal"
        );
    }

    #[test]
    fn a_repeated_refusal_counts_up_instead_of_flooding_the_messages() {
        let mut state = ViewerState::new(Scene::default(), None);
        for _ in 0..5 {
            let _ = state.edit_city(
                2,
                CityEdit::MoveTo {
                    east_km: 0.0,
                    north_km: 0.001,
                },
            );
        }
        assert_eq!(state.messages().len(), 1);
        assert_eq!(state.messages()[0].count, 5);
    }

    #[test]
    fn effects_phase_and_k_are_edited_and_reach_the_render() {
        let mut state = ViewerState::new(Scene::default(), None);
        let base = render(&state);
        state
            .set_effect(Effect::DoubleScattering, EffectSetting::Off)
            .expect("valid");
        assert_eq!(
            Effect::DoubleScattering.setting(state.scene()),
            EffectSetting::Off
        );
        let plan = RenderPlan::for_scene(state.scene());
        assert!(!Effect::DoubleScattering.decision(&plan).enabled);
        assert_ne!(render(&state), base);
        state.set_phase(AerosolPhase::Garstang1991).expect("valid");
        state.set_k(2.0).expect("valid");
        state.set_k_reference(KReference::City).expect("valid");
        let atmosphere = &state.scene().atmosphere;
        assert_eq!(
            (
                atmosphere.k,
                atmosphere.aerosol_phase,
                atmosphere.k_reference
            ),
            (2.0, AerosolPhase::Garstang1991, KReference::City)
        );
    }

    #[test]
    fn the_method_and_its_knob_are_validated() {
        let mut state = ViewerState::new(Scene::default(), None);
        assert_eq!(state.method().name(), "fast");
        state.set_tolerance(0.05).expect("valid");
        assert_eq!(state.method(), Method::Fast(FastParams { tolerance: 0.05 }));
        assert!(state.set_method("nonsense").is_err());
        state.set_method("uniform").expect("a method");
        state.set_knob(60.0).expect("in range");
        assert!(matches!(state.method(), Method::Uniform(p) if p.samples == 60));
        assert!(state.set_knob(1.0).is_err(), "below the range");
        assert!(state.set_knob(f64::INFINITY).is_err());
        state.set_method("reference").expect("a method");
        state.set_knob(1e-6).expect("in range");
        assert_eq!(
            state.method(),
            Method::Reference(ReferenceParams { rel_tol: 1e-6 })
        );
    }

    #[test]
    fn scenes_are_saved_and_opened_and_a_bad_file_is_refused_with_its_line() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut state = ViewerState::new(Scene::default(), None);
        state.add_city().expect("valid");
        let path = dir.path().join("scene.toml");
        state.save(&path).expect("saved");
        assert!(!state.unsaved());
        let mut other = ViewerState::open_or_default(Some(&path));
        assert_eq!(other.scene(), state.scene());
        let bad = dir.path().join("bad.toml");
        std::fs::write(&bad, "[atmosphere]\nk = -3\n").expect("written");
        let before = other.scene().clone();
        let why = other.open(&bad).expect_err("refused");
        assert!(why.contains(":2:") && why.contains("atmosphere.k"), "{why}");
        assert_eq!(other.scene(), &before);
        let missing = ViewerState::open_or_default(Some(&dir.path().join("missing.toml")));
        assert_eq!(missing.scene(), &Scene::default());
        assert!(last_error(&missing).contains("cannot open"));
    }

    #[test]
    fn exports_write_the_newest_full_resolution_frame_and_are_refused_before_one() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut state = ViewerState::new(Scene::default(), None);
        let exr = dir.path().join("sky.exr");
        assert!(state.export_job(ExportKind::Exr, &exr).is_err());
        assert!(last_error(&state).contains("nothing to export"));
        let image = render(&state);
        state.receive(WorkerEvent::Frame(Box::new(FrameReport {
            generation: 1,
            scene_revision: state.revision(),
            method: "fast".into(),
            backend: "cpu".into(),
            scale: 1,
            is_final: true,
            frame: Frame::whole(Camera::AllSky, image.width, image.height),
            image: image.clone(),
            evaluations: 0,
            render_time: std::time::Duration::ZERO,
            since_request: std::time::Duration::ZERO,
        })));
        let message = state.export_job(ExportKind::Exr, &exr).expect("a frame")().expect("written");
        assert!(message.contains("sky.exr"), "{message}");
        assert!(std::fs::metadata(&exr).expect("the EXR").len() > 100);
        let png = dir.path().join("sky.png");
        state.export_job(ExportKind::Png, &png).expect("a frame")().expect("written");
        let decoded = image::open(&png).expect("a PNG");
        assert!(
            decoded.width() as usize > image.width,
            "the image and its legend"
        );
        let bad = dir.path().join("no such dir").join("sky.exr");
        assert!(state.export_job(ExportKind::Exr, &bad).expect("a frame")().is_err());
    }

    #[test]
    fn dragging_a_geographic_city_keeps_it_geographic_and_moves_it_there() {
        let text = "[observer]\nlatitude_deg = 45.0\nlongitude_deg = 7.0\n\n[[city]]\nname = \"T\"\nlatitude_deg = 45.1\nlongitude_deg = 7.0\npopulation = 1000\n";
        let scene = Scene::from_toml_str(text, "geo").expect("valid");
        let mut state = ViewerState::new(scene, None);
        state
            .edit_city(
                0,
                CityEdit::MoveTo {
                    east_km: 10.0,
                    north_km: 0.0,
                },
            )
            .expect("valid");
        let city = &state.scene().cities[0];
        assert!(matches!(city.position, CityPosition::Geographic { .. }));
        let [e, n] = city_east_north_km(state.scene(), city);
        assert!((e - 10.0).abs() < 0.05 && n.abs() < 0.05, "({e}, {n})");
    }

    #[test]
    fn stale_frames_are_dropped() {
        use crate::worker::FrameReport;
        use std::time::Duration;
        let mut state = ViewerState::new(Scene::default(), None);
        let frame = |generation, is_final| {
            WorkerEvent::Frame(Box::new(FrameReport {
                generation,
                scene_revision: 1,
                method: "fast".into(),
                backend: "cpu".into(),
                scale: if is_final { 1 } else { 8 },
                is_final,
                frame: Frame::whole(Camera::AllSky, 1, 1),
                image: Image {
                    width: 1,
                    height: 1,
                    luminance_cd_m2: vec![generation as f32],
                    in_sky: vec![true],
                },
                evaluations: 0,
                render_time: Duration::ZERO,
                since_request: Duration::ZERO,
            }))
        };
        state.receive(frame(3, false));
        state.receive(frame(2, true));
        assert_eq!(state.render.shown.as_ref().map(|f| f.generation), Some(3));
        assert!(
            state.render.last_final.is_none(),
            "the late frame was dropped"
        );
        state.receive(frame(4, true));
        assert_eq!(
            state.render.last_final.as_ref().map(|f| f.generation),
            Some(4)
        );
    }

    fn final_frame(revision: u64) -> WorkerEvent {
        WorkerEvent::Frame(Box::new(FrameReport {
            generation: revision,
            scene_revision: revision,
            method: "fast".into(),
            backend: "cpu".into(),
            scale: 1,
            is_final: true,
            frame: Frame::whole(Camera::AllSky, 1, 1),
            image: Image {
                width: 1,
                height: 1,
                luminance_cd_m2: vec![1e-4],
                in_sky: vec![true],
            },
            evaluations: 0,
            render_time: std::time::Duration::ZERO,
            since_request: std::time::Duration::ZERO,
        }))
    }

    #[test]
    fn a_site_becomes_the_scene_of_its_dataset_cities_as_the_cli_makes_it_and_they_are_editable() {
        use crate::site::{SiteChoice, SiteLoad, SitePicker};
        use skyglow_core::world::sites::site_scene;
        let picker = SitePicker {
            radius_km: 120.0,
            ..SitePicker::default()
        };
        let site = picker.position().expect("Kitt Peak");
        assert_eq!(site.name, "Kitt Peak");
        let base = Scene::default();
        let load = SiteLoad::start(site.clone(), picker.radius().expect("valid"), &base)
            .expect("a thread");
        let loaded = load.wait().expect("read");
        // The command line's --site makes the same scene.
        let cli = site_scene(&site, 120.0, Default::default(), &base).expect("read");
        assert_eq!(loaded.scene, cli.scene);
        let mut state = ViewerState::new(base, None);
        state.take_site_scene(&site, loaded);
        let scene = state.scene();
        assert_eq!(scene.observer.latitude_deg, Some(site.latitude_deg));
        assert!(
            state.scene_name().contains("Kitt Peak"),
            "{}",
            state.scene_name()
        );
        assert!(state.unsaved());
        let tucson = scene
            .cities
            .iter()
            .position(|c| c.name == "Tucson")
            .expect("Tucson is within 120 km of Kitt Peak");
        assert!(scene.cities.len() > 10, "{} cities", scene.cities.len());
        // Dataset cities are edited like typed ones.
        state
            .edit_city(tucson, CityEdit::Population(1000.0))
            .expect("valid");
        assert_eq!(
            state.scene().cities[tucson].output,
            CityOutput::Population { population: 1000.0 }
        );
        let [e, n] = city_east_north_km(state.scene(), &state.scene().cities[tucson]);
        state
            .edit_city(
                tucson,
                CityEdit::MoveTo {
                    east_km: e + 5.0,
                    north_km: n,
                },
            )
            .expect("valid");
        assert!(matches!(
            state.scene().cities[tucson].position,
            CityPosition::Geographic { .. }
        ));
        let [e2, _] = city_east_north_km(state.scene(), &state.scene().cities[tucson]);
        assert!((e2 - e - 5.0).abs() < 0.2, "{e} -> {e2}");
        state
            .edit_city(tucson, CityEdit::Population(-1.0))
            .expect_err("refused like any city's");
        // A position far from every town: no city, a dark sky, and a message saying so.
        let ocean = SitePicker {
            choice: SiteChoice::Position,
            latitude_deg: -40.0,
            longitude_deg: -130.0,
            altitude_km: 0.0,
            radius_km: 50.0,
            ..SitePicker::default()
        };
        let at = ocean.position().expect("valid");
        let empty = crate::site::load(&at, 50.0, state.scene(), &|_| {}).expect("read");
        state.take_site_scene(&at, empty);
        assert!(state.scene().cities.is_empty());
        let last = state.messages().last().expect("a message");
        assert!(last.text.contains("no city"), "{}", last.text);
        // Bad positions and radii are refused as --site refuses them.
        let bad = SitePicker {
            choice: SiteChoice::Position,
            latitude_deg: 95.0,
            ..SitePicker::default()
        };
        assert!(bad.position().expect_err("refused").contains("latitude"));
        let wide = SitePicker {
            radius_km: 0.0,
            ..SitePicker::default()
        };
        assert!(wide.radius().is_err());
    }

    #[test]
    fn selecting_a_lamp_sets_the_citys_lamp_and_the_default_and_is_saved_with_the_scene() {
        let dir = tempfile::tempdir().expect("temp dir");
        let mut state = ViewerState::new(Scene::default(), None);
        let lamp_of = |s: &ViewerState, i: usize| s.scene().cities[i].lamp.clone().map(|l| l.name);
        assert_eq!(lamp_of(&state, 0), None, "the scene's default");
        let revision = state.revision();
        state
            .edit_city(0, CityEdit::Lamp(Some("led-4000k".into())))
            .expect("a built-in lamp");
        assert_eq!(lamp_of(&state, 0).as_deref(), Some("led-4000k"));
        assert_eq!(
            state.scene().cities[0].lamp,
            Lamp::builtin("led-4000k"),
            "the built-in spectrum"
        );
        assert_eq!(state.revision(), revision + 1, "a lamp is a scene edit");
        assert!(state.unsaved());
        state.set_default_lamp("lps").expect("a built-in lamp");
        assert_eq!(state.scene().emission.lamp.name, "lps");
        let why = state
            .edit_city(1, CityEdit::Lamp(Some("candle".into())))
            .expect_err("refused");
        assert!(
            why.contains("unknown lamp") && why.contains("led-2700k"),
            "{why}"
        );
        assert!(state.set_default_lamp("").is_err());
        assert_eq!(
            lamp_of(&state, 1),
            None,
            "a refused lamp leaves the city alone"
        );
        // Saved and opened again, the lamps are the scene's.
        let path = dir.path().join("lamps.toml");
        state.save(&path).expect("saved");
        let text = std::fs::read_to_string(&path).expect("written");
        assert!(
            text.contains("lamp = \"led-4000k\"") && text.contains("lamp = \"lps\""),
            "{text}"
        );
        let reopened = ViewerState::open_or_default(Some(&path));
        assert_eq!(reopened.scene(), state.scene());
        // Back to the scene's default.
        state.edit_city(0, CityEdit::Lamp(None)).expect("valid");
        assert_eq!(lamp_of(&state, 0), None);
    }

    fn colour_frame(revision: u64, generation: u64, is_final: bool) -> WorkerEvent {
        let WorkerEvent::Frame(report) = final_frame(revision) else {
            panic!("a frame")
        };
        WorkerEvent::Colour(Box::new(ColourFrame {
            report: FrameReport {
                generation,
                is_final,
                scale: if is_final { 1 } else { 16 },
                ..*report
            },
            bands: vec![skyglow_core::products::colour::BandValues::default()],
            skies: 5,
        }))
    }

    #[test]
    fn the_colour_mode_asks_for_colour_and_an_edit_makes_its_frame_stale() {
        let mut state = ViewerState::new(Scene::default(), None);
        let frame = Frame::whole(Camera::AllSky, 8, 8);
        assert!(!state.render_request(frame).colour);
        state.display.mode = DisplayMode::Colour;
        assert!(state.render_request(frame).colour);
        state.receive(WorkerEvent::ColourProgress {
            generation: 2,
            scale: 16,
            fraction: 0.5,
        });
        assert_eq!(state.render.colour_progress, Some((2, 16, 0.5)));
        state.receive(colour_frame(state.revision(), 2, true));
        assert_eq!(state.render.colour_progress, None, "done");
        assert!(state.render.image_changed);
        assert!(state.shown_colour().expect("a colour frame").1, "current");
        // A late level of an older request is dropped.
        state.receive(colour_frame(state.revision(), 1, false));
        let (shown, _) = state.shown_colour().expect("kept");
        assert_eq!(shown.report.generation, 2);
        state.set_default_lamp("led-3000k").expect("valid");
        let (kept, current) = state.shown_colour().expect("kept until the next one");
        assert!(!current, "an edit makes the colour frame stale");
        assert_eq!(kept.report.generation, 2);
        state.receive(colour_frame(state.revision(), 3, false));
        assert!(state.shown_colour().expect("the new one").1);
        // The PNG export in the colour mode is the colour picture, once its full resolution is in.
        let dir = tempfile::tempdir().expect("temp dir");
        let png = dir.path().join("colour.png");
        let why = state
            .export_job(ExportKind::Png, &png)
            .err()
            .expect("only a preview so far");
        assert!(why.contains("colour frame"), "{why}");
        let WorkerEvent::Colour(mut full) = colour_frame(state.revision(), 4, true) else {
            panic!("a colour frame")
        };
        // Orange light: X, Y, Z of the pixel's luminance.
        let y = f64::from(full.report.image.luminance_cd_m2[0]);
        full.bands[0].0[..3].copy_from_slice(&[1.25 * y, y, 0.15 * y]);
        state.receive(WorkerEvent::Colour(full));
        state
            .export_job(ExportKind::Png, &png)
            .expect("a colour frame")()
        .expect("written");
        let decoded = image::open(&png).expect("a PNG").to_rgb8();
        assert_eq!(
            decoded.dimensions(),
            (1, 1),
            "the picture alone, as --colour-png"
        );
        let [r, _, b] = decoded.get_pixel(0, 0).0;
        assert!(r > b, "orange: {:?}", decoded.get_pixel(0, 0));
    }

    #[test]
    fn the_report_panel_shows_cores_report_of_the_converged_sky_with_units() {
        use crate::report::{ReportRun, indicator_rows, report_method, summary_lines};
        use skyglow_core::products::indicators::GridSpec;
        use skyglow_core::products::report::{Report, measure};
        let grid = GridSpec {
            zenith_nodes_per_panel: 4,
            azimuth_steps: 72,
        };
        let mut state = ViewerState::new(Scene::default(), None);
        state.set_tolerance(0.1).expect("valid");
        assert_eq!(state.report_due(), None, "not wanted yet");
        state.report.wanted = true;
        assert_eq!(state.report_due(), None, "the sky has not converged");
        state.receive(final_frame(state.revision()));
        let revision = state.report_due().expect("due once converged");
        let method = report_method(&state.method(), state.scene());
        assert_eq!(
            report_method(
                &Method::Reference(ReferenceParams { rel_tol: 1e-8 }),
                state.scene()
            )
            .name(),
            "fast",
            "the reference is too slow for a report"
        );
        let run = ReportRun::start(state.scene().clone(), method.clone(), grid, revision)
            .expect("a thread");
        state.report_started(revision);
        assert_eq!(state.report_due(), None, "one report at a time");
        state.receive_report(revision, run.wait());
        assert_eq!(state.report_due(), None, "done for this revision");
        let (shown, current) = state.shown_report().expect("a report");
        assert!(current);
        // The panel shows core's report, the one `skyglow report` prints.
        let direct = Report::new(
            &measure(state.scene(), &method, grid).expect("measured"),
            None,
        );
        // (Equal up to the order of rayon's sums.)
        for (a, b) in shown.indicators().zip(direct.indicators()) {
            assert_eq!((a.key, a.unit), (b.key, b.unit));
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs().max(1e-30);
            assert!(
                close(a.artificial, b.artificial) && close(a.natural, b.natural),
                "{a:?} {b:?}"
            );
        }
        assert_eq!(shown.bortle_class, direct.bortle_class);
        let rows = indicator_rows(shown);
        assert_eq!(rows.len(), 6);
        for row in &rows[..4] {
            assert!(row.artificial.ends_with("cd/m²"), "{row:?}");
            assert!(row.total_mag.ends_with("mag/arcsec²"), "{row:?}");
        }
        for row in &rows[4..] {
            assert!(
                row.artificial.ends_with(" lx") && row.total_mag.is_empty(),
                "{row:?}"
            );
        }
        assert_eq!(
            rows[0].artificial,
            format!("{:.3e} cd/m²", shown.luminances[0].artificial)
        );
        let summary = summary_lines(shown);
        let bortle = summary
            .iter()
            .find(|(k, _)| *k == "Bortle class")
            .expect("Bortle");
        assert_eq!(bortle.1, direct.bortle_class.to_string());
        assert!(summary.iter().any(|(_, v)| v.ends_with("mag/arcsec²")));
        // An edit makes it stale; the next one waits for the new revision's converged frame.
        state
            .edit_city(0, CityEdit::Population(12345.0))
            .expect("valid");
        assert!(!state.shown_report().expect("kept").1);
        assert_eq!(state.report_due(), None);
        state.receive(final_frame(state.revision()));
        assert_eq!(state.report_due(), Some(state.revision()));
    }
}
