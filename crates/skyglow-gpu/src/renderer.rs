//! The GPU renderer: it holds its pipelines (specialised by override constants to the method and
//! the column rule) and its buffers; `prepare` uploads a sky once, and each frame is then a
//! parameter write and two dispatches per tile (every item of every pixel, then the sums per
//! pixel). Tiles are runs of pixels, sized so that no binding exceeds the adapter's
//! `max_storage_buffer_binding_size` (lavapipe: 128 MiB).

use crate::context::{AdapterSummary, GpuContext};
use crate::error::GpuError;
use crate::layout::{
    GpuCamera, GpuCity, GpuFrame, GpuItem, GpuMethod, GpuPixel, GpuTablesParams, RenderParams,
    UnsupportedMethod, column_overrides,
};
use crate::plumbing::{
    BufferKind, build_pipeline, gauss_legendre_buffer, layout_entry, read_mapped, workgroups,
};
use crate::shader::{
    FAST_TABLE_ENTRIES, METHOD_KIND_OVERRIDE, RENDER_ITEMS_ENTRY, RENDER_PIXELS_ENTRY,
    ShaderModuleSource, render_module,
};
use crate::tables::TablesUpload;
use bytemuck::Zeroable;
use skyglow_core::fast::sky::FastSky;
use skyglow_core::render::{
    Cancel, Evaluator, Image, PreparedRenderer, Progress, RenderError, Rendered, never_cancelled,
    no_progress,
};
use skyglow_core::{Camera, Method, Sky};
use std::collections::HashMap;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::Instant;

/// Which part of which image to render: the core's [`Frame`] (a window of a larger, virtual
/// image, so that a zoomed view renders only what it shows).
pub use skyglow_core::Frame;

