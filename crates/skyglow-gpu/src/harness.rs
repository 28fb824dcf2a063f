//! The leaf-function harness: every mirrored WGSL function evaluated over a table of inputs on
//! the GPU ([`LeafHarness`]) and the same table through the f32 twin on the CPU ([`twin_leaf`]),
//! so that tests can compare them case by case. Each case is 8 f32 in and 16 f32 out; what they
//! mean is listed per [`Leaf`].

use crate::context::GpuContext;
use crate::error::GpuError;
use crate::layout::{GpuCamera, GpuCity, GpuMethod, LeafParams};
use crate::plumbing::{
    BufferKind, build_pipeline, gauss_legendre_buffer, layout_entry, read_mapped, workgroups,
};
pub use crate::shader::Leaf;
use crate::shader::{LEAF_FUNCTION_OVERRIDE, METHOD_KIND_OVERRIDE, leaf_module};
use crate::twin::*;
use bytemuck::Zeroable;
use wgpu::util::DeviceExt;

/// One case: `[a.x, a.y, a.z, a.w, b.x, b.y, b.z, b.w]`.
pub type LeafInput = [f32; 8];
/// One result: four vec4.
pub type LeafOutput = [f32; 16];

fn b(v: bool) -> f32 {
    if v { 1.0 } else { 0.0 }
}

