// The render kernel, in two passes over a tile of a window of the (virtual) image:
// render_items_main evaluates one item (a city's line integral, or one element of a disk city)
// per invocation, render_pixels_main sums each pixel's items. Each invocation does one line
// integral at most: GPUs like the balance, and lavapipe allows 65535 loop iterations per
// invocation.

@group(0) @binding(0) var<uniform> params: RenderParams;
@group(0) @binding(1) var<storage, read> cities: array<GpuCity>;
@group(0) @binding(2) var<storage, read> gauss_legendre: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read_write> items: array<GpuItem>;
@group(0) @binding(4) var<storage, read_write> pixels: array<GpuPixel>;

// Twin of twin::render_tile_pixel: the window pixel of a tile's pixel, in the virtual image.
fn render_tile_pixel(frame: GpuFrame, pixel: u32) -> vec2<u32> {
    let index = frame.tile_first_pixel + pixel;
    return vec2<u32>(frame.x0 + index % frame.width, frame.y0 + index / frame.width);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn render_items_main(@builtin(global_invocation_id) id: vec3<u32>,
                     @builtin(num_workgroups) groups: vec3<u32>) {
    let frame = params.frame;
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    let per_pixel = params.items_per_pixel;
    if per_pixel == 0u || index >= frame.tile_pixels * per_pixel {
        return;
    }
    let pixel = index / per_pixel;
    var item = index % per_pixel;
    let m = params.method;
    let xy = render_tile_pixel(frame, pixel);
    let dir = camera_direction(params.camera, xy.x, xy.y, frame.virtual_width,
                               frame.virtual_height);
    var result = LineResult(0.0, 0u, 0u);
    if dir.in_sky {
        for (var c = 0u; c < params.city_count; c++) {
            let city = cities[c];
            let count = city_item_count(city, m);
            if item < count {
                result = city_item(city, dir.zenith, wrap_angle(dir.azimuth - city.azimuth_rad),
                                   item, m);
                break;
            }
            item -= count;
        }
    }
    items[index] = GpuItem(result.value, result.evaluations, result.incomplete, 0u);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn render_pixels_main(@builtin(global_invocation_id) id: vec3<u32>,
                      @builtin(num_workgroups) groups: vec3<u32>) {
    let frame = params.frame;
    let pixel = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if pixel >= frame.tile_pixels {
        return;
    }
    let xy = render_tile_pixel(frame, pixel);
    let dir = camera_direction(params.camera, xy.x, xy.y, frame.virtual_width,
                               frame.virtual_height);
    if !dir.in_sky {
        pixels[pixel] = GpuPixel(0.0, 0u, 0u, 0u);
        return;
    }
    let m = params.method;
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var incomplete = 0u;
    var next = pixel * params.items_per_pixel;
    for (var c = 0u; c < params.city_count; c++) {
        let count = city_item_count(cities[c], m);
        var city_total = KahanSum(0.0, 0.0);
        for (var k = 0u; k < count; k++) {
            let it = items[next + k];
            kahan_add(&city_total, it.value);
            evaluations = saturating_add(evaluations, it.evaluations);
            incomplete += it.incomplete;
        }
        next += count;
        kahan_add(&total, city_total.sum);
    }
    pixels[pixel] = GpuPixel(total.sum * CD_M2_PER_CD_KM2, evaluations, 1u, incomplete);
}
