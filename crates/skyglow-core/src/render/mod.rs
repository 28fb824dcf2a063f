//! Rendering: a sky prepared once for a method ([`PreparedRenderer`]: the CPU's [`CpuRenderer`]
//! here, skyglow-gpu's renderer there), then any number of [`Frame`]s of it, each with progress
//! reported and stoppable between rows, into an image of luminance in cd/m². Every front end
//! (the command line, its bench, the viewer, the tests) renders through it.

pub mod camera;
pub mod compare;
pub mod output;

use crate::fast::edit::EditedSky;
use crate::fast::sky::FastSky;
use crate::render::camera::Frame;
use crate::scene::Scene;
use crate::sky::{Direction, Sky};
use rayon::prelude::*;
use skyglow_model::methods::Method;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};

/// Below this many sky pixels the fast method evaluates each pixel directly instead of tabulating.
pub const TABLE_BREAK_EVEN_PIXELS: usize = 3000;

/// An image of artificial sky luminance.
#[derive(Debug, Clone, PartialEq)]
pub struct Image {
    /// Width in pixels.
    pub width: usize,
    /// Height in pixels.
    pub height: usize,
    /// Luminance in cd/m², row-major from the top-left; 0 below the horizon.
    pub luminance_cd_m2: Vec<f32>,
    /// Whether each pixel looks at the sky (false below the horizon or outside the all-sky disk).
    pub in_sky: Vec<bool>,
}

impl Image {
    /// The luminance at (x, y).
    pub fn get(&self, x: usize, y: usize) -> f32 {
        self.luminance_cd_m2[y * self.width + x]
    }
}

/// What a render produced.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// The image.
    pub image: Image,
    /// Integrand evaluations used: by [`PreparedRenderer::render`] those of the frame alone (the
    /// set-up is [`PreparedRenderer::setup_evaluations`]); by [`render_frame`] and a render job's
    /// table building included.
    pub evaluations: u64,
}

/// How a render reports progress: called with (rows done, rows in all), from any thread.
pub type Progress<'a> = &'a (dyn Fn(usize, usize) + Sync);

/// Asked between rows (the GPU: between tiles) whether to stop: `true` ends the render with
/// [`RenderError::Cancelled`].
pub type Cancel<'a> = &'a (dyn Fn() -> bool + Sync);

/// A progress callback that does nothing.
pub fn no_progress(_done: usize, _total: usize) {}

/// A cancel check that never stops the render.
pub fn never_cancelled() -> bool {
    false
}

/// Why a render gave no image.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RenderError {
    /// The cancel check said to stop.
    #[error("the render was cancelled")]
    Cancelled,
    /// The renderer failed (a GPU error, in its words).
    #[error("{0}")]
    Failed(String),
}

/// A sky prepared for one method, ready to render any frame of it: the one render API of every
/// front end, on the CPU (directly or from the fast method's tables) or on a GPU.
pub trait PreparedRenderer: Send + Sync {
    /// How it renders, in a word: `direct`, `tables`, `gpu`.
    fn describe(&self) -> String;

    /// Integrand evaluations spent preparing (building tables), counted once.
    fn setup_evaluations(&self) -> u64 {
        0
    }

    /// The preparation's own estimate of its relative error, if it has one (the tables check
    /// themselves against the direct rule).
    fn estimated_error(&self) -> Option<f64> {
        None
    }

    /// This renderer, prepared for `base_scene`, turned at once into one for `scene` where that
    /// differs in a few cities only: an approximate preview while `scene`'s own preparation is
    /// made ([`EditedSky`]: the CPU's tables can). None where it cannot.
    fn edited(&self, _base_scene: &Scene, _scene: &Scene) -> Option<Box<dyn PreparedRenderer>> {
        None
    }

