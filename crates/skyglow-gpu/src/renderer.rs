//! The GPU renderer: it holds its pipelines (one per method, specialised by an override
//! constant) and its buffers; `prepare` uploads a sky once, and each frame is then a parameter
//! write and a dispatch per tile. Tiles are whole rows, sized so that no binding exceeds the
//! adapter's `max_storage_buffer_binding_size` (lavapipe: 128 MiB).

use crate::context::{AdapterSummary, GpuContext};
use crate::error::GpuError;
use crate::layout::{
    GpuCamera, GpuCity, GpuFrame, GpuMethod, GpuPixel, RenderParams, UnsupportedMethod, tag,
};
use crate::plumbing::{
    BufferKind, build_pipeline, gauss_legendre_buffer, layout_entry, read_mapped, workgroups,
};
use crate::shader::{METHOD_KIND_OVERRIDE, render_module};
use bytemuck::Zeroable;
use skyglow_core::render::{Image, Rendered};
use skyglow_core::{Camera, Method, Sky};
use std::time::Instant;

/// Which part of which image to render: a window of a larger (virtual) image, so that a zoomed
/// view renders only what it shows. A whole image is the window at (0, 0) of its own size.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Frame {
    /// The camera.
    pub camera: Camera,
    /// Width of the whole (virtual) image, pixels.
    pub virtual_width: usize,
    /// Height of the whole (virtual) image, pixels.
    pub virtual_height: usize,
    /// Left edge of the window in the virtual image.
    pub x0: usize,
    /// Top edge of the window in the virtual image.
    pub y0: usize,
    /// Width of the window (the rendered image), pixels.
    pub width: usize,
    /// Height of the window (the rendered image), pixels.
    pub height: usize,
}

impl Frame {
    /// The whole width × height image of `camera`.
    pub fn whole(camera: Camera, width: usize, height: usize) -> Frame {
        Frame {
            camera,
            virtual_width: width,
            virtual_height: height,
            x0: 0,
            y0: 0,
            width,
            height,
        }
    }

    fn to_gpu(self) -> Result<GpuFrame, GpuError> {
        let bad = |m: String| Err(GpuError::InvalidFrame(m));
        if self.width == 0 || self.height == 0 {
            return bad(format!("{}x{} has no pixels", self.width, self.height));
        }
        if self.x0 + self.width > self.virtual_width || self.y0 + self.height > self.virtual_height
        {
            return bad(format!(
                "the window {}x{} at ({}, {}) does not fit in the {}x{} image",
                self.width, self.height, self.x0, self.y0, self.virtual_width, self.virtual_height
            ));
        }
        let to_u32 = |v: usize| u32::try_from(v).ok();
        match (
            to_u32(self.virtual_width),
            to_u32(self.virtual_height),
            to_u32(self.x0),
            to_u32(self.y0),
            to_u32(self.width),
            to_u32(self.height),
            self.width.checked_mul(self.height).and_then(to_u32),
        ) {
            (Some(vw), Some(vh), Some(x0), Some(y0), Some(w), Some(h), Some(_)) => Ok(GpuFrame {
                virtual_width: vw,
                virtual_height: vh,
                x0,
                y0,
                width: w,
                height: h,
                tile_row: 0,
                tile_rows: 0,
            }),
            _ => bad(format!(
                "{}x{} is too large for 32-bit pixel indices",
                self.virtual_width, self.virtual_height
            )),
        }
    }
}

/// Settings of a [`GpuRenderer`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct RendererOptions {
    /// Largest output binding per tile, bytes; `None` for the adapter's
    /// `max_storage_buffer_binding_size`. Smaller values force more, smaller tiles (tests use it
    /// to exercise tiling and the too-large errors without huge images).
    pub max_tile_bytes: Option<u64>,
    /// Most pixels per dispatch, so that one dispatch stays short on GPUs with a watchdog.
    pub max_tile_pixels: u32,
}

