//! Render backends: what prepares a sky as one of the core's `PreparedRenderer`s, which the
//! worker renders frames of. The CPU, in two stages: right away, every pixel integrated on its own
//! (the core's `CpuRenderer`, rows in parallel on rayon); then, once a background thread has built
//! them, the fast method's tables (microseconds per pixel). The GPU
//! renderer of `skyglow-gpu` plugs in as another [`Backend`] on eframe's wgpu device, where
//! skyglow-gpu's backend policy picks it (see [`select_backend`]).

use skyglow_core::fast::sky::FastSky;
use skyglow_core::render::{CpuRenderer, Evaluator, PreparedRenderer};
use skyglow_core::{Method, Sky};
use skyglow_gpu::Decision;
use std::sync::Arc;

/// A slow preparation, run on its own thread: what it returns renders faster than the quick one.
pub type Preparation = Box<dyn FnOnce() -> Result<Box<dyn PreparedRenderer>, String> + Send>;

/// A renderer. It lives on the render worker thread, so it must be `Send`.
pub trait Backend: Send {
    /// A short name for the window ("cpu (2 threads)", "gpu: llvmpipe", ...).
    fn name(&self) -> String;

    /// Prepare `sky` for `method` quickly (well under a second): the worker renders with it at
    /// once, and again for every camera change, until the scene or the method changes.
    fn prepare(
        &mut self,
        sky: &Arc<Sky>,
        method: &Method,
    ) -> Result<Box<dyn PreparedRenderer>, String>;

    /// A slower preparation that renders faster per pixel, if the backend has one (the CPU's fast
    /// tables); the worker runs it in the background and switches to it when it is ready.
    fn slow_preparation(&self, sky: &Arc<Sky>, method: &Method) -> Option<Preparation>;

    /// Where the backend renders on the CPU, its thread pool (None: rayon's global pool): the
    /// worker renders full-resolution colour with core's `colour::render_bands_cpu`, the
    /// wavelength nodes together. None for a GPU, which renders the node skies one by one.
    fn cpu_pool(&self) -> Option<Option<Arc<rayon::ThreadPool>>> {
        None
    }
}

/// The CPU backend: rayon's global pool, or a pool of its own.
#[derive(Debug, Clone, Default)]
pub struct CpuBackend {
    pool: Option<Arc<rayon::ThreadPool>>,
}

impl CpuBackend {
    /// A backend rendering (and building tables) on `threads` threads of its own, so that the
    /// cores left over keep the window (and a software GPU drawing it) responsive.
    pub fn with_threads(threads: usize) -> Result<Self, String> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads.max(1))
            .thread_name(|i| format!("skyglow-cpu-{i}"))
            .build()
            .map_err(|e| e.to_string())?;
        Ok(CpuBackend {
            pool: Some(Arc::new(pool)),
        })
    }

    /// Threads it renders on.
    pub fn threads(&self) -> usize {
        self.pool
            .as_ref()
            .map_or_else(rayon::current_num_threads, |p| p.current_num_threads())
    }
}

/// Run `work` in `pool` (rayon's global pool when `None`).
pub(crate) fn run_in<R: Send>(
    pool: &Option<Arc<rayon::ThreadPool>>,
    work: impl FnOnce() -> R + Send,
) -> R {
    match pool {
        Some(p) => p.install(work),
        None => work(),
    }
}

impl Backend for CpuBackend {
    fn name(&self) -> String {
        format!("cpu ({} threads)", self.threads())
    }

    /// Every pixel integrated on its own with the method (for `fast`: its direct sinh rule, the
    /// rule its tables are checked against).
    fn prepare(
        &mut self,
        sky: &Arc<Sky>,
        method: &Method,
    ) -> Result<Box<dyn PreparedRenderer>, String> {
        let direct = Evaluator::Direct(sky.clone(), method.clone());
        Ok(Box::new(
            CpuRenderer::new(direct).with_pool(self.pool.clone()),
        ))
    }