/// The CPU twin of the harness's `leaf_eval`: the same function of the same f32 inputs.
pub fn twin_leaf(
    leaf: Leaf,
    cities: &[GpuCity],
    camera: &GpuCamera,
    method: &GpuMethod,
    input: &LeafInput,
) -> LeafOutput {
    let [ax, ay, az, aw, bx, by, bz, bw] = *input;
    let mut out = [0.0f32; 16];
    let fallback = GpuCity::zeroed();
    let city = if cities.is_empty() {
        &fallback
    } else {
        &cities[(bw as usize).min(cities.len() - 1)]
    };
    let o = &city.optics;
    let mut put = |k: usize, v: [f32; 4]| out[4 * k..4 * k + 4].copy_from_slice(&v);
    match leaf {
        Leaf::Scalars => {
            put(
                0,
                [sinh_f32(ax), cosh_f32(ax), asinh_f32(ax), wrap_angle(ax)],
            );
            put(
                1,
                [
                    rem_euclid_tau(ax),
                    one_minus_exp_ratio(ax),
                    rayleigh_phase(ax),
                    0.0,
                ],
            );
        }
        Leaf::FlatColumn => put(0, [flat_column_km(ax, ay, az, aw), 0.0, 0.0, 0.0]),
        Leaf::CurvedColumn => put(
            0,
            [
                curved_column_km(ax, ay, az, aw, bx, by as u32, bz),
                0.0,
                0.0,
                0.0,
            ],
        ),
        Leaf::Phase => {
            let phase = ay as u32;
            put(
                0,
                [
                    aerosol_phase_value(phase, ax),
                    aerosol_phase_sup_beyond(phase, ax),
                    aerosol_phase_value_deg(phase, az),
                    0.0,
                ],
            );
        }
        Leaf::Emission => put(
            0,
            [
                emission_intensity_cd(o, ax, ay),
                emission_max_intensity_cd(o),
                0.0,
                0.0,
            ],
        ),
        Leaf::SightLine => {
            let line = sight_line_new(ax, ay, az, aw, bx as u32, by);
            let p = sight_line_at(&line, bz);
            put(
                0,
                [
                    line.cos_zenith,
                    line.element_distance_km,
                    line.closest_approach_km,
                    line.miss_distance_km,
                ],
            );
            put(
                1,
                [
                    line.rise_per_km,
                    line.plane_height_km,
                    line.start_km,
                    b(line.visible),
                ],
            );
            put(2, [p.s_km, p.height_km, p.psi, p.cos_psi]);
            put(
                3,
                [
                    p.omega,
                    p.cos_omega,
                    sight_line_height_km(&line, bz),
                    sight_line_distance_at_scattering_angle(&line, by),
                ],
            );
        }
        Leaf::Integrand => {
            let f = line_integrand_new(o, ax, ay, az, aw);
            let u = bx;
            put(
                0,
                [
                    line_integrand_value(o, &f, u),
                    line_integrand_tail_bound(o, &f, by),
                    f.end_km,
                    b(f.end_bounded),
                ],
            );
            let p = sight_line_at(&f.line, u);
            let xq = optics_columns(o, 0.0, p.s_km, p.cos_psi);
            let qo = optics_columns(o, f.line.observer_height_km, u, f.line.cos_zenith);
            put(1, [xq[0], xq[1], qo[0], qo[1]]);
            put(
                2,
                [
                    optics_optical_depth(o, xq[0] + qo[0], xq[1] + qo[1]),
                    optics_double_scattering_factor(o, xq[0], xq[1]),
                    optics_scattering(o, p.height_km, p.omega, p.cos_omega),
                    emission_intensity_cd(o, p.psi, p.cos_psi),
                ],
            );
        }
        Leaf::Breakpoints => {
            let f = line_integrand_new(o, ax, ay, az, aw);
            let bp = line_integrand_breakpoints(o, &f);
            let p = bp.points;
            put(0, [bp.count as f32, p[0], p[1], p[2]]);
            put(1, [p[3], p[4], p[5], p[6]]);
        }
        Leaf::LineIntegral => {
            let f = line_integrand_new(o, ax, ay, az, aw);
            let r = method_line_integral(o, ax, ay, az, aw, method);
            put(
                0,
                [
                    r.value,
                    r.evaluations as f32,
                    paper_range_end(&f, az, method),
                    fast_to_w(&f, bx),
                ],
            );
            put(1, [r.incomplete as f32, 0.0, 0.0, 0.0]);
        }
        Leaf::Disk => {
            let r = disk_integrate_fixed(city, ax, ay, method);
            let near_crossing = disk_crossing(city, ax, ay).is_some();
            let outer = disk_outer(city.distance_km, city.disk_radius_km, ay, ax, near_crossing);
            let chord = disk_chord(city.distance_km, city.disk_radius_km, outer.outside, az);
            let p = outer.points;
            // Four slots of four: the breakpoints after the seventh are not reported (the value
            // covers them).
            put(
                0,
                [
                    r.value,
                    r.evaluations as f32,
                    r.incomplete as f32,
                    b(outer.outside),
                ],
            );
            put(1, [outer.count as f32, p[0], p[1], p[2]]);
            put(2, [p[3], p[4], p[5], p[6]]);
            put(3, chord);
        }
        Leaf::Camera => {
            let d = camera_direction(camera, ax as u32, ay as u32, az as u32, aw as u32);
            put(0, [b(d.in_sky), d.zenith, d.azimuth, 0.0]);
        }
        Leaf::City => {
            let r = prepared_city_integral(city, ax, ay, method);
            put(0, [r.value, r.evaluations as f32, r.incomplete as f32, 0.0]);
        }
        Leaf::Pixel => {
            let p = render_pixel(
                camera, method, ax as u32, ay as u32, az as u32, aw as u32, cities,
            );
            put(
                0,
                [
                    p.luminance_cd_m2,
                    p.evaluations as f32,
                    p.in_sky as f32,
                    0.0,
                ],
            );
        }
        Leaf::Ladder => {
            let f = line_integrand_new(o, ax, ay, az, aw);
            let points = line_integrand_breakpoints(o, &f);
            let first_far = fast_first_far(&f, &points);
            let mut ladder = line_integrand_ladder(&f, &points, first_far, bx);
            // The walked points after the start: [count, first_far, p1..p10, last three, sum].
            let mut walked = [0.0f32; 16];
            let mut count = 1u32;
            let mut sum = ladder.last;
            let mut recent = [0.0f32; 3];
            while !ladder.done {
                if !ladder_next(&mut ladder) {
                    continue;
                }
                if count <= 10 {
                    walked[count as usize + 1] = ladder.last;
                }
                recent = [recent[1], recent[2], ladder.last];
                sum += ladder.last;
                count += 1;
            }
            walked[0] = count as f32;
            walked[1] = first_far;
            walked[12..15].copy_from_slice(&recent);
            walked[15] = sum;
            for k in 0..4 {
                put(
                    k,
                    [
                        walked[4 * k],
                        walked[4 * k + 1],
                        walked[4 * k + 2],
                        walked[4 * k + 3],
                    ],
                );
            }
        }
    }
    out
}

/// The GPU side of the harness: one pipeline per leaf and method (specialised by the
/// `LEAF_FUNCTION` and `METHOD_KIND` override constants, so that each compiles only its own
/// code), built on first use. Column rules are the shaders' defaults (core's reference rule).
#[derive(Debug)]
pub struct LeafHarness {
    ctx: GpuContext,
    pipelines: std::sync::Mutex<std::collections::HashMap<(u32, u32), wgpu::ComputePipeline>>,
    layout: wgpu::BindGroupLayout,
    gauss_legendre: wgpu::Buffer,
}