impl Default for RendererOptions {
    fn default() -> Self {
        RendererOptions {
            max_tile_bytes: None,
            max_tile_pixels: 1 << 20,
        }
    }
}

/// Where a GPU time comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TimingSource {
    /// Timestamp queries around each dispatch: the GPU's own clock.
    GpuTimestamps,
    /// The host's clock around submit-and-wait of each tile (no timestamp queries).
    WallClock,
}

/// How long a frame took on the GPU, and on what.
#[derive(Debug, Clone, PartialEq)]
pub struct GpuTiming {
    /// Time of the dispatches, seconds (timestamps where the adapter has them).
    pub gpu_seconds: f64,
    /// Where `gpu_seconds` comes from.
    pub source: TimingSource,
    /// Host wall time of the whole frame (parameter writes, dispatches, readback), seconds.
    pub wall_seconds: f64,
    /// Number of tiles (dispatches).
    pub tiles: u32,
    /// The adapter it ran on.
    pub adapter: AdapterSummary,
}

impl GpuTiming {
    /// One line for reports: `12.3 ms GPU (timestamps), 14.0 ms wall, 1 tile on llvmpipe ...`.
    pub fn describe(&self) -> String {
        format!(
            "{:.1} ms GPU ({}), {:.1} ms wall, {} tile{} on {}",
            1e3 * self.gpu_seconds,
            match self.source {
                TimingSource::GpuTimestamps => "timestamps",
                TimingSource::WallClock => "wall clock, no timestamp queries",
            },
            1e3 * self.wall_seconds,
            self.tiles,
            if self.tiles == 1 { "" } else { "s" },
            self.adapter.label()
        )
    }
}

/// A buffer that grows as needed.
#[derive(Debug)]
struct Grown {
    buffer: wgpu::Buffer,
    bytes: u64,
}

#[derive(Debug)]
struct Timestamps {
    query_set: wgpu::QuerySet,
    resolve: wgpu::Buffer,
    readback: wgpu::Buffer,
    period_ns: f64,
}

/// What `prepare` uploaded.
#[derive(Debug, Clone, Copy)]
struct Prepared {
    method: GpuMethod,
    city_count: u32,
}

/// The GPU renderer. Build it once per context; it keeps its pipelines and buffers.
#[derive(Debug)]
pub struct GpuRenderer {
    ctx: GpuContext,
    layout: wgpu::BindGroupLayout,
    /// One pipeline per method tag, specialised by the `METHOD_KIND` override constant.
    pipelines: [wgpu::ComputePipeline; 3],
    params: wgpu::Buffer,
    gauss_legendre: wgpu::Buffer,
    cities: Option<Grown>,
    output: Option<Grown>,
    readback: Option<Grown>,
    bind_group: Option<wgpu::BindGroup>,
    timestamps: Option<Timestamps>,
    prepared: Option<Prepared>,
    options: RendererOptions,
}

impl GpuRenderer {
    /// A renderer on `ctx` with default options.
    pub fn new(ctx: &GpuContext) -> Result<GpuRenderer, GpuError> {
        Self::with_options(ctx, RendererOptions::default())
    }

