//! One render, from a scene to an image: a [`RenderJob`] plans what its views need (the
//! planner), prepares the sky under that plan, has a [`RenderBackend`] prepare a renderer for it
//! (the CPU here, a GPU through `skyglow-gpu`), and renders. The command line, the viewer, the
//! bench and the examples all render through it, so that "what is simulated", "does `fast`
//! tabulate" and "where does it run" are each decided in one place.

use crate::plan::{RenderPlan, Views};
use crate::render::camera::{Camera, Frame};
use crate::render::{
    Cancel, CpuRenderer, PreparedRenderer, Progress, RenderError, Rendered, never_cancelled,
    no_progress,
};
use crate::scene::Scene;
use crate::sky::Sky;
use skyglow_model::methods::Method;
use std::sync::Arc;
use std::time::Instant;

/// Where a render runs.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum Device {
    /// The CPU.
    Cpu,
    /// A GPU, by its adapter's label.
    Gpu(String),
}

/// Where a render runs, and why there (for people: print it, it matters for timings).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Placement {
    /// Where.
    pub device: Device,
    /// Why.
    pub reason: String,
}

impl Placement {
    /// The CPU, because of `reason`.
    pub fn cpu(reason: impl Into<String>) -> Placement {
        Placement {
            device: Device::Cpu,
            reason: reason.into(),
        }
    }

    /// `cpu (why)` or `gpu: <adapter> (why)`: what follows `backend: ` in the line that says
    /// where a render ran.
    pub fn describe(&self) -> String {
        format!("{} ({})", self.device_label(), self.reason)
    }

    /// `cpu` or `gpu: <adapter>`.
    pub fn device_label(&self) -> String {
        match &self.device {
            Device::Cpu => "cpu".to_string(),
            Device::Gpu(label) => format!("gpu: {label}"),
        }
    }

    /// `the CPU` or `the GPU (<adapter>)`.
    pub fn device_name(&self) -> String {
        match &self.device {
            Device::Cpu => "the CPU".to_string(),
            Device::Gpu(label) => format!("the GPU ({label})"),
        }
    }
}

/// A renderer prepared for one sky and method, and where it runs.
pub struct Prepared {
    /// The renderer: any number of frames of the sky.
    pub renderer: Box<dyn PreparedRenderer>,
    /// Where it renders, and why.
    pub placement: Placement,
}

/// What prepares a sky for rendering: the CPU ([`Cpu`]), or a GPU with a policy for when to use
/// it (`skyglow_gpu::Backend`).
pub trait RenderBackend: Sync {
    /// A renderer of `sky` with `method` for frames like `frame`.
    fn prepare(
        &self,
        sky: &Arc<Sky>,
        method: &Method,
        frame: &Frame,
    ) -> Result<Prepared, RenderError>;

    /// Where a prepared render failed with `error`, the renderer to fall back to, if this
    /// backend has one (`auto` falls back from a GPU to the CPU).
    fn recover(
        &self,
        _error: &RenderError,
        _sky: &Arc<Sky>,
        _method: &Method,
        _frame: &Frame,
    ) -> Option<Prepared> {
        None
    }
}

/// The CPU: every method, on rayon's global pool; the fast method tabulates where
/// [`crate::render::tabulates`] says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Cpu {
    /// Why the CPU (for the placement line).
    pub reason: String,
}

impl Cpu {
    /// The CPU, because of `reason`.
    pub fn because(reason: impl Into<String>) -> Cpu {
        Cpu {
            reason: reason.into(),
        }
    }
}

impl RenderBackend for Cpu {
    fn prepare(
        &self,
        sky: &Arc<Sky>,
        method: &Method,
        frame: &Frame,
    ) -> Result<Prepared, RenderError> {
        Ok(Prepared {
            renderer: Box::new(CpuRenderer::for_frame(sky.clone(), method, frame)),
            placement: Placement::cpu(self.reason.clone()),
        })
    }
}

/// A render to make: the scene, the method, the camera and the image's size, and the views the
/// plan is made for (by default, the directions the camera's image sees).
#[derive(Debug, Clone)]
pub struct RenderJob {
    /// The scene.
    pub scene: Scene,
    /// The method.
    pub method: Method,
    /// The whole image: camera and size.
    pub frame: Frame,
    /// The directions the plan is made for.
    pub views: Views,
}

/// A render's image and what made it.
pub struct JobRender {
    /// The image; its evaluations include preparing (building the fast method's tables).
    pub rendered: Rendered,
    /// The sky it rendered (with its plan).
    pub sky: Arc<Sky>,
    /// Where it ran, and why.
    pub placement: Placement,
    /// Where the time went.
    pub times: PhaseTimes,
}

/// Where a render's time went, seconds, phase by phase (wall time; a phase that did not run
/// took 0).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PhaseTimes {
    /// Planning: the planner's probes of the cities, the probe kernels of its groups of towns
    /// included.
    pub plan_s: f64,
    /// Preparing the sky under the plan: each city's geometry, emission and optics.
    pub prepare_s: f64,
    /// Preparing the renderer: the fast method's tables and town fields (their kernels
    /// included), and on a GPU its pipelines and buffers.
    pub tables_s: f64,
    /// Rendering the pixels.
    pub pixels_s: f64,
}

