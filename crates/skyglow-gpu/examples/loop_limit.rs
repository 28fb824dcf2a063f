//! Probe: how many loop iterations one shader invocation may run on this adapter. Mesa's software
//! drivers (lavapipe, llvmpipe) stop every loop after 65535 iterations in all per invocation (a
//! limiter shared by all loops of the shader); loops with a constant trip count and no `break`
//! are unrolled and do not count. The renderer is built around this (see the README).
//!
//! `cargo run --release -p skyglow-gpu --example loop_limit`

use skyglow_gpu::GpuContext;
use wgpu::util::DeviceExt;

const SOURCE: &str = r#"
@group(0) @binding(0) var<storage, read_write> out: array<u32>;
override INNER: u32 = 12u;
@compute @workgroup_size(1)
fn main() {
    var n = 0u;
    for (var i = 0u; i < 200000u; i++) { n += 1u; }
    out[0] = n;
    // 20000 runtime iterations, each with an inner loop of a constant trip count.
    var m = 0u;
    for (var i = 0u; i < 20000u; i++) {
        for (var k = 0u; k < INNER; k++) { m += 1u; }
    }
    out[1] = m;
}"#;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let ctx = GpuContext::global()?;
    let d = ctx.device();
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: Some("loop limit"),
        source: wgpu::ShaderSource::Wgsl(SOURCE.into()),
    });
    let pipeline = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some("loop limit"),
        layout: None,
        module: &module,
        entry_point: Some("main"),
        compilation_options: Default::default(),
        cache: None,
    });
    let buffer = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: &[0u8; 8],
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    });
    let readback = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 8,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bind_group = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &pipeline.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buffer.as_entire_binding(),
        }],
    });
    let mut encoder = d.create_command_encoder(&Default::default());
    {
        let mut pass = encoder.begin_compute_pass(&Default::default());
        pass.set_pipeline(&pipeline);
        pass.set_bind_group(0, &bind_group, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    encoder.copy_buffer_to_buffer(&buffer, 0, &readback, 0, 8);
    ctx.queue().submit([encoder.finish()]);
    readback.map_async(wgpu::MapMode::Read, .., |_| {});
    d.poll(wgpu::PollType::wait_indefinitely())?;
    let v: Vec<u32> = bytemuck::pod_collect_to_vec(&readback.get_mapped_range(..)?);
    println!(
        "{}: a loop of 200000 iterations ran {}; 20000 x (12 unrollable) ran {} of 240000",
        ctx.summary().label(),
        v[0],
        v[1]
    );
    Ok(())
}