    /// A renderer on `ctx`.
    pub fn with_options(
        ctx: &GpuContext,
        options: RendererOptions,
    ) -> Result<GpuRenderer, GpuError> {
        let device = ctx.device();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("render"),
            entries: &[
                layout_entry(0, BufferKind::Uniform),
                layout_entry(1, BufferKind::Read),
                layout_entry(2, BufferKind::Read),
                layout_entry(3, BufferKind::ReadWrite),
            ],
        });
        let module = render_module();
        let pipeline = |kind: u32| {
            build_pipeline(
                ctx,
                &module,
                &layout,
                &[(METHOD_KIND_OVERRIDE, f64::from(kind))],
            )
        };
        let pipelines = [
            pipeline(tag::METHOD_UNIFORM)?,
            pipeline(tag::METHOD_PAPER)?,
            pipeline(tag::METHOD_FAST)?,
        ];
        let params = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("render params"),
            size: std::mem::size_of::<RenderParams>() as u64,
            usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let timestamps = ctx.summary().timestamp_queries.then(|| Timestamps {
            query_set: device.create_query_set(&wgpu::QuerySetDescriptor {
                label: Some("render timestamps"),
                ty: wgpu::QueryType::Timestamp,
                count: 2,
            }),
            resolve: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp resolve"),
                size: 16,
                usage: wgpu::BufferUsages::QUERY_RESOLVE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            }),
            readback: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("timestamp readback"),
                size: 16,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            }),
            period_ns: f64::from(ctx.queue().get_timestamp_period()),
        });
        Ok(GpuRenderer {
            ctx: ctx.clone(),
            layout,
            pipelines,
            params,
            gauss_legendre: gauss_legendre_buffer(ctx),
            cities: None,
            output: None,
            readback: None,
            bind_group: None,
            timestamps,
            prepared: None,
            options,
        })
    }

    /// The context it runs on.
    pub fn context(&self) -> &GpuContext {
        &self.ctx
    }

    /// The adapter it runs on.
    pub fn adapter(&self) -> &AdapterSummary {
        self.ctx.summary()
    }

    /// The largest binding this renderer will create, bytes.
    fn binding_limit(&self) -> u64 {
        let limits = self.ctx.limits();
        let adapter = limits
            .max_storage_buffer_binding_size
            .min(limits.max_buffer_size);
        self.options
            .max_tile_bytes
            .map_or(adapter, |cap| cap.min(adapter))
    }

    /// A buffer of at least `bytes`, reusing `slot` when it is large enough.
    fn grow(
        device: &wgpu::Device,
        slot: &mut Option<Grown>,
        bytes: u64,
        label: &str,
        usage: wgpu::BufferUsages,
    ) -> bool {
        if slot.as_ref().is_some_and(|g| g.bytes >= bytes) {
            return false;
        }
        *slot = Some(Grown {
            buffer: device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: bytes,
                usage,
                mapped_at_creation: false,
            }),
            bytes,
        });
        true
    }

    /// Upload `sky` for `method`: the simulated cities and the method's settings. Frames of this
    /// sky are then rendered by [`GpuRenderer::render_frame`].
    pub fn prepare(&mut self, sky: &Sky, method: &Method) -> Result<(), GpuError> {
        let gpu_method = GpuMethod::new(method)?;
        let cities: Vec<GpuCity> = sky
            .cities
            .iter()
            .zip(&sky.simulated)
            .filter(|(_, on)| **on)
            .map(|(c, _)| GpuCity::from(c))
            .collect();
        let too_large_order = cities
            .iter()
            .map(|c| c.optics.column_nodes)
            .find(|n| !(1..=crate::layout::GAUSS_LEGENDRE_MAX_ORDER).contains(n));
        if let Some(n) = too_large_order {
            return Err(UnsupportedMethod::Setting(format!(
                "column rule with {n} nodes is outside the GPU's Gauss–Legendre table"
            ))
            .into());
        }
        let bytes = (cities.len().max(1) * std::mem::size_of::<GpuCity>()) as u64;
        let limit = self.binding_limit();
        if bytes > limit {
            return Err(GpuError::BufferTooLarge {
                what: format!("the {} cities", cities.len()),
                bytes,
                limit,
            });
        }
        let ctx = self.ctx.clone();
        ctx.scoped("uploading the sky", || {
            if Self::grow(
                ctx.device(),
                &mut self.cities,
                bytes,
                "cities",
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            ) {
                self.bind_group = None;
            }
            if let Some(buffer) = &self.cities {
                let data: Vec<GpuCity> = if cities.is_empty() {
                    vec![GpuCity::zeroed()]
                } else {
                    cities.clone()
                };
                ctx.queue()
                    .write_buffer(&buffer.buffer, 0, bytemuck::cast_slice(&data));
            }
            Ok(())
        })?;
        self.prepared = Some(Prepared {
            method: gpu_method,
            city_count: cities.len() as u32,
        });
        Ok(())
    }

    /// Render `frame` of the prepared sky. `progress(rows done, rows)` is called after each tile;
    /// `cancelled` is asked before each tile, and `Ok(None)` returned when it says so.
    pub fn render_frame(
        &mut self,
        frame: &Frame,
        progress: &dyn Fn(usize, usize),
        cancelled: &dyn Fn() -> bool,
    ) -> Result<Option<(Rendered, GpuTiming)>, GpuError> {
        let started = Instant::now();
        let prepared = self.prepared.ok_or(GpuError::NotPrepared)?;
        let mut gpu_frame = frame.to_gpu()?;
        let pixel_bytes = std::mem::size_of::<GpuPixel>() as u64;
        let row_bytes = u64::from(gpu_frame.width) * pixel_bytes;
        let limit = self.binding_limit();
        if row_bytes > limit {
            return Err(GpuError::BufferTooLarge {
                what: format!("one row of {} pixels", gpu_frame.width),
                bytes: row_bytes,
                limit,
            });
        }
        let rows_by_bytes = (limit / row_bytes).max(1);
        let rows_by_pixels = u64::from((self.options.max_tile_pixels / gpu_frame.width).max(1));
        let tile_rows = rows_by_bytes
            .min(rows_by_pixels)
            .min(u64::from(gpu_frame.height)) as u32;
        let tile_bytes = u64::from(tile_rows) * row_bytes;

        let ctx = self.ctx.clone();
        let device = ctx.device().clone();
        ctx.scoped("allocating the frame's buffers", || {
            let a = Self::grow(
                &device,
                &mut self.output,
                tile_bytes,
                "pixels",
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            );
            Self::grow(
                &device,
                &mut self.readback,
                tile_bytes,
                "pixels readback",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            if a {
                self.bind_group = None;
            }
            Ok(())
        })?;
        let (Some(cities), Some(output), Some(readback)) =
            (&self.cities, &self.output, &self.readback)
        else {
            return Err(GpuError::NotPrepared);
        };
        if self.bind_group.is_none() {
            let entries = [
                self.params.as_entire_binding(),
                cities.buffer.as_entire_binding(),
                self.gauss_legendre.as_entire_binding(),
                output.buffer.as_entire_binding(),
            ];
            let entries: Vec<wgpu::BindGroupEntry> = entries
                .into_iter()
                .enumerate()
                .map(|(i, resource)| wgpu::BindGroupEntry {
                    binding: i as u32,
                    resource,
                })
                .collect();
            self.bind_group = Some(device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("render"),
                layout: &self.layout,
                entries: &entries,
            }));
        }
        let Some(bind_group) = &self.bind_group else {
            return Err(GpuError::NotPrepared);
        };
        let pipeline = &self.pipelines[prepared.method.kind as usize];

        let (w, h) = (gpu_frame.width as usize, gpu_frame.height as usize);
        let mut luminance = vec![0f32; w * h];
        let mut in_sky = vec![false; w * h];
        let mut evaluations = 0u64;
        let mut gpu_seconds = 0.0;
        let mut tiles = 0u32;
        let mut row = 0u32;
        while row < gpu_frame.height {
            if cancelled() {
                return Ok(None);
            }
            let rows = tile_rows.min(gpu_frame.height - row);
            gpu_frame.tile_row = row;
            gpu_frame.tile_rows = rows;
            let params = RenderParams {
                frame: gpu_frame,
                camera: GpuCamera::from(&frame.camera),
                method: prepared.method,
                city_count: prepared.city_count,
                pad0: 0,
                pad1: 0,
                pad2: 0,
            };
            let pixels = gpu_frame.width * rows;
            let bytes = u64::from(pixels) * pixel_bytes;
            let tile_started = Instant::now();
            let (data, stamps) = ctx.scoped("rendering a tile", || {
                ctx.queue()
                    .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
                let (gx, gy) = workgroups(&ctx, pixels)?;
                let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                    label: Some("render tile"),
                });
                {
                    let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                        label: Some("render tile"),
                        timestamp_writes: self.timestamps.as_ref().map(|t| {
                            wgpu::ComputePassTimestampWrites {
                                query_set: &t.query_set,
                                beginning_of_pass_write_index: Some(0),
                                end_of_pass_write_index: Some(1),
                            }
                        }),
                    });
                    pass.set_pipeline(pipeline);
                    pass.set_bind_group(0, bind_group, &[]);
                    pass.dispatch_workgroups(gx, gy, 1);
                }
                encoder.copy_buffer_to_buffer(&output.buffer, 0, &readback.buffer, 0, bytes);
                if let Some(t) = &self.timestamps {
                    encoder.resolve_query_set(&t.query_set, 0..2, &t.resolve, 0);
                    encoder.copy_buffer_to_buffer(&t.resolve, 0, &t.readback, 0, 16);
                }
                ctx.queue().submit([encoder.finish()]);
                let data = read_mapped(&ctx, &readback.buffer, bytes)?;
                let stamps = match &self.timestamps {
                    Some(t) => {
                        let raw = read_mapped(&ctx, &t.readback, 16)?;
                        let v: Vec<u64> = bytemuck::pod_collect_to_vec(&raw);
                        Some(v[1].saturating_sub(v[0]) as f64 * t.period_ns * 1e-9)
                    }
                    None => None,
                };
                Ok((data, stamps))
            })?;
            gpu_seconds += stamps.unwrap_or_else(|| tile_started.elapsed().as_secs_f64());
            let out: Vec<GpuPixel> = bytemuck::pod_collect_to_vec(&data);
            let first = row as usize * w;
            for (i, p) in out.iter().enumerate() {
                luminance[first + i] = p.luminance_cd_m2;
                in_sky[first + i] = p.in_sky != 0;
                evaluations += u64::from(p.evaluations);
            }
            row += rows;
            tiles += 1;
            progress(row as usize, h);
        }
        let timing = GpuTiming {
            gpu_seconds,
            source: if self.timestamps.is_some() {
                TimingSource::GpuTimestamps
            } else {
                TimingSource::WallClock
            },
            wall_seconds: started.elapsed().as_secs_f64(),
            tiles,
            adapter: self.ctx.summary().clone(),
        };
        Ok(Some((
            Rendered {
                image: Image {
                    width: w,
                    height: h,
                    luminance_cd_m2: luminance,
                    in_sky,
                },
                evaluations,
            },
            timing,
        )))
    }

    /// Render `sky` through `camera` at width × height with `method`: the same image as
    /// `skyglow_core::render::render`, from the GPU.
    pub fn render(
        &mut self,
        sky: &Sky,
        camera: &Camera,
        width: usize,
        height: usize,
        method: &Method,
    ) -> Result<Rendered, GpuError> {
        self.render_timed(sky, camera, width, height, method)
            .map(|(r, _)| r)
    }

    /// [`GpuRenderer::render`] with the frame's GPU time and the adapter's label.
    pub fn render_timed(
        &mut self,
        sky: &Sky,
        camera: &Camera,
        width: usize,
        height: usize,
        method: &Method,
    ) -> Result<(Rendered, GpuTiming), GpuError> {
        self.prepare(sky, method)?;
        let frame = Frame::whole(*camera, width, height);
        self.render_frame(&frame, &|_, _| {}, &|| false)?
            .ok_or_else(|| GpuError::InvalidFrame("the render was cancelled".to_string()))
    }
}
