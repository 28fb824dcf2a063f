//! The headless wgpu context: instance, adapter, device and queue, built once and shared by every
//! renderer. It honours `WGPU_BACKEND` and `WGPU_ADAPTER_NAME`, and can wrap a device that already
//! exists (the viewer shares eframe's). It never runs the shaders on OpenGL
//! ([`GpuError::GlComputeNotTrusted`]): it picks an adapter on another backend when there is one,
//! and refuses otherwise.

use crate::error::GpuError;
use std::sync::{Arc, Mutex, OnceLock};

/// What the adapter is, for labels and reports.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// The backend, e.g. `Vulkan`.
    pub backend: String,
    /// The device type, e.g. `Cpu`, `DiscreteGpu`.
    pub device_type: String,
    /// The driver and its version.
    pub driver: String,
    /// Whether this is a software rasteriser running on the CPU (lavapipe, llvmpipe, WARP).
    pub is_software: bool,
    /// Whether GPU timestamps are available (timings then come from the GPU's own clock).
    pub timestamp_queries: bool,
}

impl AdapterSummary {
    fn new(info: &wgpu::AdapterInfo, features: wgpu::Features) -> Self {
        let driver = [info.driver.as_str(), info.driver_info.as_str()]
            .iter()
            .filter(|s| !s.is_empty())
            .copied()
            .collect::<Vec<_>>()
            .join(" ");
        AdapterSummary {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver,
            is_software: info.device_type == wgpu::DeviceType::Cpu,
            timestamp_queries: features.contains(wgpu::Features::TIMESTAMP_QUERY),
        }
    }

    /// `Err(GlComputeNotTrusted)` for an adapter on OpenGL, the one backend this project does not
    /// run its shaders on; `Ok` for the others (Vulkan, Metal, DX12).
    pub fn trusted_for_compute(&self) -> Result<(), GpuError> {
        if self.backend == format!("{:?}", wgpu::Backend::Gl) {
            Err(GpuError::GlComputeNotTrusted {
                adapter: self.label(),
            })
        } else {
            Ok(())
        }
    }

    /// One line naming the adapter for reports, saying so when it is a software adapter:
    /// `llvmpipe (LLVM 15.0.6, 256 bits) [Vulkan, software adapter on the CPU]`.
    pub fn label(&self) -> String {
        if self.is_software {
            format!(
                "{} [{}, software adapter on the CPU]",
                self.name, self.backend
            )
        } else {
            format!("{} [{}, {}]", self.name, self.backend, self.device_type)
        }
    }
}

/// A lost-device report: (reason, message).
type LostSlot = Arc<Mutex<Option<(String, String)>>>;

/// The wgpu adapter, device and queue that every renderer of this crate runs on. Cheap to clone
/// (the wgpu handles are reference counted).
#[derive(Debug, Clone)]
pub struct GpuContext {
    adapter: wgpu::Adapter,
    device: wgpu::Device,
    queue: wgpu::Queue,
    summary: AdapterSummary,
    lost: LostSlot,
}

impl GpuContext {
    /// A new context: the instance from the environment (`WGPU_BACKEND`), the adapter from
    /// `WGPU_ADAPTER_NAME` or the default, and a device with the adapter's own limits and, where
    /// the adapter has them, timestamp queries.
    pub fn new() -> Result<GpuContext, GpuError> {
        pollster::block_on(Self::new_async())
    }