    /// Render `frame`, calling `progress` as rows complete and stopping with
    /// [`RenderError::Cancelled`] once `cancel` says so.
    fn render(
        &self,
        frame: &Frame,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Rendered, RenderError>;
}

/// Whether the fast method tabulates `sky` for an image of `sky_pixels` sky pixels (see
/// [`Evaluator::for_pixels`]).
pub fn tabulates(sky: &Sky, sky_pixels: usize) -> bool {
    let simulated = sky.simulated.iter().filter(|&&on| on).count();
    sky_pixels >= TABLE_BREAK_EVEN_PIXELS || simulated >= crate::fast::field::AGGREGATE_MIN_CITIES
}

/// Per-pixel evaluation for a method: direct (per-direction methods) or from tables (`fast`).
pub enum Evaluator {
    /// Each direction integrated on its own.
    Direct(Arc<Sky>, Method),
    /// Each city's sky tabulated once and interpolated.
    Tables(Arc<FastSky>),
    /// Tables built for a scene that has since changed in a few cities, corrected for them.
    Edited(Box<EditedSky>),
}

impl Evaluator {
    /// The evaluator of `method` (the fast method builds its tables).
    pub fn new(sky: Arc<Sky>, method: &Method) -> Self {
        match method {
            Method::Fast(params) => Evaluator::Tables(Arc::new(FastSky::build(&sky, params))),
            _ => Evaluator::Direct(sky, method.clone()),
        }
    }

    /// The evaluator of `method` for an image of `sky_pixels` sky pixels: the fast method tabulates
    /// only when the image has more pixels than a table has nodes (a few thousand); for fewer, its
    /// direct rule per pixel is cheaper, and as accurate. Scenes of many towns always tabulate:
    /// their field's kernel costs less than a few hundred pixels of every town evaluated directly.
    pub fn for_pixels(sky: Arc<Sky>, method: &Method, sky_pixels: usize) -> Self {
        match method {
            Method::Fast(_) if !tabulates(&sky, sky_pixels) => {
                Evaluator::Direct(sky, method.clone())
            }
            _ => Evaluator::new(sky, method),
        }
    }

    /// Integrand evaluations spent before the first pixel (building tables).
    pub fn setup_evaluations(&self) -> u64 {
        match self {
            Evaluator::Direct(..) => 0,
            Evaluator::Tables(t) => t.build_evaluations(),
            Evaluator::Edited(e) => e.build_evaluations(),
        }
    }

    /// Luminance (cd/m²) in `dir`, and the integrand evaluations it took.
    pub fn luminance(&self, dir: Direction) -> (f64, u64) {
        match self {
            Evaluator::Direct(sky, method) => {
                let e = sky.eval(dir, method);
                (e.luminance_cd_m2, e.evaluations)
            }
            Evaluator::Tables(t) => t.luminance(dir),
            Evaluator::Edited(e) => e.luminance(dir),
        }
    }
}

/// The CPU's [`PreparedRenderer`]: an [`Evaluator`] over every pixel, rows in parallel on rayon's
/// global pool or on a pool of its own.
pub struct CpuRenderer {
    /// How each pixel is evaluated.
    pub evaluator: Evaluator,
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl CpuRenderer {
    /// A renderer evaluating each pixel with `evaluator`.
    pub fn new(evaluator: Evaluator) -> Self {
        CpuRenderer {
            evaluator,
            pool: None,
        }
    }

    /// The renderer of `method` for frames like `frame` ([`Evaluator::for_pixels`] with its sky
    /// pixels: `fast` tabulates only for large frames).
    pub(crate) fn for_frame(sky: Arc<Sky>, method: &Method, frame: &Frame) -> Self {
        let sky_pixels = frame.sky_pixels();
        CpuRenderer::new(Evaluator::for_pixels(sky, method, sky_pixels))
    }

    /// The same renderer, rendering on `pool` (`None`: rayon's global pool).
    pub fn with_pool(self, pool: Option<Arc<rayon::ThreadPool>>) -> Self {
        CpuRenderer { pool, ..self }
    }
}

impl PreparedRenderer for CpuRenderer {
    fn describe(&self) -> String {
        match &self.evaluator {
            Evaluator::Direct(..) => "direct".to_string(),
            Evaluator::Tables(_) => "tables".to_string(),
            Evaluator::Edited(e) => {
                let (out, put_in) = e.edited_cities();
                format!("tables, {out} cities out and {put_in} in (a preview)")
            }
        }
    }

    fn setup_evaluations(&self) -> u64 {
        self.evaluator.setup_evaluations()
    }

    fn estimated_error(&self) -> Option<f64> {
        match &self.evaluator {
            Evaluator::Direct(..) => None,
            Evaluator::Tables(t) => Some(t.estimated_error()),
            Evaluator::Edited(e) => Some(e.estimated_error()),
        }
    }

