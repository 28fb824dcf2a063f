//! The GPU crate's errors: one enum, every variant documented, none of them a panic.

/// Why the GPU could not do what was asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GpuError {
    /// No adapter could be found (no driver, or none that wgpu can use).
    #[error(
        "no GPU adapter found ({reason}); on Linux install Mesa's software Vulkan driver \
         (apt-get install mesa-vulkan-drivers libvulkan1) or use --backend cpu"
    )]
    NoAdapter {
        /// What wgpu said.
        reason: String,
    },
    /// The adapter runs on OpenGL (wgpu's GL backend: Mesa's llvmpipe where no Vulkan driver is
    /// installed). There the WGSL goes through a second compiler chain, naga's GLSL backend (with
    /// unchecked array indexing) and then the driver's own GLSL compiler, which CI's parity tests
    /// do not run; on Mesa's llvmpipe it once miscompiled an insertion sort and the hard scene
    /// came out 93 % off (docs/gpu-backends.md). Refused, so that no image is silently wrong.
    #[error(
        "{adapter} is an OpenGL adapter, and GL compute is not trusted for skyglow's shaders: on GL \
         they go through naga's GLSL backend and the driver's own GLSL compiler, a path the parity \
         tests do not cover, and Mesa's llvmpipe GL miscompiled them (the hard scene 93 % off; \
         docs/gpu-backends.md). Use a Vulkan, Metal or DX12 adapter (on Linux without a GPU: \
         apt-get install mesa-vulkan-drivers libvulkan1) or --backend cpu"
    )]
    GlComputeNotTrusted {
        /// The adapter's label.
        adapter: String,
    },
    /// `WGPU_ADAPTER_NAME` is set but names none of the adapters.
    #[error("WGPU_ADAPTER_NAME={wanted:?} matches none of the adapters: {available}")]
    AdapterNameNotFound {
        /// The requested name (matched as a case-insensitive substring, as wgpu does).
        wanted: String,
        /// The adapters there are.
        available: String,
    },
    /// The adapter refused to create a device.
    #[error("cannot create a device on {adapter}: {message}")]
    RequestDevice {
        /// The adapter.
        adapter: String,
        /// What wgpu said.
        message: String,
    },
    /// A device was handed in that cannot run the compute shaders (e.g. one created with WebGL2
    /// limits, as egui-wgpu's default on GL: request `adapter.limits()` instead).
    #[error("the device cannot run skyglow's compute shaders: {0}")]
    UnsuitableDevice(String),
    /// The device was lost (a driver reset, a removed GPU, or `destroy`).
    #[error("the GPU device was lost ({reason}): {message}")]
    DeviceLost {
        /// Why, as wgpu says it.
        reason: String,
        /// The driver's message.
        message: String,
    },
    /// A buffer would be larger than the adapter allows for one binding.
    #[error(
        "{what} needs {bytes} bytes, more than the adapter allows in one binding ({limit} bytes)"
    )]
    BufferTooLarge {
        /// What the buffer holds.
        what: String,
        /// Its size.
        bytes: u64,
        /// The adapter's limit.
        limit: u64,
    },
    /// The method (or one of its settings) has no GPU version.
    #[error(transparent)]
    UnsupportedMethod(#[from] UnsupportedMethod),
    /// The requested image or frame is not a valid size.
    #[error("invalid frame: {0}")]
    InvalidFrame(String),
    /// `render_frame` was called before `prepare`.
    #[error("no sky has been prepared on this renderer (call prepare first)")]
    NotPrepared,
    /// wgpu reported a validation, out-of-memory or internal error.
    #[error("the GPU reported an error during {during}: {message}")]
    Wgpu {
        /// What was being done.
        during: String,
        /// What wgpu said.
        message: String,
    },
    /// Some line integrals stopped before their sampler's end. Mesa's software drivers (lavapipe,
    /// llvmpipe) stop every loop of a shader invocation after 65535 iterations in all, so a line
    /// integral with thousands of evaluations comes back short: rather than a wrong image, this.
    #[error(
        "{pixels} pixels have line integrals that stopped early on {adapter} (software drivers \
         stop shader loops after 65535 iterations per invocation): render on the CPU \
         (--backend cpu), or with fewer evaluations per line (e.g. a smaller paper \
         max_initial_intervals)"
    )]
    IncompleteLines {
        /// Pixels affected.
        pixels: usize,
        /// The adapter.
        adapter: String,
    },
    /// A render panicked while it held the shared renderer.
    #[error("the GPU renderer was poisoned by a render that panicked")]
    RendererPoisoned,
    /// Waiting for the GPU failed.
    #[error("waiting for the GPU failed: {0}")]
    Poll(String),
    /// Reading results back failed.
    #[error("reading results back from the GPU failed: {0}")]
    Readback(String),
}

/// Why a method cannot run on the GPU.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
pub enum UnsupportedMethod {
    /// The reference method is adaptive with a heap of panels: it stays on the CPU.
    #[error("the `reference` method runs on the CPU only (use --backend cpu or auto)")]
    Reference,
    /// A setting is outside what the shaders were built for.
    #[error("{0}")]
    Setting(String),
}