impl RenderJob {
    /// A render of `scene` with `method` through `camera` at `width` × `height`, planned for the
    /// directions that image sees.
    pub fn new(scene: Scene, method: Method, camera: Camera, width: usize, height: usize) -> Self {
        RenderJob {
            views: Views::of_camera(&camera, width, height),
            frame: Frame::whole(camera, width, height),
            scene,
            method,
        }
    }

    /// What the render simulates ([`RenderPlan::for_method`] over the job's views).
    pub fn plan(&self) -> RenderPlan {
        RenderPlan::for_method(&self.scene, &self.views, &self.method)
    }

    /// The scene prepared under the job's plan.
    pub fn sky(&self) -> Arc<Sky> {
        Arc::new(Sky::prepare(&self.scene, &self.plan()))
    }

    /// Plan, prepare and render the whole image on `backend`, `progress` called with (rows done,
    /// rows), stopping once `cancel` says so.
    pub fn render(
        &self,
        backend: &dyn RenderBackend,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<JobRender, RenderError> {
        self.render_with_plan_progress(backend, &no_progress, progress, cancel)
    }

    /// [`RenderJob::render`], `plan_progress` called as the plan probes the cities (see
    /// [`RenderPlan::for_method_with_progress`]).
    pub fn render_with_plan_progress(
        &self,
        backend: &dyn RenderBackend,
        plan_progress: Progress,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<JobRender, RenderError> {
        let start = Instant::now();
        let plan = RenderPlan::for_method_with_progress(
            &self.scene,
            &self.views,
            &self.method,
            plan_progress,
        );
        let planned = Instant::now();
        let sky = Arc::new(Sky::prepare(&self.scene, &plan));
        let plan_s = (planned - start).as_secs_f64();
        let prepare_s = planned.elapsed().as_secs_f64();
        let (rendered, placement, times) =
            render_sky_timed(backend, &sky, &self.method, &self.frame, progress, cancel)?;
        Ok(JobRender {
            rendered,
            sky,
            placement,
            times: PhaseTimes {
                plan_s,
                prepare_s,
                ..times
            },
        })
    }

    /// [`RenderJob::render`] on the CPU, to the end, with no progress: what the examples and the
    /// tests call.
    pub fn render_on_cpu(&self) -> JobRender {
        match self.render(
            &Cpu::because("rendered on the CPU"),
            &no_progress,
            &never_cancelled,
        ) {
            Ok(done) => done,
            Err(e) => unreachable!("a CPU render that is never cancelled ends: {e}"),
        }
    }
}

/// `frame` of a prepared `sky` with `method` on `backend` (falling back as the backend says
/// where the render fails): the image, its evaluations with the preparation's, and where it ran.
/// [`RenderJob::render`] after planning; a colour render for each of its node skies.
pub fn render_sky(
    backend: &dyn RenderBackend,
    sky: &Arc<Sky>,
    method: &Method,
    frame: &Frame,
    progress: Progress,
    cancel: Cancel,
) -> Result<(Rendered, Placement), RenderError> {
    let (rendered, placement, _) = render_sky_timed(backend, sky, method, frame, progress, cancel)?;
    Ok((rendered, placement))
}

/// [`render_sky`] and the seconds it spent preparing the renderer (the fast method's tables) and
/// rendering the pixels (a fallback's in each, with the failed render's pixels), as the times'
/// `tables_s` and `pixels_s`.
fn render_sky_timed(
    backend: &dyn RenderBackend,
    sky: &Arc<Sky>,
    method: &Method,
    frame: &Frame,
    progress: Progress,
    cancel: Cancel,
) -> Result<(Rendered, Placement, PhaseTimes), RenderError> {
    let start = Instant::now();
    let prepared = backend.prepare(sky, method, frame)?;
    let mut tables_s = start.elapsed().as_secs_f64();
    let start = Instant::now();
    match render_prepared(&prepared, frame, progress, cancel) {
        Ok(rendered) => {
            let pixels_s = start.elapsed().as_secs_f64();
            let times = PhaseTimes {
                tables_s,
                pixels_s,
                ..PhaseTimes::default()
            };
            Ok((rendered, prepared.placement, times))
        }
        Err(e @ RenderError::Failed(_)) => {
            let failed_s = start.elapsed().as_secs_f64();
            let start = Instant::now();
            let Some(fallback) = backend.recover(&e, sky, method, frame) else {
                return Err(e);
            };
            tables_s += start.elapsed().as_secs_f64();
            let start = Instant::now();
            let rendered = render_prepared(&fallback, frame, progress, cancel)?;
            let times = PhaseTimes {
                tables_s,
                pixels_s: failed_s + start.elapsed().as_secs_f64(),
                ..PhaseTimes::default()
            };
            Ok((rendered, fallback.placement, times))
        }
        Err(e) => Err(e),
    }
}

/// `frame` from `prepared`, its evaluations with the preparation's.
fn render_prepared(
    prepared: &Prepared,
    frame: &Frame,
    progress: Progress,
    cancel: Cancel,
) -> Result<Rendered, RenderError> {
    let mut rendered = prepared.renderer.render(frame, progress, cancel)?;
    rendered.evaluations += prepared.renderer.setup_evaluations();
    Ok(rendered)
}
