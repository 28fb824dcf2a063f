//! `--backend cpu|gpu|auto`: the one backend policy of the command line, its bench and the
//! viewer, as the core's `RenderBackend` that a `RenderJob` renders on.
//!
//! * `cpu`: the core's renderer.
//! * `gpu`: the GPU adapter, whatever it is (a software one like lavapipe too: slow, but its
//!   images pass the parity tests); an error when there is none. OpenGL is never used
//!   ([`GpuError::GlComputeNotTrusted`]).
//! * `auto`: the GPU only on a hardware adapter (not [`wgpu::DeviceType::Cpu`]) on a backend whose
//!   parity tests pass (Vulkan, Metal, DX12: the context refuses GL); otherwise the CPU, whose fast
//!   path beats a software GPU on the same cores by far. And only for work that has a GPU path
//!   ([`Backend::decide_for`]): the reference has none and stays on the CPU. `fast` goes to the
//!   GPU at every size: its tables and fields (built on the CPU, as for a CPU render) are looked
//!   up there. A GPU failure (a lost device) falls back to
//!   the CPU too.
//!
//! Every decision carries its reason, printed in one line: `backend: cpu (auto: the GPU adapter,
//! llvmpipe (LLVM 15.0.6, 256 bits) [Vulkan], is a software one ...)`.

use crate::context::{AdapterSummary, GpuContext};
use crate::error::GpuError;
use crate::renderer::{GpuPrepared, GpuRenderer};
use skyglow_core::fast::sky::FastSky;
use skyglow_core::job::{Cpu, Device, Placement, Prepared, RenderBackend};
use skyglow_core::render::{PreparedRenderer, RenderError, tabulates};
use skyglow_core::{Frame, Method, Sky};
use std::sync::{Arc, Mutex};

/// Which backend a render asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The core's renderer on the CPU.
    Cpu,
    /// The GPU adapter, software ones included; an error when there is none.
    Gpu,
    /// A hardware GPU when there is one, else the CPU, saying why.
    #[default]
    Auto,
}

/// The names accepted by [`Backend::from_name`].
pub const BACKEND_NAMES: [&str; 3] = ["cpu", "gpu", "auto"];

impl Backend {
    /// The backend called `name` (`cpu`, `gpu` or `auto`).
    pub fn from_name(name: &str) -> Option<Backend> {
        match name {
            "cpu" => Some(Backend::Cpu),
            "gpu" => Some(Backend::Gpu),
            "auto" => Some(Backend::Auto),
            _ => None,
        }
    }

