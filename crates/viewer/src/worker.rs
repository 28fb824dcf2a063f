//! The render worker: a thread that owns the backend, renders each request progressively (coarse
//! first, then finer, to full resolution) and drops work that a newer request has overtaken, so
//! the window never waits for a render. A backend's slow preparation (the fast method's tables)
//! runs on a thread of its own meanwhile; the worker switches to it when it is ready.
//!
//! A request in colour is rendered twice over: the luminance levels as above, then the colour
//! levels (core's `colour::render_bands`: one render per lamp group and wavelength node; at full
//! resolution on the CPU `colour::render_bands_cpu`, the nodes together, about 3x a luminance
//! render), a preview first and then full resolution, each sent with its progress and dropped like
//! any level when a newer request overtakes it.
//!
//! An edit of a few cities of a tabulated sky is first a preview from the last tables (core
//! `PreparedRenderer::edited`); the edited scene is planned once a frame of it was shown, and its
//! own tables replace the preview when they are built.

use crate::backend::{Backend, Preparation};
use skyglow_core::plan::Views;
use skyglow_core::products::colour::{
    BandValues, ColourImage, ColourPlan, Nodes, render_bands, render_bands_cpu,
};
use skyglow_core::render::{PreparedRenderer, RenderError, no_progress};
use skyglow_core::{Frame, RenderJob};
use skyglow_core::{Image, Method, RenderPlan, Scene, Sky};
use skyglow_model::methods::ReferenceParams;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::sync::atomic::{AtomicU32, AtomicU64, Ordering};
use std::sync::mpsc::{Receiver, Sender, TryRecvError, channel};
use std::time::{Duration, Instant};

/// What to render.
#[derive(Debug, Clone, PartialEq)]
pub struct RenderRequest {
    /// The scene (already validated).
    pub scene: Scene,
    /// Bumped by every accepted scene edit: the worker prepares the sky again when it changes.
    pub scene_revision: u64,
    /// The method and its knob.
    pub method: Method,
    /// The full-resolution frame.
    pub frame: Frame,
    /// Also render the sky in colour (the display's colour mode).
    pub colour: bool,
}

impl RenderRequest {
    /// The render job of the request's sky, planned for the whole sky: the camera moves and
    /// zooms without planning again.
    pub fn job(&self) -> RenderJob {
        RenderJob {
            scene: self.scene.clone(),
            method: self.method.clone(),
            frame: self.frame,
            views: Views::hemisphere(),
        }
    }
}

/// A sky was prepared (quickly, or slowly in the background) for a scene revision and method.
#[derive(Debug, Clone)]
pub struct PreparedReport {
    /// The scene revision.
    pub scene_revision: u64,
    /// The render plan the sky follows: with the quick preparation, and with an edit preview once
    /// its scene was planned (None with the preview itself and with the slow preparation).
    pub plan: Option<RenderPlan>,
    /// How it renders ("direct", "tables").
    pub stage: String,
    /// Wall time of the preparation.
    pub prepare_time: Duration,
    /// Integrand evaluations spent preparing.
    pub setup_evaluations: u64,
    /// The preparation's own error estimate (relative), if it has one.
    pub estimated_error: Option<f64>,
    /// Whether a slower, faster-rendering preparation is on its way.
    pub more_to_come: bool,
}

/// One level of a progressive render.
#[derive(Debug, Clone)]
pub struct FrameReport {
    /// The request generation.
    pub generation: u64,
    /// The scene revision it shows.
    pub scene_revision: u64,
    /// The method, described with its settings, and how it was rendered.
    pub method: String,
    /// The backend's name.
    pub backend: String,
    /// 1/scale of the full resolution (1 = full).
    pub scale: usize,
    /// Whether this is the full-resolution level (the last).
    pub is_final: bool,
    /// The frame of this level.
    pub frame: Frame,
    /// The image (cd/m²).
    pub image: Image,
    /// Integrand evaluations of this level.
    pub evaluations: u64,
    /// Wall time of this level.
    pub render_time: Duration,
    /// Wall time from the request reaching the worker to the end of this level.
    pub since_request: Duration,
}

/// One level of a colour render: the photopic image and the bands of every pixel.
#[derive(Debug, Clone)]
pub struct ColourFrame {
    /// The level, as a luminance level's report: its image is the photopic luminance from the
    /// lamp spectra (cd/m²), its evaluations those of all node skies.
    pub report: FrameReport,
    /// The bands of each pixel (core's `BandValues`; 0 off the sky), row-major as the image.
    pub bands: Vec<BandValues>,
    /// The node skies rendered (lamp groups × wavelength nodes).
    pub skies: usize,
}

/// The measured error of a final frame: a few pixels evaluated again with the reference method.
#[derive(Debug, Clone, PartialEq)]
pub struct ProbeReport {
    /// The request generation.
    pub generation: u64,
    /// How many pixels were checked.
    pub probes: usize,
    /// Largest relative error of those pixels against the reference.
    pub max_relative_error: f64,
    /// Mean relative error.
    pub mean_relative_error: f64,
}

/// What the worker sends back.
#[derive(Debug, Clone)]
pub enum WorkerEvent {
    /// A sky was prepared (its plan and cost).
    Prepared(Box<PreparedReport>),
    /// A level of a render.
    Frame(Box<FrameReport>),
    /// The error of the final frame, measured.
    Probes(ProbeReport),
    /// A level of a colour render.
    Colour(Box<ColourFrame>),
    /// How far the colour level in progress has come.
    ColourProgress {
        /// The request generation.
        generation: u64,
        /// 1/scale of the full resolution of the level.
        scale: usize,
        /// The fraction done, over all its node skies.
        fraction: f64,
    },
    /// The finer levels wait for the slow preparation (they would take too long without it).
    Waiting {
        /// The request generation.
        generation: u64,
    },
    /// Something failed (the message is for the window).
    Failed {
        /// The request generation.
        generation: u64,
        /// What went wrong.
        message: String,
    },
}

/// The first level of a render aims to be ready within this time.
const FIRST_LEVEL_BUDGET_S: f64 = 0.04;