impl LeafHarness {
    /// Build the harness's pipeline on `ctx`.
    pub fn new(ctx: &GpuContext) -> Result<LeafHarness, GpuError> {
        let layout = ctx
            .device()
            .create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
                label: Some("leaf"),
                entries: &[
                    layout_entry(0, BufferKind::Uniform),
                    layout_entry(1, BufferKind::Read),
                    layout_entry(2, BufferKind::Read),
                    layout_entry(3, BufferKind::Read),
                    layout_entry(4, BufferKind::ReadWrite),
                ],
            });
        Ok(LeafHarness {
            ctx: ctx.clone(),
            pipelines: Default::default(),
            layout,
            gauss_legendre: gauss_legendre_buffer(ctx),
        })
    }

    /// Evaluate `leaf` on the GPU over `inputs`.
    pub fn run(
        &self,
        leaf: Leaf,
        cities: &[GpuCity],
        camera: &GpuCamera,
        method: &GpuMethod,
        inputs: &[LeafInput],
    ) -> Result<Vec<LeafOutput>, GpuError> {
        if inputs.is_empty() {
            return Ok(Vec::new());
        }
        let ctx = &self.ctx;
        let device = ctx.device();
        let count = u32::try_from(inputs.len())
            .map_err(|_| GpuError::InvalidFrame("too many leaf cases".to_string()))?;
        let out_bytes = (inputs.len() * std::mem::size_of::<LeafOutput>()) as u64;
        let limit = ctx.limits().max_storage_buffer_binding_size;
        if out_bytes > limit {
            return Err(GpuError::BufferTooLarge {
                what: format!("{} leaf results", inputs.len()),
                bytes: out_bytes,
                limit,
            });
        }
        let pipeline = {
            let mut cache = self
                .pipelines
                .lock()
                .map_err(|_| GpuError::Readback("the leaf pipeline cache is poisoned".into()))?;
            let key = (leaf as u32, method.kind);
            match cache.get(&key) {
                Some(p) => p.clone(),
                None => {
                    let p = build_pipeline(
                        ctx,
                        &leaf_module(),
                        &[&self.layout],
                        &[
                            (LEAF_FUNCTION_OVERRIDE, f64::from(key.0)),
                            (METHOD_KIND_OVERRIDE, f64::from(key.1)),
                        ],
                    )?;
                    cache.insert(key, p.clone());
                    p
                }
            }
        };
        let bytes = ctx.scoped("running the leaf harness", || {
            let params = LeafParams {
                function: leaf as u32,
                count,
                city_count: cities.len() as u32,
                pad0: 0,
                camera: *camera,
                method: *method,
            };
            let dummy = [GpuCity::zeroed()];
            let city_data: &[GpuCity] = if cities.is_empty() { &dummy } else { cities };
            let init = |label, contents: &[u8], usage| {
                device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some(label),
                    contents,
                    usage,
                })
            };
            let params_buf = init(
                "leaf params",
                bytemuck::bytes_of(&params),
                wgpu::BufferUsages::UNIFORM,
            );
            let cities_buf = init(
                "leaf cities",
                bytemuck::cast_slice(city_data),
                wgpu::BufferUsages::STORAGE,
            );
            let inputs_buf = init(
                "leaf inputs",
                bytemuck::cast_slice(inputs),
                wgpu::BufferUsages::STORAGE,
            );
            let outputs_buf = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("leaf outputs"),
                size: out_bytes,
                usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
                mapped_at_creation: false,
            });
            let readback = device.create_buffer(&wgpu::BufferDescriptor {
                label: Some("leaf readback"),
                size: out_bytes,
                usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
                mapped_at_creation: false,
            });
            let bind_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("leaf"),
                layout: &self.layout,
                entries: &[
                    wgpu::BindGroupEntry {
                        binding: 0,
                        resource: params_buf.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 1,
                        resource: cities_buf.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 2,
                        resource: self.gauss_legendre.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 3,
                        resource: inputs_buf.as_entire_binding(),
                    },
                    wgpu::BindGroupEntry {
                        binding: 4,
                        resource: outputs_buf.as_entire_binding(),
                    },
                ],
            });
            let (gx, gy) = workgroups(ctx, count)?;
            let mut encoder = device.create_command_encoder(&wgpu::CommandEncoderDescriptor {
                label: Some("leaf"),
            });
            {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
                    label: Some("leaf"),
                    timestamp_writes: None,
                });
                pass.set_pipeline(&pipeline);
                pass.set_bind_group(0, &bind_group, &[]);
                pass.dispatch_workgroups(gx, gy, 1);
            }
            encoder.copy_buffer_to_buffer(&outputs_buf, 0, &readback, 0, out_bytes);
            ctx.queue().submit([encoder.finish()]);
            read_mapped(ctx, &readback, out_bytes)
        })?;
        Ok(bytemuck::pod_collect_to_vec(&bytes))
    }
}