    fn slow_preparation(&self, sky: &Arc<Sky>, method: &Method) -> Option<Preparation> {
        let Method::Fast(params) = method else {
            return None;
        };
        let (sky, params, pool) = (sky.clone(), *params, self.pool.clone());
        Some(Box::new(move || {
            // The tables are built in parallel: in the backend's pool, beside its renders.
            let tables = run_in(&pool, || FastSky::build(&sky, &params));
            let renderer = CpuRenderer::new(Evaluator::Tables(Arc::new(tables))).with_pool(pool);
            Ok(Box::new(renderer) as Box<dyn PreparedRenderer>)
        }))
    }

    fn cpu_pool(&self) -> Option<Option<Arc<rayon::ThreadPool>>> {
        Some(self.pool.clone())
    }
}

/// The backend for `choice` (`--backend`, skyglow-gpu's policy: `auto` takes a hardware GPU
/// only, nothing computes on OpenGL), given eframe's wgpu render state (`None` under the glow
/// renderer), and the one line that says what it chose and why (`backend: cpu (...)`), for the
/// window and stderr.
///
/// This is where the GPU renderer plugs in. Built with `--features gpu`, it runs
/// `skyglow_gpu::GpuRenderer` on eframe's own device and queue, shared with egui
/// ([`gpu::GpuBackend`]), where the policy picks the GPU; otherwise the CPU renders.
pub fn select_backend(
    choice: skyglow_gpu::Backend,
    wgpu: Option<&eframe::egui_wgpu::RenderState>,
    cpu: CpuBackend,
) -> (Box<dyn Backend>, String) {
    let decision = match (choice, wgpu) {
        (skyglow_gpu::Backend::Cpu, _) => Ok(Decision::asked_for_cpu()),
        (_, None) => Ok(Decision::cpu(
            "the window runs on glow: there is no wgpu device to compute on",
        )),
        (_, Some(state)) => return gpu_backend(choice, state, cpu),
    };
    (Box::new(cpu), said(choice, decision))
}

/// The line for the window: the decision, or why `--backend gpu` renders on the CPU after all
/// (the viewer carries on rather than exit).
fn said(choice: skyglow_gpu::Backend, decision: Result<Decision, skyglow_gpu::GpuError>) -> String {
    match decision {
        Ok(d) => format!("backend: {}", d.describe()),
        Err(e) => format!("backend: cpu (--backend {} refused: {e})", choice.name()),
    }
}

#[cfg(not(feature = "gpu"))]
fn gpu_backend(
    choice: skyglow_gpu::Backend,
    state: &eframe::egui_wgpu::RenderState,
    cpu: CpuBackend,
) -> (Box<dyn Backend>, String) {
    let reason = format!(
        "this build has no GPU renderer (build with `--features gpu`; the window's device: {})",
        state.adapter.get_info().name
    );
    (Box::new(cpu), said(choice, Ok(Decision::cpu(reason))))
}

#[cfg(feature = "gpu")]
fn gpu_backend(
    choice: skyglow_gpu::Backend,
    state: &eframe::egui_wgpu::RenderState,
    cpu: CpuBackend,
) -> (Box<dyn Backend>, String) {
    // from_parts refuses an OpenGL device: egui may draw on GL, skyglow does not compute on it.
    let ctx = skyglow_gpu::GpuContext::from_parts(
        state.adapter.clone(),
        state.device.clone(),
        state.queue.clone(),
    );
    let decision = choice.decide(ctx.as_ref().map(|c| c.summary()));
    let (
        Ok(ctx),
        Ok(
            d @ Decision {
                backend: skyglow_gpu::UsedBackend::Gpu(_),
                ..
            },
        ),
    ) = (ctx, &decision)
    else {
        return (Box::new(cpu), said(choice, decision));
    };
    match gpu::GpuBackend::on(&ctx, cpu.clone()) {
        Ok(backend) => (Box::new(backend), said(choice, Ok(d.clone()))),
        Err(e) => {
            let reason = format!("the GPU renderer failed on {}: {e}", ctx.summary().label());
            (Box::new(cpu), said(choice, Ok(Decision::cpu(reason))))
        }
    }
}

/// The GPU backend: `skyglow_gpu::GpuRenderer` on eframe's device.
#[cfg(feature = "gpu")]
pub mod gpu {
    use super::{Backend, CpuBackend, Preparation};
    use skyglow_core::fast::sky::FastSky;
    use skyglow_core::render::PreparedRenderer;
    use skyglow_core::{Method, Sky};
    use skyglow_gpu::{GpuContext, GpuPrepared, GpuRenderer};
    use std::sync::{Arc, Mutex};