/// While a slow preparation is on its way, no level estimated to take longer is started.
const LEVEL_BUDGET_WHILE_PREPARING_S: f64 = 0.3;

/// The resolution divisors tried for the first level, coarsest first.
const SCALES: [usize; 6] = [32, 16, 8, 4, 2, 1];

/// A colour preview aims to be ready within this time (it renders every node sky directly).
const COLOUR_PREVIEW_BUDGET_S: f64 = 0.5;

/// The colour preview's divisor while its speed is unknown: a colour render costs several
/// luminance renders, so coarser than a luminance level's first guess.
const COLOUR_UNKNOWN_PACE_SCALE: usize = 16;

/// The divisor of a colour preview of `pixels` (at full resolution) in `skies` node skies: the
/// finest below full resolution whose estimated time fits [`COLOUR_PREVIEW_BUDGET_S`], given the
/// measured seconds per pixel and node sky of earlier previews.
pub fn colour_preview_scale(pixels: usize, skies: usize, seconds_per_pixel: Option<f64>) -> usize {
    let Some(s) = seconds_per_pixel else {
        return COLOUR_UNKNOWN_PACE_SCALE;
    };
    SCALES
        .iter()
        .rev()
        .copied()
        .filter(|&k| k > 1)
        .find(|&k| (pixels / (k * k)) as f64 * s * skies as f64 <= COLOUR_PREVIEW_BUDGET_S)
        .unwrap_or(SCALES[0])
}

/// The first level while the speed is unknown: 1/8, or the coarsest when the renderer is known
/// to be slow per pixel (a sky rendered directly while its tables are built).
fn unknown_pace_scale(slow: bool) -> usize {
    if slow { SCALES[0] } else { 8 }
}

/// The levels of a progressive render of `pixels` (at full resolution), coarsest first, ending at
/// full resolution: the first is the finest whose estimated time fits the budget (`first` while
/// the speed is unknown), then each halves the divisor.
pub fn progressive_scales(
    pixels: usize,
    seconds_per_pixel: Option<f64>,
    first: usize,
) -> Vec<usize> {
    let first = match seconds_per_pixel {
        None => first,
        Some(s) => SCALES
            .iter()
            .rev()
            .copied()
            .find(|&k| (pixels / (k * k)) as f64 * s <= FIRST_LEVEL_BUDGET_S)
            .unwrap_or(SCALES[0]),
    };
    let mut scales = vec![first.max(1)];
    while let Some(&last) = scales.last()
        && last > 1
    {
        scales.push(last / 2);
    }
    scales
}

/// What reaches the worker thread.
enum Inbox {
    Request(u64, Box<RenderRequest>),
    Prepared {
        revision: u64,
        method: Method,
        result: Result<Box<dyn PreparedRenderer>, String>,
        time: Duration,
    },
    Stop,
}

/// The handle the window holds: submit requests, collect events.
pub struct RenderWorker {
    inbox: Sender<Inbox>,
    events: Receiver<WorkerEvent>,
    latest: Arc<AtomicU64>,
    next_generation: u64,
    backend_name: String,
}

impl RenderWorker {
    /// Start the worker thread with `backend`; `notify` is called after every event (the window
    /// passes `Context::request_repaint`; it is called from the render's own threads too).
    pub fn spawn(backend: Box<dyn Backend>, notify: Notify) -> std::io::Result<Self> {
        let (inbox_tx, inbox_rx) = channel();
        let (event_tx, event_rx) = channel();
        let latest = Arc::new(AtomicU64::new(0));
        let backend_name = backend.name();
        let mut worker = Worker {
            backend,
            backend_name: backend_name.clone(),
            inbox: inbox_tx.clone(),
            events: event_tx,
            latest: latest.clone(),
            notify,
            current: None,
            edit_base: None,
            building: false,
            queued_build: None,
            finest_sent: None,
            finest_colour_sent: None,
            colour_pace: None,
        };
        std::thread::Builder::new()
            .name("skyglow-render".into())
            .spawn(move || worker.run(&inbox_rx))?;
        Ok(RenderWorker {
            inbox: inbox_tx,
            events: event_rx,
            latest,
            next_generation: 0,
            backend_name,
        })
    }

    /// The backend's name.
    pub fn backend_name(&self) -> &str {
        &self.backend_name
    }

    /// Render `request`, overtaking whatever is in progress; returns its generation.
    pub fn submit(&mut self, request: RenderRequest) -> u64 {
        self.next_generation += 1;
        let generation = self.next_generation;
        self.latest.store(generation, Ordering::SeqCst);
        // A send fails only once the worker has gone; `poll` then reports it.
        let _ = self
            .inbox
            .send(Inbox::Request(generation, Box::new(request)));
        generation
    }

    /// The generation of the latest request.
    pub fn latest_generation(&self) -> u64 {
        self.next_generation
    }

    /// Every event that has arrived; an event says so if the worker has stopped.
    pub fn poll(&self) -> Vec<WorkerEvent> {
        let mut out = Vec::new();
        loop {
            match self.events.try_recv() {
                Ok(event) => out.push(event),
                Err(TryRecvError::Empty) => break,
                Err(TryRecvError::Disconnected) => {
                    out.push(WorkerEvent::Failed {
                        generation: self.next_generation,
                        message: "the render worker has stopped".into(),
                    });
                    break;
                }
            }
        }
        out
    }
}

impl Drop for RenderWorker {
    fn drop(&mut self) {
        // Cancel what is running and stop the thread (it is not joined: closing the window
        // never waits for a render or a table build).
        self.latest.store(u64::MAX, Ordering::SeqCst);
        let _ = self.inbox.send(Inbox::Stop);
    }
}

/// What the worker calls after each event.
pub type Notify = Box<dyn Fn() + Send + Sync>;

/// The sky the worker renders now.
struct Current {
    /// The scene revision the sky was prepared for (its slow preparation is tagged with it).
    revision: u64,
    /// The newest scene revision it renders: later than `revision` after edits of lamps only.
    serves_revision: u64,
    /// The scene, lamps left out ([`without_lamps`]).
    luminance_scene: Scene,
    method: Method,
    /// The prepared sky and its plan; None while an edit preview waits for its scene's own plan
    /// (made once a frame of the preview was shown).
    sky: Option<Arc<Sky>>,
    prepared: Arc<dyn PreparedRenderer>,
    /// Measured seconds per pixel of `prepared`.
    pace: Option<f64>,
    /// A slow preparation for this sky is on its way (not started, running or queued).
    slow_pending: bool,
    /// The slow preparation, until it is started.
    slow_start: Option<Preparation>,
}