/// `frame` in the shader's 32-bit layout, or why it cannot be rendered.
fn gpu_frame(frame: Frame) -> Result<GpuFrame, GpuError> {
    let bad = |m: String| Err(GpuError::InvalidFrame(m));
    if frame.width == 0 || frame.height == 0 {
        return bad(format!("{}x{} has no pixels", frame.width, frame.height));
    }
    if frame.x0 + frame.width > frame.virtual_width
        || frame.y0 + frame.height > frame.virtual_height
    {
        return bad(format!(
            "the window {}x{} at ({}, {}) does not fit in the {}x{} image",
            frame.width,
            frame.height,
            frame.x0,
            frame.y0,
            frame.virtual_width,
            frame.virtual_height
        ));
    }
    let to_u32 = |v: usize| u32::try_from(v).ok();
    match (
        to_u32(frame.virtual_width),
        to_u32(frame.virtual_height),
        to_u32(frame.x0),
        to_u32(frame.y0),
        to_u32(frame.width),
        to_u32(frame.height),
        frame.width.checked_mul(frame.height).and_then(to_u32),
    ) {
        (Some(vw), Some(vh), Some(x0), Some(y0), Some(w), Some(h), Some(_)) => Ok(GpuFrame {
            virtual_width: vw,
            virtual_height: vh,
            x0,
            y0,
            width: w,
            height: h,
            tile_first_pixel: 0,
            tile_pixels: 0,
        }),
        _ => bad(format!(
            "{}x{} is too large for 32-bit pixel indices",
            frame.virtual_width, frame.virtual_height
        )),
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
    items_per_pixel: u32,
    key: PipelineKey,
    /// The fast method's tables, when the sky was prepared with them: the passes' parameters
    /// (`band_count` set per tile).
    tables: Option<GpuTablesParams>,
    /// Which upload this is (counted by the renderer), so that a [`GpuPrepared`] sharing the
    /// renderer knows whether its sky is the one on the GPU.
    upload: u64,
}

/// What a pipeline is specialised to: the method tag and the column rule's node count.
type PipelineKey = (u32, u32);

/// The two passes of one specialisation.
#[derive(Debug)]
struct Passes {
    items: wgpu::ComputePipeline,
    pixels: wgpu::ComputePipeline,
}

/// The GPU renderer. Build it once per context; it keeps its pipelines and buffers.
#[derive(Debug)]
pub struct GpuRenderer {
    ctx: GpuContext,
    layout: wgpu::BindGroupLayout,
    module: ShaderModuleSource,
    /// The pipelines built so far, by specialisation.
    pipelines: HashMap<PipelineKey, Passes>,
    params: wgpu::Buffer,
    gauss_legendre: wgpu::Buffer,
    cities: Option<Grown>,
    items: Option<Grown>,
    output: Option<Grown>,
    readback: Option<Grown>,
    bind_group: Option<wgpu::BindGroup>,
    /// The table passes' bind group (group 1) and its buffers.
    tables_layout: wgpu::BindGroupLayout,
    /// The table passes built so far, by column rule and entry point (each built when a sky
    /// first needs it: the band's only for skies with fields).
    table_pipelines: HashMap<(u32, &'static str), wgpu::ComputePipeline>,
    tables_params: wgpu::Buffer,
    tables_data: Option<Grown>,
    band_pixels: Option<Grown>,
    band_items: Option<Grown>,
    band_sums: Option<Grown>,
    tables_bind_group: Option<wgpu::BindGroup>,
    /// The horizon band of the last frame rendered with fields: its pixels, row-major.
    band_cache: Option<(Frame, Vec<u32>)>,
    timestamps: Option<Timestamps>,
    prepared: Option<Prepared>,
    uploads: u64,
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
        let layout = group_layout(device, "render");
        let params = uniform_buffer::<RenderParams>(device, "render params");
        let tables_layout = group_layout(device, "fast tables");
        let tables_params = uniform_buffer::<GpuTablesParams>(device, "fast tables params");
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
            module: render_module(),
            pipelines: HashMap::new(),
            params,
            gauss_legendre: gauss_legendre_buffer(ctx),
            cities: None,
            items: None,
            output: None,
            readback: None,
            bind_group: None,
            tables_layout,
            table_pipelines: HashMap::new(),
            tables_params,
            tables_data: None,
            band_pixels: None,
            band_items: None,
            band_sums: None,
            tables_bind_group: None,
            band_cache: None,
            timestamps,
            prepared: None,
            uploads: 0,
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
    /// sky are then rendered by [`GpuRenderer::render_frame`]; `fast` integrates every pixel with
    /// its direct rule ([`GpuRenderer::prepare_tables`] renders it from its tables).
    pub fn prepare(&mut self, sky: &Sky, method: &Method) -> Result<(), GpuError> {
        let gpu_method = GpuMethod::new(method)?;
        let cities: Vec<GpuCity> = sky
            .cities
            .iter()
            .zip(&sky.simulated)
            .filter(|(_, on)| **on)
            .map(|(c, _)| GpuCity::from(c))
            .collect();
        let count = cities.len();
        self.upload(cities, count, gpu_method, None)
    }

    /// Upload `sky` for `method` as the CPU would render frames of `sky_pixels` sky pixels
    /// (`skyglow_core::render::Evaluator::for_pixels`): `fast` from its tables (built here, on the
    /// CPU) when the CPU would tabulate, else every method per pixel. Returns the integrand
    /// evaluations spent building the tables.
    pub fn prepare_for_pixels(
        &mut self,
        sky: &Sky,
        method: &Method,
        sky_pixels: usize,
    ) -> Result<u64, GpuError> {
        match Evaluator::for_pixels(Arc::new(sky.clone()), method, sky_pixels) {
            Evaluator::Tables(fast) => {
                self.prepare_tables(sky, &fast)?;
                Ok(fast.build_evaluations())
            }
            Evaluator::Direct(..) => self.prepare(sky, method).map(|()| 0),
            Evaluator::Edited(_) => unreachable!("Evaluator::for_pixels builds no edit"),
        }
    }

    /// Upload `sky` with the fast method's tables and fields `fast` (built on the CPU for that
    /// sky, as `skyglow_core::render::Evaluator::new` builds them): frames are then the CPU's
    /// `FastSky::luminance` on the GPU, the same lookups and the same fallbacks to the direct rule.
    pub fn prepare_tables(&mut self, sky: &Sky, fast: &FastSky) -> Result<(), GpuError> {
        let upload = TablesUpload::new(sky, fast, self.binding_limit())?;
        let params = GpuTablesParams {
            table_directory: upload.table_directory,
            item_first: upload.item_first,
            faint_order: upload.faint_order,
            faint_count: upload.faint_count,
            field_directory: upload.field_directory,
            field_count: upload.field_count,
            members: upload.members,
            member_count: upload.member_count,
            band_count: 0,
            faint_of_peak: skyglow_core::fast::tables::FAINT_OF_PEAK as f32,
            share: upload.share,
            pad0: 0,
        };
        let words = if upload.words.is_empty() {
            vec![0]
        } else {
            upload.words
        };
        let ctx = self.ctx.clone();
        ctx.scoped("uploading the fast method's tables", || {
            if Self::grow(
                ctx.device(),
                &mut self.tables_data,
                4 * words.len() as u64,
                "fast tables",
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            ) {
                self.tables_bind_group = None;
            }
            if let Some(buffer) = &self.tables_data {
                ctx.queue()
                    .write_buffer(&buffer.buffer, 0, bytemuck::cast_slice(&words));
            }
            Ok(())
        })?;
        let item_cities = upload.item_cities as usize;
        self.upload(upload.cities, item_cities, upload.method, Some(params))
    }

    /// Upload `cities` (the first `item_cities` of them items of every pixel) for `gpu_method`,
    /// with the table passes' parameters when the sky has tables.
    fn upload(
        &mut self,
        cities: Vec<GpuCity>,
        item_cities: usize,
        gpu_method: GpuMethod,
        tables: Option<GpuTablesParams>,
    ) -> Result<(), GpuError> {
        // Curved columns are specialised to one rule (its loops then unroll): every curved city
        // must share it. Flat cities do not use it.
        let mut rule: Option<(u32, f32)> = None;
        for c in cities
            .iter()
            .filter(|c| c.optics.earth == crate::layout::tag::EARTH_CURVED)
        {
            let this = (c.optics.column_nodes, c.optics.column_max_efolds);
            match rule {
                None => rule = Some(this),
                Some(r) if r != this => {
                    return Err(UnsupportedMethod::Setting(format!(
                        "cities with different column rules ({} and {} nodes, {} and {} e-folds)",
                        r.0, this.0, r.1, this.1
                    ))
                    .into());
                }
                Some(_) => {}
            }
        }
        let reference = skyglow_model::extinction::ColumnRule::REFERENCE;
        let (nodes, max_efolds) =
            rule.unwrap_or((reference.nodes as u32, reference.max_efolds as f32));
        if !(1..=crate::layout::GAUSS_LEGENDRE_MAX_ORDER).contains(&nodes) {
            return Err(UnsupportedMethod::Setting(format!(
                "column rule with {nodes} nodes is outside the GPU's Gauss–Legendre table"
            ))
            .into());
        }
        let _ = max_efolds; // a runtime value of the optics; only the node count is specialised
        let key = (gpu_method.kind, nodes);
        let items_per_pixel = cities[..item_cities]
            .iter()
            .map(|c| u64::from(crate::twin::city_item_count(c, &gpu_method)))
            .sum::<u64>();
        let items_per_pixel = u32::try_from(items_per_pixel).map_err(|_| {
            GpuError::InvalidFrame(format!("{items_per_pixel} line integrals per pixel"))
        })?;
        let [nodes_override] = column_overrides(nodes);
        let constants = [(METHOD_KIND_OVERRIDE, f64::from(key.0)), nodes_override];
        let build = |entry: &'static str, layouts: &[&wgpu::BindGroupLayout]| {
            let mut module = self.module.clone();
            module.entry_points = vec![entry];
            build_pipeline(&self.ctx, &module, layouts, &constants)
        };
        match tables {
            None if !self.pipelines.contains_key(&key) => {
                let passes = Passes {
                    items: build(RENDER_ITEMS_ENTRY, &[&self.layout])?,
                    pixels: build(RENDER_PIXELS_ENTRY, &[&self.layout])?,
                };
                self.pipelines.insert(key, passes);
            }
            None => {}
            Some(t) => {
                // The first four passes are the horizon band's, used only with fields.
                let needed = if t.field_count > 0 { 0 } else { 4 };
                let layouts = [&self.layout, &self.tables_layout];
                for entry in &FAST_TABLE_ENTRIES[needed..] {
                    if let std::collections::hash_map::Entry::Vacant(slot) =
                        self.table_pipelines.entry((nodes, *entry))
                    {
                        slot.insert(build(entry, &layouts)?);
                    }
                }
            }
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
        self.uploads += 1;
        self.prepared = Some(Prepared {
            method: gpu_method,
            city_count: item_cities as u32,
            items_per_pixel,
            key,
            tables,
            upload: self.uploads,
        });
        Ok(())
    }

    /// Render `frame` of the prepared sky: the GPU's render loop, tile by tile.
    /// `progress(rows done, rows)` is called after each tile; `cancelled` is asked before each
    /// tile, and `Ok(None)` returned when it says so.
    pub fn render_frame(
        &mut self,
        frame: &Frame,
        progress: &dyn Fn(usize, usize),
        cancelled: &dyn Fn() -> bool,
    ) -> Result<Option<(Rendered, GpuTiming)>, GpuError> {
        let started = Instant::now();
        let prepared = self.prepared.ok_or(GpuError::NotPrepared)?;
        let mut gpu_frame = gpu_frame(*frame)?;
        let pixel_bytes = std::mem::size_of::<GpuPixel>() as u64;
        let item_size = std::mem::size_of::<GpuItem>() as u64;
        let item_bytes = u64::from(prepared.items_per_pixel) * item_size;
        let per_pixel = pixel_bytes.max(item_bytes);
        let limit = self.binding_limit();
        if per_pixel > limit {
            return Err(GpuError::BufferTooLarge {
                what: format!(
                    "the {} line integrals of one pixel",
                    prepared.items_per_pixel
                ),
                bytes: per_pixel,
                limit,
            });
        }
        let total_pixels = gpu_frame.width * gpu_frame.height;
        let by_items = u64::from(u32::MAX) / u64::from(prepared.items_per_pixel.max(1));
        let tile_pixels = (limit / per_pixel)
            .min(u64::from(self.options.max_tile_pixels.max(1)))
            .min(u64::from(total_pixels))
            .min(by_items)
            .max(1) as u32;
        let tile_item_bytes = (u64::from(tile_pixels) * item_bytes).max(item_size);
        let tile_pixel_bytes = u64::from(tile_pixels) * pixel_bytes;
        // A field's horizon band: its pixels (decided by the core's f64 directions, as the CPU
        // decides them), and how many of them one tile may hold (each holds every town's light).
        let band = match prepared.tables {
            Some(t) if t.field_count > 0 => self.band_of(frame),
            _ => Vec::new(),
        };
        let towns = prepared.tables.map_or(0, |t| u64::from(t.member_count));
        let max_band = if towns == 0 {
            u64::from(u32::MAX)
        } else {
            limit / (towns * item_size)
        };
        if !band.is_empty() && max_band == 0 {
            return Err(GpuError::BufferTooLarge {
                what: format!("the {towns} towns of one horizon pixel"),
                bytes: towns * item_size,
                limit,
            });
        }

        let ctx = self.ctx.clone();
        let device = ctx.device().clone();
        ctx.scoped("allocating the frame's buffers", || {
            let grew_items = Self::grow(
                &device,
                &mut self.items,
                tile_item_bytes,
                "items",
                wgpu::BufferUsages::STORAGE,
            );
            let grew_pixels = Self::grow(
                &device,
                &mut self.output,
                tile_pixel_bytes,
                "pixels",
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            );
            Self::grow(
                &device,
                &mut self.readback,
                tile_pixel_bytes,
                "pixels readback",
                wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            );
            if grew_items || grew_pixels {
                self.bind_group = None;
            }
            if let Some(t) = prepared.tables {
                let band_tile = (band.len() as u64).min(max_band).max(1);
                let grew = [
                    Self::grow(
                        &device,
                        &mut self.band_pixels,
                        4 * band_tile,
                        "band pixels",
                        wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
                    ),
                    Self::grow(
                        &device,
                        &mut self.band_items,
                        (band_tile * towns * item_size).max(item_size),
                        "band items",
                        wgpu::BufferUsages::STORAGE,
                    ),
                    Self::grow(
                        &device,
                        &mut self.band_sums,
                        band_tile * u64::from(t.field_count + 1) * item_size,
                        "band sums",
                        wgpu::BufferUsages::STORAGE,
                    ),
                ];
                if grew.contains(&true) {
                    self.tables_bind_group = None;
                }
            }
            Ok(())
        })?;
        let (Some(cities), Some(items), Some(output), Some(readback)) =
            (&self.cities, &self.items, &self.output, &self.readback)
        else {
            return Err(GpuError::NotPrepared);
        };
        if self.bind_group.is_none() {
            let entries = [
                self.params.as_entire_binding(),
                cities.buffer.as_entire_binding(),
                self.gauss_legendre.as_entire_binding(),
                items.buffer.as_entire_binding(),
                output.buffer.as_entire_binding(),
            ];
            self.bind_group = Some(bind_group(&device, &self.layout, "render", entries));
        }
        if prepared.tables.is_some() && self.tables_bind_group.is_none() {
            let (Some(data), Some(band_pixels), Some(band_items), Some(band_sums)) = (
                &self.tables_data,
                &self.band_pixels,
                &self.band_items,
                &self.band_sums,
            ) else {
                return Err(GpuError::NotPrepared);
            };
            let entries = [
                self.tables_params.as_entire_binding(),
                data.buffer.as_entire_binding(),
                band_pixels.buffer.as_entire_binding(),
                band_items.buffer.as_entire_binding(),
                band_sums.buffer.as_entire_binding(),
            ];
            self.tables_bind_group = Some(bind_group(
                &device,
                &self.tables_layout,
                "fast tables",
                entries,
            ));
        }
        let Some(bind_group) = &self.bind_group else {
            return Err(GpuError::NotPrepared);
        };
        let passes = self.pipelines.get(&prepared.key);
        let table_passes = match prepared.tables {
            Some(_) => Some((
                FAST_TABLE_ENTRIES.map(|e| self.table_pipelines.get(&(prepared.key.1, e))),
                self.tables_bind_group
                    .as_ref()
                    .ok_or(GpuError::NotPrepared)?,
            )),
            None if passes.is_none() => return Err(GpuError::NotPrepared),
            None => None,
        };

        let (w, h) = (gpu_frame.width as usize, gpu_frame.height as usize);
        let mut luminance = vec![0f32; w * h];
        let mut in_sky = vec![false; w * h];
        let mut evaluations = 0u64;
        let mut incomplete_pixels = 0usize;
        let mut gpu_seconds = 0.0;
        let mut tiles = 0u32;
        let mut first = 0u32;
        let mut band_next = 0usize;
        while first < total_pixels {
            if cancelled() {
                return Ok(None);
            }
            let mut pixels = tile_pixels.min(total_pixels - first);
            // The band pixels of this tile, at most `max_band` of them (the tile ends before the
            // first one past that).
            let band_end = band.partition_point(|&p| p < first + pixels);
            if (band_end - band_next) as u64 > max_band {
                pixels = band[band_next + max_band as usize] - first;
            }
            let band_end = band.partition_point(|&p| p < first + pixels);
            let tile_band: Vec<u32> = band[band_next..band_end]
                .iter()
                .map(|&p| p - first)
                .collect();
            band_next = band_end;
            gpu_frame.tile_first_pixel = first;
            gpu_frame.tile_pixels = pixels;
            let params = RenderParams {
                frame: gpu_frame,
                camera: GpuCamera::from(&frame.camera),
                method: prepared.method,
                city_count: prepared.city_count,
                items_per_pixel: prepared.items_per_pixel,
                pad0: 0,
                pad1: 0,
            };
            let bytes = u64::from(pixels) * pixel_bytes;
            let tile_started = Instant::now();
            let (data, stamps) = ctx.scoped("rendering a tile", || {
                ctx.queue()
                    .write_buffer(&self.params, 0, bytemuck::bytes_of(&params));
                let item_groups = workgroups(&ctx, pixels * prepared.items_per_pixel)?;
                let pixel_groups = workgroups(&ctx, pixels)?;
                // The table passes, each with its invocation count.
                let mut table_dispatches = Vec::new();
                if let (Some(mut t), Some((pipelines, _))) = (prepared.tables, table_passes) {
                    t.band_count = tile_band.len() as u32;
                    ctx.queue()
                        .write_buffer(&self.tables_params, 0, bytemuck::bytes_of(&t));
                    if let (false, Some(b)) = (tile_band.is_empty(), &self.band_pixels) {
                        ctx.queue()
                            .write_buffer(&b.buffer, 0, bytemuck::cast_slice(&tile_band));
                    }
                    let band_items = t.band_count * t.member_count;
                    let counts = [
                        band_items,
                        t.band_count * t.field_count,
                        band_items,
                        t.band_count,
                        pixels * prepared.items_per_pixel,
                        pixels,
                        pixels * prepared.items_per_pixel,
                        pixels,
                    ];
                    for (pipeline, count) in pipelines.iter().zip(counts) {
                        if count > 0 {
                            let pipeline = pipeline.ok_or(GpuError::NotPrepared)?;
                            table_dispatches.push((pipeline, workgroups(&ctx, count)?));
                        }
                    }
                }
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
                    pass.set_bind_group(0, bind_group, &[]);
                    match table_passes {
                        Some((_, tables_group)) => {
                            pass.set_bind_group(1, tables_group, &[]);
                            for (pipeline, groups) in &table_dispatches {
                                pass.set_pipeline(pipeline);
                                pass.dispatch_workgroups(groups.0, groups.1, 1);
                            }
                        }
                        None => {
                            if let Some(passes) = passes {
                                pass.set_pipeline(&passes.items);
                                pass.dispatch_workgroups(item_groups.0, item_groups.1, 1);
                                pass.set_pipeline(&passes.pixels);
                                pass.dispatch_workgroups(pixel_groups.0, pixel_groups.1, 1);
                            }
                        }
                    }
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
            let start = first as usize;
            for (i, p) in out.iter().enumerate() {
                luminance[start + i] = p.luminance_cd_m2;
                in_sky[start + i] = p.in_sky != 0;
                evaluations += u64::from(p.evaluations);
                incomplete_pixels += usize::from(p.incomplete != 0);
            }
            first += pixels;
            tiles += 1;
            progress((first as usize).div_ceil(w.max(1)).min(h), h);
        }
        if incomplete_pixels > 0 {
            return Err(GpuError::IncompleteLines {
                pixels: incomplete_pixels,
                adapter: self.ctx.summary().label(),
            });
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

    /// The pixels of `frame` (row-major indices) in a field's horizon band: below
    /// `aggregate::HORIZON_BAND_RAD` by the core's f64 direction, where the CPU's
    /// `TownField::luminance_integral` takes each town from the kernel. Kept for the next frame
    /// of the same window (the viewer's edits of a city keep the camera).
    fn band_of(&mut self, frame: &Frame) -> Vec<u32> {
        use rayon::prelude::*;
        if let Some((f, band)) = &self.band_cache
            && f == frame
        {
            return band.clone();
        }
        let band: Vec<u32> = (0..frame.height)
            .into_par_iter()
            .flat_map_iter(|y| {
                (0..frame.width).filter_map(move |x| {
                    let dir = frame.direction(x, y)?;
                    let elevation = std::f64::consts::FRAC_PI_2 - dir.zenith_rad;
                    (elevation < skyglow_core::fast::field::HORIZON_BAND_RAD)
                        .then_some((y * frame.width + x) as u32)
                })
            })
            .collect();
        self.band_cache = Some((*frame, band.clone()));
        band
    }

    /// [`GpuRenderer::render_frame`] to the end, never cancelled.
    pub fn render_to_end(
        &mut self,
        frame: &Frame,
        progress: &dyn Fn(usize, usize),
    ) -> Result<(Rendered, GpuTiming), GpuError> {
        self.render_frame(frame, progress, &never_cancelled)?
            .ok_or_else(|| GpuError::InvalidFrame("the render was cancelled".to_string()))
    }

    /// Render `sky` through `camera` at width × height with `method` on the GPU, with the frame's
    /// GPU time and the adapter's label: the image of `skyglow_core::render::render` within the
    /// f32 parity tolerances (`fast`: its direct rule).
    pub fn render_timed(
        &mut self,
        sky: &Sky,
        camera: &Camera,
        width: usize,
        height: usize,
        method: &Method,
    ) -> Result<(Rendered, GpuTiming), GpuError> {
        self.prepare(sky, method)?;
        self.render_to_end(&Frame::whole(*camera, width, height), &no_progress)
    }
}

/// The bind group of `layout` with `entries` at bindings 0, 1, ...
fn bind_group<const N: usize>(
    device: &wgpu::Device,
    layout: &wgpu::BindGroupLayout,
    label: &str,
    entries: [wgpu::BindingResource; N],
) -> wgpu::BindGroup {
    let entries: Vec<wgpu::BindGroupEntry> = entries
        .into_iter()
        .enumerate()
        .map(|(i, resource)| wgpu::BindGroupEntry {
            binding: i as u32,
            resource,
        })
        .collect();
    device.create_bind_group(&wgpu::BindGroupDescriptor {
        label: Some(label),
        layout,
        entries: &entries,
    })
}

/// A bind group of the render's shape (both groups have it): a uniform, two read-only storage
/// buffers and two read-write ones.
fn group_layout(device: &wgpu::Device, label: &str) -> wgpu::BindGroupLayout {
    device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
        label: Some(label),
        entries: &[
            layout_entry(0, BufferKind::Uniform),
            layout_entry(1, BufferKind::Read),
            layout_entry(2, BufferKind::Read),
            layout_entry(3, BufferKind::ReadWrite),
            layout_entry(4, BufferKind::ReadWrite),
        ],
    })
}

/// A uniform buffer of one `T`, written before each dispatch.
fn uniform_buffer<T>(device: &wgpu::Device, label: &str) -> wgpu::Buffer {
    device.create_buffer(&wgpu::BufferDescriptor {
        label: Some(label),
        size: std::mem::size_of::<T>() as u64,
        usage: wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// A sky prepared for one method on a GPU renderer that may be shared (the viewer keeps one
/// renderer, and its compiled pipelines, across every scene edit): the GPU's
/// [`PreparedRenderer`]. A render uploads its sky again when the renderer was prepared for
/// another one since.
pub struct GpuPrepared {
    renderer: Arc<Mutex<GpuRenderer>>,
    sky: Arc<Sky>,
    method: Method,
    /// The fast method's tables, when it renders from them.
    tables: Option<Arc<FastSky>>,
    upload: AtomicU64,
}

impl std::fmt::Debug for GpuPrepared {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("GpuPrepared")
            .field("method", &self.method)
            .field("tables", &self.tables.is_some())
            .field("upload", &self.upload)
            .finish_non_exhaustive()
    }
}

fn lock(renderer: &Mutex<GpuRenderer>) -> Result<MutexGuard<'_, GpuRenderer>, GpuError> {
    renderer.lock().map_err(|_| GpuError::RendererPoisoned)
}

impl GpuPrepared {
    /// `sky` uploaded to `renderer` for `method`; an error when the method has no GPU version.
    pub fn new(
        renderer: &Arc<Mutex<GpuRenderer>>,
        sky: Arc<Sky>,
        method: &Method,
    ) -> Result<GpuPrepared, GpuError> {
        let upload = {
            let mut r = lock(renderer)?;
            r.prepare(&sky, method)?;
            r.prepared.map_or(0, |p| p.upload)
        };
        Ok(GpuPrepared {
            renderer: renderer.clone(),
            sky,
            method: method.clone(),
            tables: None,
            upload: AtomicU64::new(upload),
        })
    }

    /// `sky` uploaded to `renderer` with the fast method's tables `fast` (built for that sky):
    /// its frames are looked up there ([`GpuRenderer::prepare_tables`]).
    pub fn with_tables(
        renderer: &Arc<Mutex<GpuRenderer>>,
        sky: Arc<Sky>,
        fast: Arc<FastSky>,
    ) -> Result<GpuPrepared, GpuError> {
        let upload = {
            let mut r = lock(renderer)?;
            r.prepare_tables(&sky, &fast)?;
            r.prepared.map_or(0, |p| p.upload)
        };
        Ok(GpuPrepared {
            renderer: renderer.clone(),
            sky,
            method: fast.direct_method().clone(),
            tables: Some(fast),
            upload: AtomicU64::new(upload),
        })
    }

    /// [`GpuRenderer::render_frame`] of this sky, with the frame's GPU timing.
    pub fn render_frame(
        &self,
        frame: &Frame,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Option<(Rendered, GpuTiming)>, GpuError> {
        let mut r = lock(&self.renderer)?;
        if r.prepared.map(|p| p.upload) != Some(self.upload.load(Ordering::SeqCst)) {
            match &self.tables {
                Some(fast) => r.prepare_tables(&self.sky, fast)?,
                None => r.prepare(&self.sky, &self.method)?,
            }
            let upload = r.prepared.map_or(0, |p| p.upload);
            self.upload.store(upload, Ordering::SeqCst);
        }
        r.render_frame(frame, progress, cancel)
    }
}

impl PreparedRenderer for GpuPrepared {
    fn describe(&self) -> String {
        match self.tables {
            Some(_) => "gpu tables",
            None => "gpu",
        }
        .to_string()
    }

    fn setup_evaluations(&self) -> u64 {
        self.tables.as_ref().map_or(0, |t| t.build_evaluations())
    }

    fn estimated_error(&self) -> Option<f64> {
        self.tables.as_ref().map(|t| t.estimated_error())
    }

    fn render(
        &self,
        frame: &Frame,
        progress: Progress,
        cancel: Cancel,
    ) -> Result<Rendered, RenderError> {
        match self.render_frame(frame, progress, cancel) {
            Ok(Some((rendered, _timing))) => Ok(rendered),
            Ok(None) => Err(RenderError::Cancelled),
            Err(e) => Err(RenderError::Failed(e.to_string())),
        }
    }
}
