//! `--backend cpu|gpu|auto` as a library call: the same cameras and outputs on either backend.
//! `auto` uses the GPU when there is an adapter and the method has a GPU version, and otherwise
//! the CPU, saying why.

use crate::context::{AdapterSummary, GpuContext};
use crate::error::GpuError;
use crate::renderer::{Frame, GpuRenderer, GpuTiming};
use skyglow_core::render::{Progress, Rendered};
use skyglow_core::{Camera, Method, Sky};

/// Which backend a render asks for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Backend {
    /// The core's renderer on the CPU.
    Cpu,
    /// The GPU; an error when there is none.
    Gpu,
    /// The GPU when possible, else the CPU with a note saying why.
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
}

/// Which backend a render actually ran on.
#[derive(Debug, Clone, PartialEq)]
pub enum UsedBackend {
    /// The CPU.
    Cpu,
    /// The GPU, on this adapter.
    Gpu(AdapterSummary),
}

impl UsedBackend {
    /// `cpu` or `gpu: <adapter label>`.
    pub fn describe(&self) -> String {
        match self {
            UsedBackend::Cpu => "cpu".to_string(),
            UsedBackend::Gpu(a) => format!("gpu: {}", a.label()),
        }
    }
}

/// A render and where it ran.
#[derive(Debug, Clone, PartialEq)]
pub struct BackendRender {
    /// The image and the evaluations.
    pub rendered: Rendered,
    /// Where it ran.
    pub backend: UsedBackend,
    /// Why `auto` fell back to the CPU, when it did (print it: it matters for timings).
    pub note: Option<String>,
    /// The GPU's timing, when it ran on the GPU.
    pub timing: Option<GpuTiming>,
}

/// Render `sky` through `camera` at width × height with `method` on `backend`. `progress` is
/// called with (rows done, rows) on either backend.
pub fn render_with_backend(
    backend: Backend,
    sky: &Sky,
    camera: &Camera,
    width: usize,
    height: usize,
    method: &Method,
    progress: Progress,
) -> Result<BackendRender, GpuError> {
    let cpu = |note: Option<String>| BackendRender {
        rendered: skyglow_core::render::render(sky, camera, width, height, method, progress),
        backend: UsedBackend::Cpu,
        note,
        timing: None,
    };
    let gpu = || -> Result<BackendRender, GpuError> {
        let ctx = GpuContext::global()?;
        let mut renderer = GpuRenderer::new(ctx)?;
        renderer.prepare(sky, method)?;
        let frame = Frame::whole(*camera, width, height);
        let (rendered, timing) = renderer
            .render_frame(&frame, progress, &|| false)?
            .ok_or_else(|| GpuError::InvalidFrame("the render was cancelled".to_string()))?;
        Ok(BackendRender {
            rendered,
            backend: UsedBackend::Gpu(ctx.summary().clone()),
            note: None,
            timing: Some(timing),
        })
    };
    match backend {
        Backend::Cpu => Ok(cpu(None)),
        Backend::Gpu => gpu(),
        Backend::Auto => match gpu() {
            Ok(r) => Ok(r),
            Err(e) => Ok(cpu(Some(format!("rendered on the CPU: {e}")))),
        },
    }
}