    /// The process-wide context, built on first use and reused after (a failure is remembered
    /// too, so a machine without an adapter answers at once).
    pub fn global() -> Result<&'static GpuContext, GpuError> {
        static GLOBAL: OnceLock<Result<GpuContext, GpuError>> = OnceLock::new();
        GLOBAL
            .get_or_init(GpuContext::new)
            .as_ref()
            .map_err(Clone::clone)
    }

    async fn new_async() -> Result<GpuContext, GpuError> {
        let instance =
            wgpu::Instance::new(wgpu::InstanceDescriptor::new_without_display_handle_from_env());
        // wgpu's initialize_adapter_from_env panics when WGPU_ADAPTER_NAME matches nothing: check
        // first, so that a bad name is an error that says which adapters there are.
        if let Ok(wanted) = std::env::var("WGPU_ADAPTER_NAME") {
            let adapters = instance.enumerate_adapters(wgpu::Backends::all()).await;
            let names: Vec<String> = adapters
                .iter()
                .map(|a| {
                    let i = a.get_info();
                    format!("{} ({:?})", i.name, i.backend)
                })
                .collect();
            let found = adapters.iter().any(|a| {
                a.get_info()
                    .name
                    .to_lowercase()
                    .contains(&wanted.to_lowercase())
            });
            if !found {
                return Err(GpuError::AdapterNameNotFound {
                    wanted,
                    available: if names.is_empty() {
                        "none".to_string()
                    } else {
                        names.join(", ")
                    },
                });
            }
        }
        let adapter = wgpu::util::initialize_adapter_from_env_or_default(&instance, None)
            .await
            .map_err(|e| GpuError::NoAdapter {
                reason: e.to_string(),
            })?;
        // wgpu's choice may be an OpenGL adapter (Mesa's llvmpipe, where there is no Vulkan
        // driver): take the best adapter on another backend instead, if there is one.
        let adapter = if adapter.get_info().backend == wgpu::Backend::Gl {
            Self::best_trusted(&instance).await.unwrap_or(adapter)
        } else {
            adapter
        };
        // The refusal comes before a device is made.
        AdapterSummary::new(&adapter.get_info(), wgpu::Features::empty()).trusted_for_compute()?;
        let info = adapter.get_info();
        let wanted_features = wgpu::Features::TIMESTAMP_QUERY;
        let (device, queue) = adapter
            .request_device(&wgpu::DeviceDescriptor {
                label: Some("skyglow-gpu"),
                required_features: adapter.features() & wanted_features,
                required_limits: adapter.limits(),
                ..Default::default()
            })
            .await
            .map_err(|e| GpuError::RequestDevice {
                adapter: info.name.clone(),
                message: e.to_string(),
            })?;
        let lost: LostSlot = Arc::default();
        let slot = lost.clone();
        device.set_device_lost_callback(move |reason, message| {
            if let Ok(mut s) = slot.lock() {
                *s = Some((format!("{reason:?}"), message));
            }
        });
        // wgpu's default handler panics on an error outside an error scope; every call of this
        // crate runs inside scopes, and anything else is kept rather than allowed to panic.
        device.on_uncaptured_error(Arc::new(|e: wgpu::Error| {
            eprintln!("skyglow-gpu: uncaptured wgpu error: {e}");
        }));
        Self::checked(adapter, device, queue, lost)
    }

    /// The best adapter that is not on OpenGL (and matches `WGPU_ADAPTER_NAME` when it is set):
    /// a discrete GPU before an integrated one, before a virtual one, before a software one.
    async fn best_trusted(instance: &wgpu::Instance) -> Option<wgpu::Adapter> {
        let wanted = std::env::var("WGPU_ADAPTER_NAME")
            .ok()
            .map(|n| n.to_lowercase());
        let rank = |t: wgpu::DeviceType| match t {
            wgpu::DeviceType::DiscreteGpu => 4,
            wgpu::DeviceType::IntegratedGpu => 3,
            wgpu::DeviceType::VirtualGpu => 2,
            wgpu::DeviceType::Other => 1,
            wgpu::DeviceType::Cpu => 0,
        };
        instance
            .enumerate_adapters(wgpu::Backends::all())
            .await
            .into_iter()
            .filter(|a| {
                let info = a.get_info();
                info.backend != wgpu::Backend::Gl
                    && wanted
                        .as_ref()
                        .is_none_or(|w| info.name.to_lowercase().contains(w))
            })
            .max_by_key(|a| rank(a.get_info().device_type))
    }

    /// A context on a device that already exists, e.g. eframe's (`wgpu_render_state.adapter`,
    /// `.device`, `.queue`), so that the viewer's compute and drawing share one device. The
    /// device must have been created with compute limits (`adapter.limits()`); its lost-device
    /// and uncaptured-error handlers are left to their owner. A device on OpenGL is refused
    /// ([`GpuError::GlComputeNotTrusted`]).
    pub fn from_parts(
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
    ) -> Result<GpuContext, GpuError> {
        Self::checked(adapter, device, queue, Arc::default())
    }

    fn checked(
        adapter: wgpu::Adapter,
        device: wgpu::Device,
        queue: wgpu::Queue,
        lost: LostSlot,
    ) -> Result<GpuContext, GpuError> {
        let summary = AdapterSummary::new(&adapter.get_info(), device.features());
        summary.trusted_for_compute()?;
        let limits = device.limits();
        let need = crate::layout::WORKGROUP_SIZE;
        if limits.max_compute_invocations_per_workgroup < need
            || limits.max_compute_workgroup_size_x < need
        {
            return Err(GpuError::UnsuitableDevice(format!(
                "it allows {} invocations per workgroup ({} in x), the shaders need {need}; \
                 create the device with `required_limits: adapter.limits()`",
                limits.max_compute_invocations_per_workgroup, limits.max_compute_workgroup_size_x
            )));
        }
        if limits.max_storage_buffers_per_shader_stage < 4 {
            return Err(GpuError::UnsuitableDevice(format!(
                "it allows {} storage buffers per shader stage, the shaders need 4",
                limits.max_storage_buffers_per_shader_stage
            )));
        }
        Ok(GpuContext {
            adapter,
            device,
            queue,
            summary,
            lost,
        })
    }

    /// The adapter.
    pub fn adapter(&self) -> &wgpu::Adapter {
        &self.adapter
    }

    /// The device.
    pub fn device(&self) -> &wgpu::Device {
        &self.device
    }

    /// The queue.
    pub fn queue(&self) -> &wgpu::Queue {
        &self.queue
    }

    /// What the adapter is.
    pub fn summary(&self) -> &AdapterSummary {
        &self.summary
    }

    /// The device's limits.
    pub fn limits(&self) -> wgpu::Limits {
        self.device.limits()
    }

    /// `Err(DeviceLost)` once the device has been lost.
    pub fn check_lost(&self) -> Result<(), GpuError> {
        let report = self.lost.lock().ok().and_then(|s| s.clone());
        match report {
            Some((reason, message)) => Err(GpuError::DeviceLost { reason, message }),
            None => Ok(()),
        }
    }

    /// Run `f` inside validation, out-of-memory and internal error scopes, and turn what they
    /// caught (or a lost device) into a [`GpuError`].
    pub(crate) fn scoped<T>(
        &self,
        during: &str,
        f: impl FnOnce() -> Result<T, GpuError>,
    ) -> Result<T, GpuError> {
        self.check_lost()?;
        let internal = self.device.push_error_scope(wgpu::ErrorFilter::Internal);
        let memory = self.device.push_error_scope(wgpu::ErrorFilter::OutOfMemory);
        let validation = self.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let result = f();
        let errors = [
            pollster::block_on(validation.pop()),
            pollster::block_on(memory.pop()),
            pollster::block_on(internal.pop()),
        ];
        self.check_lost()?;
        if let Some(e) = errors.into_iter().flatten().next() {
            return Err(GpuError::Wgpu {
                during: during.to_string(),
                message: e.to_string(),
            });
        }
        result
    }
}