    /// The backend's name.
    pub fn name(self) -> &'static str {
        match self {
            Backend::Cpu => "cpu",
            Backend::Gpu => "gpu",
            Backend::Auto => "auto",
        }
    }

    /// The policy: where a render asked for with this backend runs, given the adapter a GPU
    /// context was made on, or why none could be made. `Err` only for `gpu` without a usable
    /// adapter.
    pub fn decide(self, adapter: Result<&AdapterSummary, &GpuError>) -> Result<Decision, GpuError> {
        self.decide_for(adapter, None)
    }

    /// [`Backend::decide`] for `work`, when it is known: `auto` keeps on the CPU the work whose
    /// GPU path is slower than the CPU's.
    pub fn decide_for(
        self,
        adapter: Result<&AdapterSummary, &GpuError>,
        work: Option<Work>,
    ) -> Result<Decision, GpuError> {
        let cpu = Decision::cpu;
        let gpu = |a: &AdapterSummary, reason: String| Decision {
            backend: UsedBackend::Gpu(a.clone()),
            reason,
        };
        // A summary made elsewhere than in a context is held to the same refusal.
        let refusal;
        let adapter = match adapter {
            Ok(a) => match a.trusted_for_compute() {
                Ok(()) => Ok(a),
                Err(e) => {
                    refusal = e;
                    Err(&refusal)
                }
            },
            Err(e) => Err(e),
        };
        match (self, adapter) {
            (Backend::Cpu, _) => Ok(Decision::asked_for_cpu()),
            (Backend::Gpu, Ok(a)) => Ok(gpu(a, "asked for with --backend gpu".to_string())),
            (Backend::Gpu, Err(e)) => Err(e.clone()),
            (Backend::Auto, Ok(a)) if a.is_software => Ok(cpu(format!(
                "auto: the GPU adapter, {} [{}], is a software one on the CPU's own cores, slower \
                 than the CPU renderer; --backend gpu uses it",
                a.name, a.backend
            ))),
            (Backend::Auto, Ok(a)) => match work.and_then(Work::faster_on_the_cpu) {
                Some(why) => Ok(cpu(format!("auto: {why}"))),
                None => Ok(gpu(
                    a,
                    format!(
                        "auto: a hardware adapter on {}{}",
                        a.backend,
                        work.map_or("", Work::how_on_the_gpu)
                    ),
                )),
            },
            (Backend::Auto, Err(GpuError::GlComputeNotTrusted { adapter })) => Ok(cpu(format!(
                "auto: no usable GPU adapter: {adapter} is an OpenGL one, and GL compute is not \
                 trusted for skyglow's shaders (--backend gpu says why)"
            ))),
            (Backend::Auto, Err(GpuError::NoAdapter { reason })) => {
                Ok(cpu(format!("auto: no GPU adapter ({reason})")))
            }
            (Backend::Auto, Err(e)) => Ok(cpu(format!("auto: no usable GPU adapter: {e}"))),
        }
    }

    /// [`Backend::decide_for`] `work` on the process-wide context ([`GpuContext::global`], not
    /// made for `cpu`), with that context when the decision is the GPU.
    pub fn resolve(
        self,
        work: Option<Work>,
    ) -> Result<(Decision, Option<&'static GpuContext>), GpuError> {
        if self == Backend::Cpu {
            return Ok((Decision::asked_for_cpu(), None));
        }
        let ctx = GpuContext::global();
        let decision = self.decide_for(ctx.as_ref().map(|c| c.summary()), work)?;
        let ctx = match decision.backend {
            UsedBackend::Gpu(_) => ctx.ok(),
            UsedBackend::Cpu => None,
        };
        Ok((decision, ctx))
    }
}

/// What a render is to do, as far as the choice of backend depends on it.
#[derive(Debug, Clone, Copy)]
pub struct Work<'a> {
    /// The method.
    pub method: &'a Method,
    /// Whether `fast` tabulates the sky ([`skyglow_core::render::tabulates`]).
    pub tabulates: bool,
}

impl<'a> Work<'a> {
    /// The work of rendering frames like `frame` of `sky` with `method`.
    pub fn of(sky: &Sky, method: &'a Method, frame: &Frame) -> Self {
        Work {
            method,
            tabulates: tabulates(sky, frame.sky_pixels()),
        }
    }

    /// How the GPU renders this work, for the reason line: `fast` from its tables (when the CPU
    /// would tabulate it too) or with its direct rule.
    pub fn how_on_the_gpu(self) -> &'static str {
        match self.method {
            Method::Fast(_) if self.tabulates => {
                "; fast looks its tables up on the GPU, as the CPU would"
            }
            _ => "",
        }
    }

    /// Why this work renders faster on the CPU than on any GPU, if it does.
    pub fn faster_on_the_cpu(self) -> Option<String> {
        match self.method {
            Method::Reference(_) => Some("the reference method has no GPU version".to_string()),
            _ => None,
        }
    }
}

/// Which backend a render actually ran on.
#[derive(Debug, Clone, PartialEq)]
pub enum UsedBackend {
    /// The CPU.
    Cpu,
    /// The GPU, on this adapter.
    Gpu(AdapterSummary),
}

/// Where a render runs, and why.
#[derive(Debug, Clone, PartialEq)]
pub struct Decision {
    /// Where.
    pub backend: UsedBackend,
    /// Why, for people: print it (it matters for timings).
    pub reason: String,
}