    /// The renderer, shared by the backend and the skies it prepared.
    pub struct GpuBackend {
        renderer: Arc<Mutex<GpuRenderer>>,
        label: String,
        /// For the methods the GPU lacks (the reference).
        cpu: CpuBackend,
    }

    impl GpuBackend {
        /// The GPU renderer on `ctx` (eframe's adapter, device and queue).
        pub fn on(ctx: &GpuContext, cpu: CpuBackend) -> Result<Self, String> {
            let label = ctx.summary().label();
            let renderer = GpuRenderer::new(ctx).map_err(|e| e.to_string())?;
            Ok(GpuBackend {
                renderer: Arc::new(Mutex::new(renderer)),
                label,
                cpu,
            })
        }
    }

    impl Backend for GpuBackend {
        fn name(&self) -> String {
            format!("gpu: {}", self.label)
        }

        fn prepare(
            &mut self,
            sky: &Arc<Sky>,
            method: &Method,
        ) -> Result<Box<dyn PreparedRenderer>, String> {
            match GpuPrepared::new(&self.renderer, sky.clone(), method) {
                Ok(prepared) => Ok(Box::new(prepared)),
                // A method the GPU lacks (the reference) renders on the CPU.
                Err(_) => self.cpu.prepare(sky, method),
            }
        }

