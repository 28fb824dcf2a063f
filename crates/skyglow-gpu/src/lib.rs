//! # skyglow-gpu
//!
//! The samplers of `skyglow-core` (`uniform`, `paper` and `fast`'s direct rule) and the cameras as
//! WGSL compute shaders, run through wgpu, in f32. Every WGSL function is named after its Rust
//! twin: the core's f64 function it ports, and the f32 twin in [`twin`] that has the shader's own
//! formulation and is tested against both.
//!
//! * [`GpuContext`]: instance, adapter and device, built once ([`GpuContext::global`]) or around a
//!   device that already exists ([`GpuContext::from_parts`], for the viewer).
//! * [`GpuRenderer`]: the pipelines and buffers; [`GpuRenderer::render_timed`] gives a
//!   [`skyglow_core::Image`] like `skyglow_core::render::render`'s, tiled to the adapter's limits,
//!   equal to it within the f32 parity tolerances of `tests/render_parity.rs` (`fast` there is
//!   its direct rule). [`GpuRenderer::prepare_tables`] renders `fast` from the tables and town
//!   fields the CPU built (`skyglow_core::fast::sky::FastSky`, uploaded by [`tables`]), the CPU's
//!   lookups and fallbacks in WGSL (`tests/fast_tables.rs`). [`GpuPrepared`], a sky on a shared
//!   renderer, is the GPU's `skyglow_core::render::PreparedRenderer`, the render API every front
//!   end calls.
//! * [`Backend`]: the `--backend cpu|gpu|auto` policy ([`Backend::decide`]: `auto` takes only a
//!   hardware adapter, nothing runs on OpenGL), the core's `RenderBackend` that a
//!   `skyglow_core::RenderJob` renders on.
//! * [`layout`]: every struct shared with the shaders; [`tables`]: the fast method's tables as
//!   one buffer of words; [`shader`]: the WGSL sources;
//!   [`harness`]: evaluating single shader functions over tables of inputs, for tests.
//!
//! ```no_run
//! use skyglow_core::{Camera, Method, Scene, Sky};
//! use skyglow_gpu::{GpuContext, GpuRenderer};
//!
//! let sky = Sky::prepare(&Scene::default(), &skyglow_core::RenderPlan::for_scene(&Scene::default()));
//! let method = Method::from_name("paper").expect("a method");
//! let mut renderer = GpuRenderer::new(GpuContext::global()?)?;
//! let (rendered, timing) = renderer.render_timed(&sky, &Camera::AllSky, 128, 128, &method)?;
//! println!("{} evaluations, {}", rendered.evaluations, timing.describe());
//! # Ok::<(), skyglow_gpu::GpuError>(())
//! ```

pub mod backend;
pub mod context;
pub mod error;
pub mod harness;
pub mod layout;
mod plumbing;
pub mod renderer;
pub mod scenes;
pub mod shader;
pub mod tables;
pub mod twin;

pub use backend::{BACKEND_NAMES, Backend, Decision, UsedBackend, Work};
pub use context::{AdapterSummary, GpuContext};
pub use error::GpuError;
pub use renderer::{Frame, GpuPrepared, GpuRenderer, GpuTiming, RendererOptions, TimingSource};
