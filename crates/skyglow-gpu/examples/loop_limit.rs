//! Probe: how many loop iterations one invocation may run on this adapter.
use wgpu::util::DeviceExt;
fn main() {
    let ctx = skyglow_gpu::GpuContext::global().unwrap();
    let d = ctx.device();
    let src = r#"
@group(0) @binding(0) var<storage, read_write> out: array<u32>;
@compute @workgroup_size(1)
override INNER: u32 = 12u;
fn inner(x: f32) -> f32 {
    var s = 0.0;
    for (var k = 0u; k < INNER; k++) { s += exp(-x * f32(k)); }
    return s;
}
fn panels(x: f32) -> f32 {
    var s = 0.0;
    var e = 1.0;
    var done = false;
    for (var p = 0u; p < 6u; p++) {
        if !done {
            s += inner(x * e);
            done = s > 1.0e30 || x * e > 0.01;
            e = 2.0 * e + 1.0;
        }
    }
    return s;
}
@compute @workgroup_size(1)
fn main2() {
    var n = 0u;
    var acc = 0.0;
    for (var i = 0u; i < 20000u; i++) { acc += panels(f32(i) * 1e-6); n += 1u; }
    out[0] = n;
    out[1] = u32(acc);
}
@compute @workgroup_size(1)
fn main1() {
    var n = 0u;
    for (var i = 0u; i < 200000u; i++) { n += 1u; }
    out[0] = n;
    out[1] = 0u;
}"#;
    let module = d.create_shader_module(wgpu::ShaderModuleDescriptor {
        label: None,
        source: wgpu::ShaderSource::Wgsl(src.into()),
    });
    let p = d.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: None,
        layout: None,
        module: &module,
        entry_point: Some(std::env::args().nth(1).as_deref().unwrap_or("main2"))
            .map(|s| Box::leak(s.to_string().into_boxed_str()) as &str),
        compilation_options: Default::default(),
        cache: None,
    });
    let buf = d.create_buffer_init(&wgpu::util::BufferInitDescriptor {
        label: None,
        contents: &[0u8; 8],
        usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
    });
    let rb = d.create_buffer(&wgpu::BufferDescriptor {
        label: None,
        size: 8,
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let bg = d.create_bind_group(&wgpu::BindGroupDescriptor {
        label: None,
        layout: &p.get_bind_group_layout(0),
        entries: &[wgpu::BindGroupEntry {
            binding: 0,
            resource: buf.as_entire_binding(),
        }],
    });
    let mut e = d.create_command_encoder(&Default::default());
    {
        let mut pass = e.begin_compute_pass(&Default::default());
        pass.set_pipeline(&p);
        pass.set_bind_group(0, &bg, &[]);
        pass.dispatch_workgroups(1, 1, 1);
    }
    e.copy_buffer_to_buffer(&buf, 0, &rb, 0, 8);
    ctx.queue().submit([e.finish()]);
    rb.map_async(wgpu::MapMode::Read, .., |_| {});
    d.poll(wgpu::PollType::wait_indefinitely()).unwrap();
    let v: Vec<u32> = bytemuck::pod_collect_to_vec(&rb.get_mapped_range(..).unwrap());
    println!(
        "{}: single loop of 200000 ran {}, nested 100x1000 ran {}",
        ctx.summary().label(),
        v[0],
        v[1]
    );
}