        fn slow_preparation(&self, sky: &Arc<Sky>, method: &Method) -> Option<Preparation> {
            let Method::Fast(params) = method else {
                return None;
            };
            let (sky, params) = (sky.clone(), *params);
            let (renderer, pool) = (self.renderer.clone(), self.cpu.pool.clone());
            Some(Box::new(move || {
                // The tables are built on the CPU (the one definition), then looked up on the GPU.
                let tables = super::run_in(&pool, || FastSky::build(&sky, &params));
                let prepared = GpuPrepared::with_tables(&renderer, sky, Arc::new(tables))
                    .map_err(|e| e.to_string())?;
                Ok(Box::new(prepared) as Box<dyn PreparedRenderer>)
            }))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use skyglow_core::{Camera, Frame, Scene};
    use skyglow_model::methods::FastParams;

    fn sky() -> Arc<Sky> {
        Arc::new(Sky::prepare(
            &Scene::default(),
            &skyglow_core::RenderPlan::for_scene(&Scene::default()),
        ))
    }

    #[test]
    fn without_a_wgpu_device_every_choice_renders_on_the_cpu_and_says_why() {
        for (choice, why) in [
            (skyglow_gpu::Backend::Cpu, "asked for with --backend cpu"),
            (skyglow_gpu::Backend::Auto, "the window runs on glow"),
            (skyglow_gpu::Backend::Gpu, "the window runs on glow"),
        ] {
            let (backend, said) = select_backend(choice, None, CpuBackend::default());
            assert!(backend.name().starts_with("cpu"), "{}", backend.name());
            assert!(
                said.starts_with("backend: cpu (") && said.contains(why),
                "{said}"
            );
        }
    }

    #[test]
    fn direct_rendering_matches_the_core_renderer_for_a_per_pixel_method() {
        let sky = sky();
        let method = Method::from_name("uniform").expect("a method");
        let camera = Camera::AllSky;
        let expected = skyglow_core::render::render_frame(
            sky.clone(),
            &method,
            &skyglow_core::Frame::whole(camera, 24, 20),
            &skyglow_core::render::no_progress,
        );
        let prepared = CpuBackend::default()
            .prepare(&sky, &method)
            .expect("prepared");
        let got = prepared
            .render(
                &Frame::whole(camera, 24, 20),
                &skyglow_core::render::no_progress,
                &|| false,
            )
            .expect("rendered");
        assert_eq!(got.image, expected.image);
    }

    #[test]
    fn the_tables_match_the_core_renderer_and_the_direct_rule_to_the_tolerance() {
        let sky = sky();
        // A loose tolerance keeps the table build short.
        let method = Method::Fast(FastParams { tolerance: 0.1 });
        let camera = Camera::AllSky;
        let frame = Frame::whole(camera, 20, 20);
        let expected = skyglow_core::render::render_frame(
            sky.clone(),
            &method,
            &skyglow_core::Frame::whole(camera, 20, 20),
            &skyglow_core::render::no_progress,
        );
        let build = CpuBackend::default()
            .slow_preparation(&sky, &method)
            .expect("the fast method has tables");
        let tables = build().expect("built");
        assert_eq!(tables.describe(), "tables");
        assert!(tables.estimated_error().is_some_and(|e| e.is_finite()));
        let got = tables
            .render(&frame, &skyglow_core::render::no_progress, &|| false)
            .expect("rendered");
        // The same method as the core's render (table builds need not be bit-identical).
        assert_eq!(got.image.in_sky, expected.image.in_sky);
        let pairs = got
            .image
            .luminance_cd_m2
            .iter()
            .zip(&expected.image.luminance_cd_m2);
        for (a, b) in pairs {
            assert!(
                (a - b).abs() <= 0.02 * b.abs().max(1e-12),
                "{a} vs the core's {b}"
            );
        }
        let direct = CpuBackend::default()
            .prepare(&sky, &method)
            .expect("prepared");
        let d = direct
            .render(&frame, &skyglow_core::render::no_progress, &|| false)
            .expect("rendered");
        for (a, b) in d
            .image
            .luminance_cd_m2
            .iter()
            .zip(&got.image.luminance_cd_m2)
        {
            assert!((a - b).abs() <= 0.15 * a.abs().max(1e-12), "{a} vs {b}");
        }
    }

    #[cfg(feature = "gpu")]
    #[test]
    fn the_gpu_backend_switches_fast_to_its_tables_on_the_gpu() {
        let ctx = match skyglow_gpu::GpuContext::global() {
            Ok(ctx) => ctx,
            Err(e) => {
                let required = std::env::var("SKYGLOW_REQUIRE_GPU").as_deref() == Ok("1");
                assert!(!required, "SKYGLOW_REQUIRE_GPU=1 but no GPU: {e}");
                eprintln!("SKIPPED: no usable GPU adapter: {e}");
                return;
            }
        };
        let sky = sky();
        let method = Method::Fast(FastParams { tolerance: 0.1 });
        let frame = Frame::whole(Camera::AllSky, 20, 20);
        let backend = gpu::GpuBackend::on(ctx, CpuBackend::default()).expect("a GPU backend");
        let build = backend
            .slow_preparation(&sky, &method)
            .expect("the fast method has tables on the GPU too");
        let tables = build().expect("built and uploaded");
        assert_eq!(tables.describe(), "gpu tables");
        assert!(tables.estimated_error().is_some_and(|e| e.is_finite()));
        let got = tables
            .render(&frame, &skyglow_core::render::no_progress, &|| false)
            .expect("rendered");
        let cpu = CpuBackend::default()
            .slow_preparation(&sky, &method)
            .expect("tables")()
        .expect("built")
        .render(&frame, &skyglow_core::render::no_progress, &|| false)
        .expect("rendered");
        // The same algorithm from two builds of the tables (not bit-identical), in f32 and f64.
        assert_eq!(got.image.in_sky, cpu.image.in_sky);
        for (a, b) in got
            .image
            .luminance_cd_m2
            .iter()
            .zip(&cpu.image.luminance_cd_m2)
        {
            assert!(
                (a - b).abs() <= 0.02 * b.abs().max(1e-12),
                "{a} vs the CPU's {b}"
            );
        }
    }

    #[test]
    fn a_cancelled_render_returns_nothing_and_only_fast_has_a_slow_stage() {
        let sky = sky();
        let method = Method::from_name("fast").expect("a method");
        let prepared = CpuBackend::default()
            .prepare(&sky, &method)
            .expect("prepared");
        let frame = Frame::whole(Camera::AllSky, 16, 16);
        assert_eq!(
            prepared.render(&frame, &skyglow_core::render::no_progress, &|| true),
            Err(skyglow_core::RenderError::Cancelled)
        );
        let paper = Method::from_name("paper").expect("a method");
        assert!(
            CpuBackend::default()
                .slow_preparation(&sky, &paper)
                .is_none()
        );
    }
}