/// The newest tables the slow preparation built, and the scene they are for (lamps left out):
/// an edit of a few of its cities is rendered from them at once ([`PreparedRenderer::edited`])
/// while the edited scene's own plan and tables are made.
struct EditBase {
    scene: Scene,
    method: Method,
    renderer: Arc<dyn PreparedRenderer>,
}

struct Worker {
    backend: Box<dyn Backend>,
    backend_name: String,
    inbox: Sender<Inbox>,
    events: Sender<WorkerEvent>,
    latest: Arc<AtomicU64>,
    notify: Notify,
    current: Option<Current>,
    edit_base: Option<EditBase>,
    /// A slow preparation is running (at most one at a time: the machine has few cores).
    building: bool,
    /// The newest slow preparation waiting for the running one to end.
    queued_build: Option<(u64, Method, Preparation)>,
    /// The finest level sent for a generation: a render of it again (with the tables) starts
    /// finer, never showing a coarser image than the one on screen.
    finest_sent: Option<(u64, usize)>,
    /// The finest colour level sent for a generation (as `finest_sent`).
    finest_colour_sent: Option<(u64, usize)>,
    /// Measured seconds per pixel and node sky of the colour previews.
    colour_pace: Option<f64>,
}

/// `scene` with every lamp the default one: what a luminance render depends on (the V-band
/// model does not read the lamps; only colour renders do).
fn without_lamps(scene: &Scene) -> Scene {
    let mut s = scene.clone();
    s.emission.lamp = skyglow_model::spectrum::Lamp::default();
    s.cities.iter_mut().for_each(|c| c.lamp = None);
    s
}

/// The pixels checked against the reference: the brightest and the faintest sky pixel and a 3×3
/// grid, all in the sky.
pub fn probe_pixels(image: &Image) -> Vec<[usize; 2]> {
    let sky: Vec<usize> = (0..image.in_sky.len())
        .filter(|&i| image.in_sky[i])
        .collect();
    let key = |i: &&usize| image.luminance_cd_m2[**i];
    let mut picks = Vec::new();
    if let Some(&i) = sky.iter().max_by(|a, b| key(a).total_cmp(&key(b))) {
        picks.push(i);
    }
    if let Some(&i) = sky.iter().min_by(|a, b| key(a).total_cmp(&key(b))) {
        picks.push(i);
    }
    for gy in 1..=3 {
        for gx in 1..=3 {
            let (x, y) = (gx * image.width / 4, gy * image.height / 4);
            let i = y * image.width + x;
            if i < image.in_sky.len() && image.in_sky[i] {
                picks.push(i);
            }
        }
    }
    picks.dedup();
    picks
        .into_iter()
        .map(|i| [i % image.width, i / image.width])
        .collect()
}

