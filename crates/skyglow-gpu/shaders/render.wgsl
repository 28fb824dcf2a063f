// The render kernel: one invocation per pixel of a tile of a window of the (virtual) image.

@group(0) @binding(0) var<uniform> params: RenderParams;
@group(0) @binding(1) var<storage, read> cities: array<GpuCity>;
@group(0) @binding(2) var<storage, read> gauss_legendre: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> pixels: array<GpuPixel>;

// The method this pipeline is specialised to: the other samplers are dead code for the driver.
override METHOD_KIND: u32 = 0u;

@compute @workgroup_size(WORKGROUP_SIZE)
fn render_main(@builtin(global_invocation_id) id: vec3<u32>,
               @builtin(num_workgroups) groups: vec3<u32>) {
    let frame = params.frame;
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if frame.width == 0u || index >= frame.width * frame.tile_rows {
        return;
    }
    let x = index % frame.width;
    let y = frame.tile_row + index / frame.width;
    var m = params.method;
    m.kind = METHOD_KIND;
    pixels[index] = render_pixel(params.camera, m, frame.x0 + x, frame.y0 + y,
                                 frame.virtual_width, frame.virtual_height, params.city_count);
}