    /// The tables with the edit from `base_scene` (theirs) to `scene`, if it is a few cities.
    fn edited(&self, base_scene: &Scene, scene: &Scene) -> Option<Box<dyn PreparedRenderer>> {
        let Evaluator::Tables(tables) = &self.evaluator else {
            return None;
        };
        let edited = EditedSky::new(tables.clone(), base_scene, scene)?;
        Some(Box::new(
            CpuRenderer::new(Evaluator::Edited(Box::new(edited))).with_pool(self.pool.clone()),
        ))
    }

    fn render(
        &self,
        frame: &Frame,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Rendered, RenderError> {
        let work = || render_rows(frame, progress, cancel, |dir| self.evaluator.luminance(dir));
        match &self.pool {
            Some(pool) => pool.install(work),
            None => work(),
        }
        .ok_or(RenderError::Cancelled)
    }
}

/// The CPU's render loop: every sky pixel of `frame` through `luminance` (cd/m² and integrand
/// evaluations per direction), rows in parallel, `progress` after each row; `None` once `cancel`
/// said to stop (checked before each row, so that a stale frame costs a row per thread).
pub fn render_rows(
    frame: &Frame,
    progress: Progress,
    cancel: Cancel,
    luminance: impl Fn(Direction) -> (f64, u64) + Sync,
) -> Option<Rendered> {
    let lanes = render_rows_lanes(frame, 1, progress, cancel, |dir, out| {
        let (value, n) = luminance(dir);
        out[0] = value;
        n
    })?;
    Some(Rendered {
        image: Image {
            width: frame.width,
            height: frame.height,
            luminance_cd_m2: lanes.values,
            in_sky: lanes.in_sky,
        },
        evaluations: lanes.evaluations,
    })
}

/// Several images of one frame rendered together (a colour render's wavelength nodes).
#[derive(Debug, Clone, PartialEq)]
pub struct LaneImages {
    /// Luminance in cd/m², pixel-major (row-major from the top-left), each pixel's lanes
    /// together; 0 off the sky.
    pub values: Vec<f32>,
    /// Whether each pixel looks at the sky.
    pub in_sky: Vec<bool>,
    /// Integrand evaluations.
    pub evaluations: u64,
}

/// [`render_rows`] of `lanes` images at once: `luminance(dir, out)` fills each one's cd/m² and
/// returns the integrand evaluations.
pub(crate) fn render_rows_lanes(
    frame: &Frame,
    lanes: usize,
    progress: Progress,
    cancel: Cancel,
    luminance: impl Fn(Direction, &mut [f64]) -> u64 + Sync,
) -> Option<LaneImages> {
    let width = frame.width.max(1);
    let mut values = vec![0f32; frame.pixels() * lanes];
    let mut in_sky = vec![false; frame.pixels()];
    let evaluations = AtomicU64::new(0);
    let rows_done = AtomicUsize::new(0);
    let stopped = AtomicBool::new(false);
    values
        .par_chunks_mut(width * lanes)
        .zip(in_sky.par_chunks_mut(width))
        .enumerate()
        .for_each(|(y, (row, sky_row))| {
            if stopped.load(Ordering::Relaxed) || cancel() {
                stopped.store(true, Ordering::Relaxed);
                return;
            }
            let mut count = 0;
            let mut pixel = vec![0.0; lanes];
            for x in 0..frame.width {
                if let Some(dir) = frame.direction(x, y) {
                    count += luminance(dir, &mut pixel);
                    for (v, p) in row[x * lanes..(x + 1) * lanes].iter_mut().zip(&pixel) {
                        *v = *p as f32;
                    }
                    sky_row[x] = true;
                }
            }
            evaluations.fetch_add(count, Ordering::Relaxed);
            let done = rows_done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(done, frame.height);
        });
    if stopped.into_inner() {
        return None;
    }
    Some(LaneImages {
        values,
        in_sky,
        evaluations: evaluations.into_inner(),
    })
}

/// Render `frame` of `sky` with `method` on the CPU, to the end ([`CpuRenderer::for_frame`]; the
/// evaluations include building the fast method's tables).
pub fn render_frame(sky: Arc<Sky>, method: &Method, frame: &Frame, progress: Progress) -> Rendered {
    let renderer = CpuRenderer::for_frame(sky, method, frame);
    let mut rendered = match renderer.render(frame, progress, &never_cancelled) {
        Ok(rendered) => rendered,
        Err(e) => unreachable!("a CPU render that is never cancelled ends: {e}"),
    };
    rendered.evaluations += renderer.setup_evaluations();
    rendered
}