impl Decision {
    /// The CPU, because of `reason`.
    pub fn cpu(reason: impl Into<String>) -> Decision {
        Decision {
            backend: UsedBackend::Cpu,
            reason: reason.into(),
        }
    }

    /// The CPU, as `--backend cpu` asked (no GPU is looked for).
    pub fn asked_for_cpu() -> Decision {
        Decision::cpu("asked for with --backend cpu")
    }

    /// `cpu (why)` or `gpu: <adapter label> (why)`: what follows `backend: ` in the one line
    /// that says where a render ran.
    pub fn describe(&self) -> String {
        self.placement().describe()
    }
}

impl Decision {
    /// The core's [`Placement`] of this decision.
    pub fn placement(&self) -> Placement {
        Placement {
            device: match &self.backend {
                UsedBackend::Cpu => Device::Cpu,
                UsedBackend::Gpu(a) => Device::Gpu(a.label()),
            },
            reason: self.reason.clone(),
        }
    }
}

fn failed(e: GpuError) -> RenderError {
    RenderError::Failed(e.to_string())
}

/// The policy as the core's render backend: [`RenderJob::render`](skyglow_core::job::RenderJob)
/// follows it. `fast` looks up on the GPU the tables and fields the CPU builds where the CPU
/// would tabulate too ([`skyglow_core::render::tabulates`]); `auto` falls back to the CPU when
/// the GPU cannot prepare or render.
impl RenderBackend for Backend {
    fn prepare(
        &self,
        sky: &Arc<Sky>,
        method: &Method,
        frame: &Frame,
    ) -> Result<Prepared, RenderError> {
        let work = Work::of(sky, method, frame);
        let (decision, ctx) = self.resolve(Some(work)).map_err(failed)?;
        let Some(ctx) = ctx else {
            return Cpu::because(decision.reason).prepare(sky, method, frame);
        };
        let on_gpu = || -> Result<Box<dyn PreparedRenderer>, GpuError> {
            let renderer = Arc::new(Mutex::new(GpuRenderer::new(ctx)?));
            Ok(match method {
                Method::Fast(params) if work.tabulates => {
                    let fast = Arc::new(FastSky::build(sky, params));
                    Box::new(GpuPrepared::with_tables(&renderer, sky.clone(), fast)?)
                }
                _ => Box::new(GpuPrepared::new(&renderer, sky.clone(), method)?),
            })
        };
        match on_gpu() {
            Ok(renderer) => Ok(Prepared {
                renderer,
                placement: decision.placement(),
            }),
            Err(e) if *self == Backend::Auto => {
                Cpu::because(could_not(ctx, &e.to_string())).prepare(sky, method, frame)
            }
            Err(e) => Err(failed(e)),
        }
    }

    fn recover(
        &self,
        error: &RenderError,
        sky: &Arc<Sky>,
        method: &Method,
        frame: &Frame,
    ) -> Option<Prepared> {
        let ctx = GpuContext::global().ok()?;
        (*self == Backend::Auto)
            .then(|| Cpu::because(could_not(ctx, &error.to_string())).prepare(sky, method, frame))
            .and_then(Result::ok)
    }
}