fn panic_message(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

impl Worker {
    fn send(&self, event: WorkerEvent) -> bool {
        let ok = self.events.send(event).is_ok();
        (self.notify)();
        ok
    }

    fn is_current(&self, generation: u64) -> bool {
        self.latest.load(Ordering::SeqCst) == generation
    }

    fn run(&mut self, inbox: &Receiver<Inbox>) {
        let mut job: Option<(u64, Box<RenderRequest>, Instant)> = None;
        let mut pending = false;
        loop {
            let message = if pending {
                match inbox.try_recv() {
                    Ok(m) => Some(m),
                    Err(TryRecvError::Empty) => None,
                    Err(TryRecvError::Disconnected) => return,
                }
            } else {
                match inbox.recv() {
                    Ok(m) => Some(m),
                    Err(_) => return,
                }
            };
            match message {
                Some(Inbox::Stop) => return,
                Some(Inbox::Request(generation, request)) => {
                    job = Some((generation, request, Instant::now()));
                    pending = true;
                }
                Some(Inbox::Prepared {
                    revision,
                    method,
                    result,
                    time,
                }) => {
                    if self.take_prepared(revision, &method, result, time) {
                        pending = true;
                    }
                }
                None => {
                    // Nothing more queued: render the newest request.
                    if let Some((generation, request, received)) = &job {
                        let (generation, received) = (*generation, *received);
                        let request = request.clone();
                        let outcome = catch_unwind(AssertUnwindSafe(|| {
                            self.render(generation, &request, received)
                        }));
                        let failure = match outcome {
                            Ok(Ok(())) => None,
                            Ok(Err(message)) => Some(message),
                            Err(payload) => {
                                Some(format!("the renderer failed: {}", panic_message(&*payload)))
                            }
                        };
                        if let Some(message) = failure {
                            self.current = None;
                            if !self.send(WorkerEvent::Failed {
                                generation,
                                message,
                            }) {
                                return;
                            }
                        }
                    }
                    pending = false;
                }
            }
        }
    }

    /// A slow preparation has finished: use it if it is for the sky being rendered; whether the
    /// current request should be rendered again.
    fn take_prepared(
        &mut self,
        revision: u64,
        method: &Method,
        result: Result<Box<dyn PreparedRenderer>, String>,
        time: Duration,
    ) -> bool {
        self.building = false;
        if let Some((revision, method, build)) = self.queued_build.take() {
            self.start_build(revision, method, build);
        }
        let Some(current) = &mut self.current else {
            return false;
        };
        if current.revision != revision || current.method != *method {
            return false;
        }
        current.slow_pending = false;
        match result {
            Ok(prepared) => {
                let report = PreparedReport {
                    scene_revision: current.serves_revision,
                    plan: None,
                    stage: prepared.describe(),
                    prepare_time: time,
                    setup_evaluations: prepared.setup_evaluations(),
                    estimated_error: prepared.estimated_error(),
                    more_to_come: false,
                };
                let prepared: Arc<dyn PreparedRenderer> = Arc::from(prepared);
                self.edit_base = Some(EditBase {
                    scene: current.luminance_scene.clone(),
                    method: current.method.clone(),
                    renderer: prepared.clone(),
                });
                current.prepared = prepared;
                current.pace = None;
                self.send(WorkerEvent::Prepared(Box::new(report)));
            }
            Err(message) => {
                self.send(WorkerEvent::Failed {
                    generation: self.latest.load(Ordering::SeqCst),
                    message: format!("{message}; rendering directly"),
                });
            }
        }
        true
    }

    fn start_build(&mut self, revision: u64, method: Method, build: Preparation) {
        if self.building {
            self.queued_build = Some((revision, method, build));
            return;
        }
        self.building = true;
        let inbox = self.inbox.clone();
        let spawned = std::thread::Builder::new()
            .name("skyglow-prepare".into())
            .spawn(move || {
                let started = Instant::now();
                let result = catch_unwind(AssertUnwindSafe(build))
                    .unwrap_or_else(|p| Err(format!("preparing failed: {}", panic_message(&*p))));
                let _ = inbox.send(Inbox::Prepared {
                    revision,
                    method,
                    result,
                    time: started.elapsed(),
                });
            });
        if spawned.is_err() {
            self.building = false;
        }
    }

    /// Make `current` the sky of `request` (quickly), starting its slow preparation if any.
    fn prepare(&mut self, request: &RenderRequest) -> Result<(), String> {
        if let Some(c) = &mut self.current
            && c.method == request.method
        {
            if c.serves_revision == request.scene_revision {
                return Ok(());
            }
            // A lamp edit leaves the luminance as it was: the sky, its tables and its pace stay.
            if c.luminance_scene == without_lamps(&request.scene) {
                c.serves_revision = request.scene_revision;
                let report = PreparedReport {
                    scene_revision: request.scene_revision,
                    plan: c.sky.as_ref().map(|s| s.plan.clone()),
                    stage: format!("{}, kept (only lamps changed)", c.prepared.describe()),
                    prepare_time: Duration::ZERO,
                    setup_evaluations: 0,
                    estimated_error: c.prepared.estimated_error(),
                    more_to_come: c.slow_pending,
                };
                self.send(WorkerEvent::Prepared(Box::new(report)));
                return Ok(());
            }
        }
        let started = Instant::now();
        if self.prepare_edit(request, started) {
            return Ok(());
        }
        let sky = request.job().sky();
        let prepared: Arc<dyn PreparedRenderer> =
            Arc::from(self.backend.prepare(&sky, &request.method)?);
        let slow = self.backend.slow_preparation(&sky, &request.method);
        self.send(WorkerEvent::Prepared(Box::new(PreparedReport {
            scene_revision: request.scene_revision,
            plan: Some(sky.plan.clone()),
            stage: prepared.describe(),
            prepare_time: started.elapsed(),
            setup_evaluations: prepared.setup_evaluations(),
            estimated_error: prepared.estimated_error(),
            more_to_come: slow.is_some(),
        })));
        self.current = Some(Current {
            revision: request.scene_revision,
            serves_revision: request.scene_revision,
            luminance_scene: without_lamps(&request.scene),
            method: request.method.clone(),
            sky: Some(sky),
            prepared,
            pace: None,
            slow_pending: slow.is_some(),
            slow_start: slow,
        });
        Ok(())
    }

    /// Make `current` an edit preview if `request`'s scene is the newest tables' with a few cities
    /// edited: those tables, corrected for the edited cities, at once. Whether it did.
    fn prepare_edit(&mut self, request: &RenderRequest, started: Instant) -> bool {
        let Some(base) = &self.edit_base else {
            return false;
        };
        let luminance_scene = without_lamps(&request.scene);
        if base.method != request.method {
            return false;
        }
        let Some(edited) = base.renderer.edited(&base.scene, &luminance_scene) else {
            return false;
        };
        let prepared: Arc<dyn PreparedRenderer> = Arc::from(edited);
        self.send(WorkerEvent::Prepared(Box::new(PreparedReport {
            scene_revision: request.scene_revision,
            plan: None,
            stage: prepared.describe(),
            prepare_time: started.elapsed(),
            setup_evaluations: 0,
            estimated_error: prepared.estimated_error(),
            more_to_come: true,
        })));
        // The preview renders as fast as the tables: their pace is its first guess.
        let pace = (self.current.as_ref())
            .filter(|c| Arc::ptr_eq(&c.prepared, &base.renderer))
            .and_then(|c| c.pace);
        self.current = Some(Current {
            revision: request.scene_revision,
            serves_revision: request.scene_revision,
            luminance_scene,
            method: request.method.clone(),
            sky: None,
            prepared,
            pace,
            slow_pending: true,
            slow_start: None,
        });
        true
    }

    /// An edit preview was shown: plan its scene and queue the scene's own tables (planning 10,000
    /// towns takes a few tenths of a second, so a drag plans only where it stops).
    fn plan_edited_scene(&mut self, request: &RenderRequest) {
        let Some(current) = &mut self.current else {
            return;
        };
        if current.sky.is_some() || current.serves_revision != request.scene_revision {
            return;
        }
        let started = Instant::now();
        let sky = request.job().sky();
        current.slow_start = self.backend.slow_preparation(&sky, &request.method);
        current.slow_pending = current.slow_start.is_some();
        let report = PreparedReport {
            scene_revision: request.scene_revision,
            plan: Some(sky.plan.clone()),
            stage: current.prepared.describe(),
            prepare_time: started.elapsed(),
            setup_evaluations: 0,
            estimated_error: current.prepared.estimated_error(),
            more_to_come: current.slow_pending,
        };
        current.sky = Some(sky);
        self.send(WorkerEvent::Prepared(Box::new(report)));
    }

    /// Render every level of `request` that is worth it now, then check the final frame.
    fn render(
        &mut self,
        generation: u64,
        request: &RenderRequest,
        received: Instant,
    ) -> Result<(), String> {
        if !self.is_current(generation) {
            return Ok(());
        }
        self.prepare(request)?;
        let final_image = self.render_levels(generation, request, received);
        if self.is_current(generation) {
            self.plan_edited_scene(request);
        }
        // Start the slow preparation once a frame of this sky was shown and no newer request has
        // come meanwhile: dragging a city makes a sky per step, and each would be wasted.
        if self.is_current(generation)
            && let Some(current) = &mut self.current
            && let Some(build) = current.slow_start.take()
        {
            let (revision, method) = (current.revision, current.method.clone());
            self.start_build(revision, method, build);
        }
        if let Some(image) = final_image
            && !matches!(request.method, Method::Reference(_))
            && let Some(current) = &self.current
            && let Some(sky) = &current.sky
        {
            self.probe(sky, generation, &request.frame, &image);
        }
        if request.colour {
            // Full-resolution colour waits for the full-resolution luminance frame (which may
            // wait for the fast tables): the worker is busy for the whole colour level.
            let luminance_done = self.finest_sent == Some((generation, 1));
            self.render_colour_levels(generation, request, received, luminance_done);
        }
        Ok(())
    }

    /// The colour levels of `request` not yet sent: a preview, then full resolution if
    /// `full_resolution`; each is sent whole, or dropped when a newer request overtakes it.
    fn render_colour_levels(
        &mut self,
        generation: u64,
        request: &RenderRequest,
        received: Instant,
        full_resolution: bool,
    ) {
        let skies = ColourPlan::new(&request.scene, Nodes::default())
            .sky_count()
            .max(1);
        let preview = colour_preview_scale(request.frame.pixels(), skies, self.colour_pace);
        let mut scales = vec![preview, 1];
        scales.dedup();
        if let Some((g, finest)) = self.finest_colour_sent
            && g == generation
        {
            scales.retain(|&s| s < finest);
        }
        if !full_resolution {
            scales.retain(|&s| s > 1);
        }
        for scale in scales {
            if !self.is_current(generation) {
                return;
            }
            let started = Instant::now();
            let colour = match self.render_colour(generation, request, scale, skies) {
                Ok(c) => c,
                Err(RenderError::Cancelled) => return,
                Err(RenderError::Failed(message)) => {
                    self.send(WorkerEvent::Failed {
                        generation,
                        message: format!("the colour render failed: {message}"),
                    });
                    return;
                }
            };
            let render_time = started.elapsed();
            let frame = request.frame.scaled(scale);
            if scale > 1 {
                let per_pixel = render_time.as_secs_f64() / (frame.pixels().max(1) * skies) as f64;
                self.colour_pace = Some(per_pixel);
            }
            let ColourImage {
                image,
                bands,
                evaluations,
                skies,
            } = colour;
            let report = FrameReport {
                generation,
                scene_revision: request.scene_revision,
                method: format!("{} · colour, {skies} node skies", request.method.describe()),
                backend: self.backend_name.clone(),
                scale,
                is_final: scale == 1,
                frame,
                image,
                evaluations,
                render_time,
                since_request: received.elapsed(),
            };
            let event = WorkerEvent::Colour(Box::new(ColourFrame {
                report,
                bands,
                skies,
            }));
            if !self.send(event) {
                return;
            }
            self.finest_colour_sent = Some((generation, scale));
        }
    }

    /// One colour level of `request` at 1/`scale` resolution: every node sky prepared by the
    /// backend (a preview quickly, directly; full resolution by its slow preparation where it has
    /// one, the fast tables, which the whole frame repays) and rendered with progress.
    fn render_colour(
        &mut self,
        generation: u64,
        request: &RenderRequest,
        scale: usize,
        skies: usize,
    ) -> Result<ColourImage, RenderError> {
        let frame = request.frame.scaled(scale);
        let latest = self.latest.clone();
        let cancelled = move || latest.load(Ordering::SeqCst) != generation;
        let (backend, events, notify) = (&mut self.backend, &self.events, &self.notify);
        // Whole percents sent so far: a progress event per percent, not per row.
        let sent = AtomicU32::new(0);
        let report = |fraction: f64| {
            let percent = (100.0 * fraction) as u32;
            if sent.fetch_max(percent, Ordering::SeqCst) < percent {
                let _ = events.send(WorkerEvent::ColourProgress {
                    generation,
                    scale,
                    fraction,
                });
                notify();
            }
        };
        // Full resolution on the CPU: the wavelength nodes rendered together (one table grid and
        // one walk along each line of sight for all of them, about a third of the node-by-node
        // cost), in the backend's pool.
        if let (1, Some(pool)) = (scale, backend.cpu_pool()) {
            let progress = |done: usize, total: usize| report(done as f64 / total.max(1) as f64);
            let render = || {
                render_bands_cpu(
                    &request.scene,
                    &frame,
                    &request.method,
                    &progress,
                    &cancelled,
                )
            };
            return crate::backend::run_in(&pool, render);
        }
        render_bands(&request.scene, &frame, &request.method, |k, sky, method| {
            if cancelled() {
                return Err(RenderError::Cancelled);
            }
            let slow = if scale == 1 {
                backend.slow_preparation(sky, method)
            } else {
                None
            };
            let prepared = match slow {
                Some(build) => build(),
                None => backend.prepare(sky, method),
            }
            .map_err(RenderError::Failed)?;
            let progress = |done: usize, total: usize| {
                report((k as f64 + done as f64 / total.max(1) as f64) / skies as f64)
            };
            let rendered = prepared.render(&frame, &progress, &cancelled)?;
            let image = &rendered.image;
            if let Some(bad) = image
                .luminance_cd_m2
                .iter()
                .find(|v| !v.is_finite() || **v < 0.0)
            {
                return Err(RenderError::Failed(format!(
                    "node sky {k} has an invalid pixel value ({bad})"
                )));
            }
            Ok(rendered)
        })
    }

    /// Render the levels of `request` coarse to fine, until overtaken or until a level would be
    /// too slow before the slow preparation is ready; the full-resolution image, if it was reached.
    fn render_levels(
        &mut self,
        generation: u64,
        request: &RenderRequest,
        received: Instant,
    ) -> Option<Image> {
        let current = self.current.as_mut()?;
        let method = format!(
            "{} · {}",
            request.method.describe(),
            current.prepared.describe()
        );
        let latest = self.latest.clone();
        let cancelled = move || latest.load(Ordering::SeqCst) != generation;
        let (events, notify) = (&self.events, &self.notify);
        let first = unknown_pace_scale(current.slow_pending);
        let mut scales = progressive_scales(request.frame.pixels(), current.pace, first);
        if let Some((g, finest)) = self.finest_sent
            && g == generation
        {
            scales.retain(|&s| s < finest);
        }
        for (level, scale) in scales.into_iter().enumerate() {
            if cancelled() {
                return None;
            }
            let frame = request.frame.scaled(scale);
            // The first level always; finer ones wait for the slow preparation if they are slow.
            if current.slow_pending
                && level > 0
                && current
                    .pace
                    .is_some_and(|s| s * frame.pixels() as f64 > LEVEL_BUDGET_WHILE_PREPARING_S)
            {
                let _ = events.send(WorkerEvent::Waiting { generation });
                notify();
                return None;
            }
            let started = Instant::now();
            let rendered = match current.prepared.render(&frame, &no_progress, &cancelled) {
                Ok(r) => r,
                Err(RenderError::Cancelled) => return None,
                Err(RenderError::Failed(message)) => {
                    let _ = events.send(WorkerEvent::Failed {
                        generation,
                        message: format!("rendering failed: {message}"),
                    });
                    notify();
                    return None;
                }
            };
            let render_time = started.elapsed();
            let measured = render_time.as_secs_f64() / frame.pixels().max(1) as f64;
            current.pace = Some(match current.pace {
                Some(old) => 0.5 * (old + measured),
                None => measured,
            });
            let is_final = scale == 1;
            let final_image = is_final.then(|| rendered.image.clone());
            let report = FrameReport {
                generation,
                scene_revision: request.scene_revision,
                method: method.clone(),
                backend: self.backend_name.clone(),
                scale,
                is_final,
                frame,
                image: rendered.image,
                evaluations: rendered.evaluations,
                render_time,
                since_request: received.elapsed(),
            };
            if events.send(WorkerEvent::Frame(Box::new(report))).is_err() {
                return None;
            }
            notify();
            self.finest_sent = Some((generation, scale));
            if final_image.is_some() {
                return final_image;
            }
        }
        None
    }

    /// Check a few pixels of the final image against the reference method.
    fn probe(&self, sky: &Sky, generation: u64, frame: &Frame, image: &Image) {
        // 1e-6 is ample to measure errors near the 1e-2 of a fast render, and much quicker than 1e-8.
        let reference = Method::Reference(ReferenceParams { rel_tol: 1e-6 });
        let (mut max, mut sum, mut n) = (0.0f64, 0.0f64, 0usize);
        for [x, y] in probe_pixels(image) {
            if !self.is_current(generation) {
                return;
            }
            let Some(dir) = frame.direction(x, y) else {
                continue;
            };
            let truth = sky.eval(dir, &reference).luminance_cd_m2;
            if truth > 0.0 {
                let e = (f64::from(image.get(x, y)) - truth).abs() / truth;
                max = max.max(e);
                sum += e;
                n += 1;
            }
        }
        if n > 0 && self.is_current(generation) {
            self.send(WorkerEvent::Probes(ProbeReport {
                generation,
                probes: n,
                max_relative_error: max,
                mean_relative_error: sum / n as f64,
            }));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::backend::CpuBackend;
    use skyglow_core::Camera;
    use skyglow_model::methods::FastParams;

    #[test]
    fn progressive_scales_start_coarse_and_end_at_full_resolution() {
        assert_eq!(progressive_scales(640 * 480, None, 8), vec![8, 4, 2, 1]);
        assert_eq!(
            progressive_scales(640 * 480, None, unknown_pace_scale(true)),
            vec![32, 16, 8, 4, 2, 1]
        );
        // Fast enough to render everything at once within the budget.
        assert_eq!(progressive_scales(100 * 100, Some(1e-7), 8), vec![1]);
        // Very slow: start at the coarsest level.
        assert_eq!(
            progressive_scales(640 * 480, Some(1e-2), 8),
            vec![32, 16, 8, 4, 2, 1]
        );
    }

    fn request(frame: Frame, revision: u64, method: &str) -> RenderRequest {
        RenderRequest {
            scene: Scene::default(),
            scene_revision: revision,
            method: match method {
                // A loose tolerance keeps the table build short.
                "fast" => Method::Fast(FastParams { tolerance: 0.1 }),
                other => Method::from_name(other).expect("a method"),
            },
            frame,
            colour: false,
        }
    }

    fn spawn() -> RenderWorker {
        RenderWorker::spawn(Box::new(CpuBackend::default()), Box::new(|| {})).expect("thread")
    }

    /// Events until `done` says so (or a generous time has passed: a failure, not a timing).
    fn wait_until(worker: &RenderWorker, done: impl Fn(&WorkerEvent) -> bool) -> Vec<WorkerEvent> {
        let mut seen = Vec::new();
        for _ in 0..60_000 {
            for event in worker.poll() {
                if let WorkerEvent::Failed { message, .. } = &event {
                    panic!("worker failed: {message}");
                }
                let stop = done(&event);
                seen.push(event);
                if stop {
                    return seen;
                }
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        panic!("the awaited event never came; saw {} events", seen.len());
    }

    fn is_final_of(generation: u64) -> impl Fn(&WorkerEvent) -> bool {
        move |e| matches!(e, WorkerEvent::Frame(f) if f.generation == generation && f.is_final)
    }

    fn frames(events: &[WorkerEvent]) -> Vec<&FrameReport> {
        events
            .iter()
            .filter_map(|e| match e {
                WorkerEvent::Frame(f) => Some(&**f),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn worker_refines_to_full_resolution_and_drops_overtaken_requests() {
        let mut worker = spawn();
        let big = Frame::whole(Camera::AllSky, 96, 96);
        let first = worker.submit(request(big, 1, "uniform"));
        let small = Frame::whole(Camera::AllSky, 40, 30);
        let second = worker.submit(request(small, 1, "uniform"));
        // The final frame of a per-pixel method is checked against the reference: its probe report
        // comes after the final frame, so waiting for it sees every frame (waiting for the final
        // frame first could drop a report that came in the same poll, and then wait forever).
        let events = wait_until(
            &worker,
            |e| matches!(e, WorkerEvent::Probes(p) if p.generation == second),
        );
        let frames = frames(&events);
        assert!(
            frames.iter().all(|f| f.generation != first || !f.is_final),
            "the overtaken request must not reach full resolution"
        );
        let last = frames.last().expect("frames");
        assert_eq!((last.image.width, last.image.height), (40, 30));
        let current: Vec<usize> = frames
            .iter()
            .filter(|f| f.generation == second)
            .map(|f| f.scale)
            .collect();
        assert!(
            current.windows(2).all(|w| w[0] > w[1]),
            "coarse to fine: {current:?}"
        );
        assert_eq!(current.last(), Some(&1));
        assert!(frames.iter().any(|f| f.generation == second && f.is_final));
    }

    #[test]
    fn a_camera_change_reuses_the_prepared_sky_and_a_scene_change_prepares_again() {
        let mut worker = spawn();
        let frame = Frame::whole(Camera::AllSky, 24, 24);
        let prepared = |events: &[WorkerEvent]| {
            events
                .iter()
                .filter(|e| matches!(e, WorkerEvent::Prepared(_)))
                .count()
        };
        let g1 = worker.submit(request(frame, 1, "paper"));
        assert_eq!(prepared(&wait_until(&worker, is_final_of(g1))), 1);
        let moved = Frame::whole(Camera::from_name("perspective").expect("camera"), 24, 24);
        let g2 = worker.submit(request(moved, 1, "paper"));
        assert_eq!(prepared(&wait_until(&worker, is_final_of(g2))), 0);
        let g3 = worker.submit(request(moved, 2, "paper"));
        assert_eq!(prepared(&wait_until(&worker, is_final_of(g3))), 1);
    }

    #[test]
    fn the_fast_method_switches_to_its_tables_once_they_are_built() {
        let mut worker = spawn();
        let frame = Frame::whole(Camera::AllSky, 32, 32);
        let g = worker.submit(request(frame, 1, "fast"));
        let events = wait_until(
            &worker,
            |e| matches!(e, WorkerEvent::Prepared(p) if p.stage == "tables"),
        );
        let stages: Vec<(&str, Option<f64>, bool)> = events
            .iter()
            .filter_map(|e| match e {
                WorkerEvent::Prepared(p) => {
                    Some((p.stage.as_str(), p.estimated_error, p.more_to_come))
                }
                _ => None,
            })
            .collect();
        assert_eq!(stages.first(), Some(&("direct", None, true)), "{stages:?}");
        assert!(
            stages
                .last()
                .is_some_and(|(s, e, more)| *s == "tables" && e.is_some() && !more),
            "{stages:?}"
        );
        let f = frames(&events);
        assert!(f.iter().all(|f| f.generation == g));
        assert!(f.first().is_some_and(|f| f.method.ends_with("direct")));
        // Never a coarser image for the same request once a finer one was shown.
        let scales: Vec<usize> = f.iter().map(|f| f.scale).collect();
        assert!(scales.windows(2).all(|w| w[1] < w[0]), "{scales:?}");
        // The next view of the same sky renders from the tables.
        let moved = Frame::whole(Camera::from_name("perspective").expect("camera"), 32, 32);
        let g2 = worker.submit(request(moved, 1, "fast"));
        let events = wait_until(&worker, is_final_of(g2));
        let last = frames(&events).pop().expect("a frame").clone();
        assert!(last.method.ends_with("tables"), "{}", last.method);
    }

    #[test]
    fn moving_one_city_renders_from_the_tables_at_once_then_from_its_own_tables() {
        let mut worker = spawn();
        let frame = Frame::whole(Camera::AllSky, 32, 32);
        let g1 = worker.submit(request(frame, 1, "fast"));
        wait_until(
            &worker,
            |e| matches!(e, WorkerEvent::Prepared(p) if p.stage == "tables"),
        );
        let _ = g1;
        let mut moved = request(frame, 2, "fast");
        let city = &mut moved.scene.cities[0];
        *city = skyglow_core::City::point(&city.name, 25.0, -30.0, 2e5);
        let g2 = worker.submit(moved.clone());
        let events = wait_until(
            &worker,
            |e| matches!(e, WorkerEvent::Prepared(p) if p.stage == "tables"),
        );
        let stages: Vec<(&str, bool, bool)> = events
            .iter()
            .filter_map(|e| match e {
                WorkerEvent::Prepared(p) => {
                    Some((p.stage.as_str(), p.plan.is_some(), p.more_to_come))
                }
                _ => None,
            })
            .collect();
        // The preview at once (no plan yet), its plan after its first frame, then its own tables.
        let preview = "tables, 1 cities out and 1 in (a preview)";
        assert_eq!(
            stages,
            vec![
                (preview, false, true),
                (preview, true, true),
                ("tables", false, false)
            ]
        );
        // (Frames of the first request, rendered again from its tables, may come before them.)
        let f: Vec<&FrameReport> = (frames(&events).into_iter())
            .filter(|f| f.generation == g2)
            .collect();
        assert!(
            f.first().is_some_and(|f| f.method.ends_with(preview)),
            "{:?}",
            f.first().map(|f| &f.method)
        );
        // The same view again renders from the scene's own tables: the preview's full-resolution
        // frame, if it came before them, is within the tolerance of it.
        let preview_final = f.iter().rev().find(|f| f.is_final);
        let g3 = worker.submit(moved);
        let own = frames(&wait_until(&worker, is_final_of(g3)))
            .pop()
            .expect("a frame")
            .clone();
        assert!(own.method.ends_with("tables"), "{}", own.method);
        if let Some(p) = preview_final {
            for (a, b) in (p.image.luminance_cd_m2.iter()).zip(&own.image.luminance_cd_m2) {
                assert!((a - b).abs() <= 0.25 * b.max(1e-9), "preview {a} vs {b}");
            }
        }
    }

    /// Linear-sRGB blue over red, summed over the sky pixels of a colour frame.
    fn blue_over_red(c: &ColourFrame) -> f64 {
        let (mut blue, mut red) = (0.0, 0.0);
        for (b, sky) in c.bands.iter().zip(&c.report.image.in_sky) {
            if *sky {
                let [r, _, bl] = b.linear_srgb();
                red += r;
                blue += bl;
            }
        }
        blue / red
    }

    /// The colour levels of the default scene with every city under `lamp`, on a small frame.
    fn colour_levels(lamp: &str) -> Vec<ColourFrame> {
        let mut worker = spawn();
        let mut r = request(Frame::whole(Camera::AllSky, 32, 32), 1, "fast");
        // A loose tolerance keeps the node skies' table builds short.
        r.scene.render.tolerance = 0.1;
        r.scene.emission.lamp = skyglow_model::spectrum::Lamp::builtin(lamp).expect("built in");
        r.colour = true;
        let g = worker.submit(r);
        let events = wait_until(
            &worker,
            |e| matches!(e, WorkerEvent::Colour(c) if c.report.generation == g && c.report.is_final),
        );
        let progress: Vec<f64> = events
            .iter()
            .filter_map(|e| match e {
                WorkerEvent::ColourProgress { fraction, .. } => Some(*fraction),
                _ => None,
            })
            .collect();
        assert!(
            !progress.is_empty() && progress.iter().all(|f| *f > 0.0 && *f <= 1.0),
            "{progress:?}"
        );
        events
            .into_iter()
            .filter_map(|e| match e {
                WorkerEvent::Colour(c) => Some(*c),
                _ => None,
            })
            .collect()
    }

    #[test]
    fn a_colour_request_renders_a_preview_then_full_resolution_and_led_light_is_bluer_than_sodium()
    {
        let hps = colour_levels("hps");
        let scales: Vec<usize> = hps.iter().map(|c| c.report.scale).collect();
        assert_eq!(
            scales,
            vec![COLOUR_UNKNOWN_PACE_SCALE, 1],
            "a preview first"
        );
        let full = hps.last().expect("the full-resolution level");
        assert_eq!(
            (full.report.image.width, full.report.image.height),
            (32, 32)
        );
        assert_eq!(full.bands.len(), 32 * 32);
        assert_eq!(full.skies, 5, "one lamp group, five wavelength nodes");
        // The image is the bands' photopic luminance.
        for (y, b) in full.report.image.luminance_cd_m2.iter().zip(&full.bands) {
            assert_eq!(*y, b.photopic_cd_m2() as f32);
        }
        let led = colour_levels("led-4000k");
        let (h, l) = (
            blue_over_red(full),
            blue_over_red(led.last().expect("full")),
        );
        eprintln!("blue/red of the sky: hps {h:.3}, led-4000k {l:.3}");
        assert!(h < 0.5, "sodium light is orange, not grey: blue/red {h}");
        assert!(l > 2.0 * h, "a 4000 K LED's sky is bluer: {l} vs {h}");
    }

    #[test]
    fn the_colour_preview_is_as_fine_as_its_budget_allows() {
        assert_eq!(
            colour_preview_scale(640 * 480, 5, None),
            COLOUR_UNKNOWN_PACE_SCALE
        );
        // 1 µs per pixel and sky: 1/2 of 640 x 480 in 5 skies takes 0.38 s.
        assert_eq!(colour_preview_scale(640 * 480, 5, Some(1e-6)), 2);
        // Very slow: the coarsest.
        assert_eq!(colour_preview_scale(640 * 480, 5, Some(1e-2)), 32);
    }

    #[test]
    fn a_lamp_change_keeps_the_prepared_sky_and_its_tables() {
        let mut worker = spawn();
        let frame = Frame::whole(Camera::AllSky, 24, 24);
        worker.submit(request(frame, 1, "fast"));
        wait_until(
            &worker,
            |e| matches!(e, WorkerEvent::Prepared(p) if p.stage == "tables"),
        );
        // The same view again, now from the tables.
        let g1 = worker.submit(request(frame, 1, "fast"));
        let before = wait_until(&worker, is_final_of(g1));
        let image = frames(&before).pop().map(|f| f.image.clone());
        let mut lit = request(frame, 2, "fast");
        lit.scene.cities[0].lamp = skyglow_model::spectrum::Lamp::builtin("led-4000k");
        let g2 = worker.submit(lit);
        let events = wait_until(&worker, is_final_of(g2));
        let prepared: Vec<&PreparedReport> = events
            .iter()
            .filter_map(|e| match e {
                WorkerEvent::Prepared(p) => Some(&**p),
                _ => None,
            })
            .collect();
        assert_eq!(prepared.len(), 1, "{prepared:?}");
        assert_eq!(prepared[0].scene_revision, 2);
        assert!(
            prepared[0].stage.starts_with("tables, kept"),
            "{prepared:?}"
        );
        let after: Vec<&FrameReport> = frames(&events)
            .into_iter()
            .filter(|f| f.generation == g2)
            .collect();
        assert!(
            after
                .iter()
                .all(|f| f.method.ends_with("tables") && f.scene_revision == 2)
        );
        assert_eq!(
            after.last().map(|f| f.image.clone()),
            image,
            "the same luminance"
        );
        // Any other edit prepares the sky again.
        let mut moved = request(frame, 3, "fast");
        moved.scene.atmosphere.k = 2.0;
        let g3 = worker.submit(moved);
        let events = wait_until(&worker, is_final_of(g3));
        assert!(
            events
                .iter()
                .any(|e| matches!(e, WorkerEvent::Prepared(p) if p.stage == "direct"))
        );
    }

    #[test]
    fn probe_pixels_are_in_the_sky_and_include_the_brightest() {
        let mut image = Image {
            width: 8,
            height: 8,
            luminance_cd_m2: (0..64).map(|i| i as f32).collect(),
            in_sky: vec![true; 64],
        };
        image.in_sky[63] = false;
        let picks = probe_pixels(&image);
        assert!(picks.contains(&[6, 7]), "brightest sky pixel: {picks:?}");
        assert!(picks.iter().all(|&[x, y]| image.in_sky[y * 8 + x]));
    }
}