/// Why `auto` fell back to the CPU from the GPU of `ctx`.
fn could_not(ctx: &GpuContext, error: &str) -> String {
    format!(
        "auto: the GPU ({}) could not render this: {error}",
        ctx.summary().label()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn adapter(backend: &str, device_type: &str) -> AdapterSummary {
        AdapterSummary {
            name: "some adapter".to_string(),
            backend: backend.to_string(),
            device_type: device_type.to_string(),
            driver: String::new(),
            is_software: device_type == "Cpu",
            timestamp_queries: false,
        }
    }

    fn on_gpu(d: &Result<Decision, GpuError>) -> bool {
        matches!(
            d,
            Ok(Decision {
                backend: UsedBackend::Gpu(_),
                ..
            })
        )
    }

    #[test]
    fn auto_takes_only_a_hardware_adapter_off_gl_and_gpu_takes_any_off_gl() {
        let hardware = adapter("Vulkan", "DiscreteGpu");
        let lavapipe = adapter("Vulkan", "Cpu");
        let gl = adapter("Gl", "Cpu");
        let gl_hardware = adapter("Gl", "IntegratedGpu");
        let none = GpuError::NoAdapter {
            reason: "no driver".to_string(),
        };
        let auto = |a| Backend::Auto.decide(a);
        let gpu = |a| Backend::Gpu.decide(a);
        assert!(on_gpu(&auto(Ok(&hardware))));
        assert!(on_gpu(&gpu(Ok(&hardware))));
        assert!(on_gpu(&gpu(Ok(&lavapipe))), "lavapipe is slow but right");
        for a in [&lavapipe, &gl, &gl_hardware] {
            let d = auto(Ok(a)).expect("auto always decides");
            assert_eq!(d.backend, UsedBackend::Cpu, "{}", d.describe());
        }
        let d = auto(Ok(&lavapipe)).expect("decides");
        assert!(d.reason.contains("software"), "{}", d.describe());
        assert!(
            d.reason.contains("some adapter [Vulkan]"),
            "{}",
            d.describe()
        );
        for a in [&gl, &gl_hardware] {
            let e = gpu(Ok(a)).expect_err("GL is refused");
            assert!(
                matches!(&e, GpuError::GlComputeNotTrusted { adapter } if adapter.contains("Gl")),
                "{e}"
            );
        }
        let d = auto(Err(&none)).expect("decides");
        assert_eq!(d.backend, UsedBackend::Cpu);
        assert!(d.reason.starts_with("auto: no GPU adapter"), "{}", d.reason);
        assert_eq!(gpu(Err(&none)), Err(none.clone()));
        let d = Backend::Cpu.decide(Ok(&hardware)).expect("decides");
        assert_eq!(d.describe(), "cpu (asked for with --backend cpu)");
    }

    #[test]
    fn auto_keeps_on_the_cpu_only_the_work_without_a_gpu_path() {
        let hardware = adapter("Vulkan", "DiscreteGpu");
        let [fast, paper, reference] =
            ["fast", "paper", "reference"].map(|m| Method::from_name(m).expect("a method"));
        let work = |method, tabulates| Some(Work { method, tabulates });
        // fast goes to the GPU with its tables.
        let d = Backend::Auto.decide_for(Ok(&hardware), work(&fast, true));
        assert!(on_gpu(&d), "{d:?}");
        let reason = d.map(|d| d.reason).unwrap_or_default();
        assert!(
            reason.starts_with("auto: ") && reason.contains("tables"),
            "{reason}"
        );
        let d = Backend::Auto
            .decide_for(Ok(&hardware), work(&reference, false))
            .expect("decides");
        assert_eq!(d.backend, UsedBackend::Cpu, "{}", d.describe());
        // Below the tables' break-even the CPU integrates fast directly, and so does the GPU.
        for (method, tabulated) in [(&fast, false), (&paper, true)] {
            let d = Backend::Auto.decide_for(Ok(&hardware), work(method, tabulated));
            assert!(on_gpu(&d), "{} (tables: {tabulated}): {d:?}", method.name());
        }
        // `--backend gpu` is obeyed.
        assert!(on_gpu(
            &Backend::Gpu.decide_for(Ok(&hardware), work(&fast, true))
        ));
    }

    #[test]
    fn a_gl_refusal_names_the_adapter_and_says_why() {
        let e = adapter("Gl", "Cpu")
            .trusted_for_compute()
            .expect_err("GL is refused");
        let text = e.to_string();
        for needle in [
            "some adapter [Gl, software adapter on the CPU]",
            "GL compute is not trusted",
            "GLSL",
            "mesa-vulkan-drivers",
            "--backend cpu",
        ] {
            assert!(text.contains(needle), "{needle:?} missing from: {text}");
        }
        for backend in ["Vulkan", "Metal", "Dx12"] {
            assert_eq!(
                adapter(backend, "DiscreteGpu").trusted_for_compute(),
                Ok(())
            );
        }
    }
}
