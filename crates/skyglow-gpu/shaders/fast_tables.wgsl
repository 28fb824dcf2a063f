// The fast method from its tables (core: tables.rs FastSky, aggregate.rs TownField): the tables
// and fields the CPU built, in one buffer of words (src/tables.rs), looked up with the CPU's
// warps and weights. Where the CPU evaluates a city directly (its direct zone, the first rows
// above the horizon, a bypassed table, a city without a table, a faint city the budget does not
// cover, a field's towns with the largest error bounds in the horizon band) the pass runs the
// direct rule for it.
//
// Passes of a tile, in order (one compute pass): with fields and band pixels, band_light_main
// (each band pixel's towns from the interpolated kernel, with their bounds), band_select_main (the
// bound above which a field's towns are evaluated directly), band_direct_main (those towns by the direct rule),
// band_sum_main (each band pixel's fields); then fast_items_main (each item from its table, or
// directly), fast_faint_main (which faint cities the budget does not cover), fast_redo_main (those
// directly) and fast_pixels_main (the sums).

@group(1) @binding(0) var<uniform> tparams: GpuTablesParams;
@group(1) @binding(1) var<storage, read> tdata: array<u32>;
@group(1) @binding(2) var<storage, read> band_pixels: array<u32>;
@group(1) @binding(3) var<storage, read_write> band_items: array<GpuItem>;
@group(1) @binding(4) var<storage, read_write> band_sums: array<GpuItem>;

// Twin of twin::tables_f32: word i of the tables buffer read as an f32.
fn tables_f32(i: u32) -> f32 {
    return bitcast<f32>(tdata[i]);
}

// Twin of twin::warp_forward (core: tables::Warp::forward).
fn warp_forward(fine_rad: f32, coarse_rad: f32, angle: f32) -> f32 {
    return asinh_f32(angle / fine_rad) + angle / coarse_rad;
}

// Twin of twin::catmull_rom (core: tables::catmull_rom).
fn catmull_rom(t: f32) -> vec4<f32> {
    let t2 = t * t;
    let t3 = t2 * t;
    return 0.5 * vec4<f32>(-t3 + 2.0 * t2 - t, 3.0 * t3 - 5.0 * t2 + 2.0,
                           -3.0 * t3 + 4.0 * t2 + t, t3 - t2);
}

// Twin of twin::edge_elevation (core: tables::edge_elevation); tan_chi < 0: no edge.
fn edge_elevation(tan_chi: f32, beta: f32) -> f32 {
    if tan_chi < 0.0 {
        return 0.0;
    }
    return atan(max(-cos(beta) * tan_chi, 0.0));
}

// Twin of twin::table_edge (core: tables::table_edge).
fn table_edge(tan_chi: f32, beta: f32) -> f32 {
    if tan_chi < 0.0 {
        return 0.0;
    }
    let x = -cos(beta);
    var ramp = 0.0;
    if x <= 0.0 {
        ramp = 0.0;
    } else if x < 2.0 * EDGE_ROUNDING {
        ramp = x * x / (4.0 * EDGE_ROUNDING);
    } else {
        ramp = x - EDGE_ROUNDING;
    }
    return atan(ramp * tan_chi);
}

// Twin of twin::city_table_interpolate (core: CityTable::interpolate): ln(b + floor) of the table
// at header h, at (beta >= 0, elevation above the table's edge).
fn city_table_interpolate(h: u32, beta: f32, elevation: f32) -> f32 {
    let columns = tdata[h + TABLE_COLUMNS];
    let rows = tdata[h + TABLE_ROWS];
    let fx = warp_forward(tables_f32(h + TABLE_WARP_FINE), tables_f32(h + TABLE_WARP_COARSE), beta)
        / tables_f32(h + TABLE_STEP_BETA) + 1.0;
    let fy = warp_forward(tables_f32(h + TABLE_ELEVATION_WARP_FINE),
                          tables_f32(h + TABLE_ELEVATION_WARP_COARSE), elevation)
        / tables_f32(h + TABLE_STEP_ELEVATION) + 1.0;
    let ix = u32(clamp(floor(fx), 1.0, f32(columns - 3u)));
    let iy = u32(clamp(floor(fy), 1.0, f32(rows - 3u)));
    let wx = catmull_rom(clamp(fx - f32(ix), 0.0, 1.0));
    let wy = catmull_rom(clamp(fy - f32(iy), 0.0, 1.0));
    let values = tdata[h + TABLE_VALUES];
    var sum = 0.0;
    for (var b = 0u; b < 4u; b++) {
        let row = values + (iy - 1u + b) * columns + ix - 1u;
        let line = wx.x * tables_f32(row) + wx.y * tables_f32(row + 1u)
            + wx.z * tables_f32(row + 2u) + wx.w * tables_f32(row + 3u);
        sum += wy[b] * line;
    }
    return sum;
}

// Twin of twin::city_table_lookup (core: CityTable::lookup): (1, b in cd km^-2) from the table at
// header h in direction (zenith, azimuth), or (0, 0) where the city is evaluated directly.
fn city_table_lookup(h: u32, zenith: f32, azimuth: f32) -> vec2<f32> {
    let direct = vec2<f32>(0.0, 0.0);
    if tdata[h + TABLE_BYPASS] != 0u {
        return direct;
    }
    let beta = abs(wrap_angle(azimuth - tables_f32(h + TABLE_AZIMUTH)));
    let elevation = clamp(FRAC_PI_2 - zenith, 0.0, FRAC_PI_2);
    let cos_direct = tables_f32(h + TABLE_COS_DIRECT);
    if cos_direct <= 1.0 {
        let ce = cos(elevation);
        let v = vec3<f32>(ce * cos(beta), ce * sin(beta), sin(elevation));
        let d = vec3<f32>(tables_f32(h + TABLE_DIRECTION), tables_f32(h + TABLE_DIRECTION + 1u),
                          tables_f32(h + TABLE_DIRECTION + 2u));
        if v.x * d.x + v.y * d.y + v.z * d.z > cos_direct {
            return direct;
        }
    }
    let tan_chi = tables_f32(h + TABLE_EDGE_TAN_CHI);
    let above_edge = elevation - edge_elevation(tan_chi, beta);
    let above_table_edge = elevation - table_edge(tan_chi, beta);
    if above_edge < 0.0 {
        return vec2<f32>(1.0, 0.0);
    }
    let low_top = tables_f32(h + TABLE_LOW_TOP);
    if low_top >= 0.0 && above_edge < low_top && beta < tables_f32(h + TABLE_LOW_BETA) {
        return direct;
    }
    if above_edge < tables_f32(h + TABLE_FIRST_ELEVATION) {
        return direct;
    }
    let ln_b = city_table_interpolate(h, beta, above_table_edge);
    return vec2<f32>(1.0, max(exp(ln_b) - tables_f32(h + TABLE_FLOOR), 0.0));
}

// Twin of twin::kernel_row_position (core: Kernel::row_position): the fractional row of the
// field at header f for an elevation.
fn kernel_row_position(f: u32, elevation: f32) -> f32 {
    return warp_forward(tables_f32(f + FIELD_ELEVATION_WARP_FINE),
                        tables_f32(f + FIELD_ELEVATION_WARP_COARSE),
                        clamp(elevation, 0.0, FRAC_PI_2))
        / tables_f32(f + FIELD_STEP_ELEVATION) + 1.0;
}

// Twin of twin::kernel_ring_column (core: Kernel::ring_ln): ln(T + floor) of the ring at
// ring-table entry `entry` in column `column` at `elevation` (the column's rows start at its edge).
fn kernel_ring_column(f: u32, entry: u32, column: u32, elevation: f32) -> f32 {
    let rows = tdata[f + FIELD_KERNEL_ROWS];
    let columns = tdata[f + FIELD_KERNEL_COLUMNS];
    let values = tdata[entry + 2u];
    let edge = tables_f32(tdata[entry + 3u] + column);
    let y = kernel_row_position(f, elevation - edge);
    let i = u32(clamp(floor(y), 1.0, f32(rows) - 3.0));
    let w = catmull_rom(clamp(y - f32(i), 0.0, 1.0));
    var sum = 0.0;
    for (var a = 0u; a < 4u; a++) {
        sum += w[a] * tables_f32(values + (i - 1u + a) * columns + column);
    }
    return sum;
}

// Twin of twin::kernel_ring_value (core: Kernel::ring_at): T of ring `ring` at (e, beta),
// cd km^-2 (the columns mirrored at 0 and pi: T is even in beta with period 2 pi).
fn kernel_ring_value(f: u32, ring: u32, elevation: f32, beta: f32) -> f32 {
    let columns = tdata[f + FIELD_KERNEL_COLUMNS];
    let entry = tdata[f + FIELD_RING_TABLE] + FIELD_RING_WORDS * ring;
    let b = abs(wrap_angle(beta));
    let x = warp_forward(tables_f32(f + FIELD_AZIMUTH_WARP_FINE),
                         tables_f32(f + FIELD_AZIMUTH_WARP_COARSE), b)
        / tables_f32(f + FIELD_STEP_AZIMUTH);
    let i = i32(clamp(floor(x), 0.0, f32(columns) - 2.0));
    let w = catmull_rom(clamp(x - f32(i), 0.0, 1.0));
    let last = i32(columns) - 1;
    var ln = 0.0;
    for (var a = 0; a < 4; a++) {
        var j = i - 1 + a;
        if j < 0 {
            j = -j;
        }
        if j > last {
            j = 2 * last - j;
        }
        ln += w[a] * kernel_ring_column(f, entry, u32(j), elevation);
    }
    return max(exp(ln) - tables_f32(entry + 1u), 0.0);
}

// Twin of twin::kernel_value (core: Kernel::ring_weights and Kernel::value): T of a unit city at
// distance_km, (e, beta), from the four rings around it, cd km^-2.
fn kernel_value(f: u32, distance_km: f32, elevation: f32, beta: f32) -> f32 {
    let ring_count = tdata[f + FIELD_RING_COUNT];
    let table = tdata[f + FIELD_RING_TABLE];
    let x = (log(distance_km) - tables_f32(f + FIELD_LN_DISTANCE0)) / tables_f32(f + FIELD_RING_STEP);
    let k = u32(clamp(floor(x), 1.0, f32(ring_count) - 3.0));
    let t = x - f32(k);
    let l = vec4<f32>(-t * (t - 1.0) * (t - 2.0) / 6.0, (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
                      -(t + 1.0) * t * (t - 2.0) / 2.0, (t + 1.0) * t * (t - 1.0) / 6.0);
    var sum = 0.0;
    for (var a = 0u; a < 4u; a++) {
        let ring = k - 1u + a;
        let ratio = tables_f32(table + FIELD_RING_WORDS * ring) / distance_km;
        sum += l[a] * ratio * ratio * kernel_ring_value(f, ring, elevation, beta);
    }
    return max(sum, 0.0);
}

// Twin of twin::kernel_ring_linear (core: Kernel::ring_at_linear): T of ring `ring` at (e, beta)
// by bilinear interpolation of ln(T + floor) on the cell around it (each column's rows from its
// edge), cd km^-2.
fn kernel_ring_linear(f: u32, ring: u32, elevation: f32, beta: f32) -> f32 {
    let rows = tdata[f + FIELD_KERNEL_ROWS];
    let columns = tdata[f + FIELD_KERNEL_COLUMNS];
    let entry = tdata[f + FIELD_RING_TABLE] + FIELD_RING_WORDS * ring;
    let values = tdata[entry + 2u];
    let edges = tdata[entry + 3u];
    let x = warp_forward(tables_f32(f + FIELD_AZIMUTH_WARP_FINE),
                         tables_f32(f + FIELD_AZIMUTH_WARP_COARSE), abs(wrap_angle(beta)))
        / tables_f32(f + FIELD_STEP_AZIMUTH);
    let j = u32(clamp(floor(x), 0.0, f32(columns) - 2.0));
    let tx = clamp(x - f32(j), 0.0, 1.0);
    var along_rows = vec2<f32>(0.0, 0.0);
    for (var c = 0u; c < 2u; c++) {
        let y = kernel_row_position(f, elevation - tables_f32(edges + j + c));
        let i = u32(clamp(floor(y), 1.0, f32(rows) - 3.0));
        let ty = clamp(y - f32(i), 0.0, 1.0);
        let r0 = values + i * columns + j + c;
        along_rows[c] = (1.0 - ty) * tables_f32(r0) + ty * tables_f32(r0 + columns);
    }
    let ln = (1.0 - tx) * along_rows.x + tx * along_rows.y;
    return max(exp(ln) - tables_f32(entry + 1u), 0.0);
}

// Twin of twin::kernel_value_and_spread (core: Kernel::value_and_spread): T of a unit city at
// distance_km, (e, beta), and its spread (the difference from the linear interpolation).
fn kernel_value_and_spread(f: u32, distance_km: f32, elevation: f32, beta: f32) -> vec2<f32> {
    let cubic = kernel_value(f, distance_km, elevation, beta);
    let ring_count = tdata[f + FIELD_RING_COUNT];
    let table = tdata[f + FIELD_RING_TABLE];
    let x = (log(distance_km) - tables_f32(f + FIELD_LN_DISTANCE0)) / tables_f32(f + FIELD_RING_STEP);
    let k = u32(clamp(floor(x), 1.0, f32(ring_count) - 3.0));
    let t = clamp(x - f32(k), 0.0, 1.0);
    let r0 = tables_f32(table + FIELD_RING_WORDS * k) / distance_km;
    let r1 = tables_f32(table + FIELD_RING_WORDS * (k + 1u)) / distance_km;
    let linear = (1.0 - t) * r0 * r0 * kernel_ring_linear(f, k, elevation, beta)
        + t * r1 * r1 * kernel_ring_linear(f, k + 1u, elevation, beta);
    return vec2<f32>(cubic, abs(cubic - linear));
}

// Twin of twin::field_periodic (core: aggregate::periodic): row `row` of the field at header f,
// interpolated at azimuth phi.
fn field_periodic(f: u32, row: u32, phi: f32) -> f32 {
    let entry = tdata[f + FIELD_ROW_TABLE] + 2u * row;
    let offset = tdata[entry];
    let n = i32(tdata[entry + 1u]);
    let p = rem_euclid_tau(phi) / TAU * f32(n);
    let i = floor(p);
    let w = catmull_rom(p - i);
    var sum = 0.0;
    for (var a = 0; a < 4; a++) {
        let j = ((i32(i) - 1 + a) % n + n) % n;
        sum += w[a] * tables_f32(offset + u32(j));
    }
    return sum;
}

// Twin of twin::field_value (core: TownField::value): the field at header f from its rows
// (above its horizon band, or in it where its band is by rows), cd km^-2.
fn field_value(f: u32, zenith: f32, azimuth: f32) -> f32 {
    let rows = tdata[f + FIELD_ROWS];
    let factor = f32(tdata[f + FIELD_ROW_FACTOR]);
    let y = (kernel_row_position(f, FRAC_PI_2 - zenith) - 1.0) * factor + 1.0;
    let i = u32(clamp(floor(y), 1.0, f32(rows) - 3.0));
    let w = catmull_rom(clamp(y - f32(i), 0.0, 1.0));
    var ln = 0.0;
    for (var a = 0u; a < 4u; a++) {
        ln += w[a] * field_periodic(f, i - 1u + a, azimuth);
    }
    return max(exp(ln) - tables_f32(f + FIELD_FLOOR), 0.0);
}

// Twin of twin::band_slot: the place of tile pixel `pixel` in the sorted band list, or
// tparams.band_count when it is not in the band.
fn band_slot(pixel: u32) -> u32 {
    var lo = 0u;
    var hi = tparams.band_count;
    while lo < hi {
        let mid = (lo + hi) / 2u;
        if band_pixels[mid] < pixel {
            lo = mid + 1u;
        } else {
            hi = mid;
        }
    }
    if lo < tparams.band_count && band_pixels[lo] == pixel {
        return lo;
    }
    return tparams.band_count;
}

// Twin of twin::fast_table_item (core: the table branch of FastSky::luminance for one item): item
// `item` of the city in slot c, from its table (item 0 carries it) or by the direct rule.
fn fast_table_item(c: u32, zenith: f32, azimuth: f32, item: u32, m: GpuMethod) -> GpuItem {
    let city = cities[c];
    let h = tdata[tparams.table_directory + c];
    if h != NO_TABLE {
        let t = city_table_lookup(h, zenith, azimuth);
        if t.x > 0.0 {
            if item != 0u {
                return GpuItem(0.0, 0u, 0u, ITEM_TABLE);
            }
            let faint = t.y < tparams.faint_of_peak * tables_f32(h + TABLE_OPEN_PEAK);
            return GpuItem(t.y, 0u, 0u, select(ITEM_TABLE, ITEM_FAINT, faint));
        }
    }
    let r = city_item(city, zenith, wrap_angle(azimuth - city.azimuth_rad), item, m);
    return GpuItem(r.value, r.evaluations, r.incomplete, ITEM_DIRECT);
}

// Twin of twin::fast_item_city: the slot and the item within it of item `item` of a pixel.
fn fast_item_city(item: u32, m: GpuMethod) -> vec2<u32> {
    var rest = item;
    for (var c = 0u; c < params.city_count; c++) {
        let count = city_item_count(cities[c], m);
        if rest < count {
            return vec2<u32>(c, rest);
        }
        rest -= count;
    }
    return vec2<u32>(params.city_count, 0u);
}

// Twin of twin::tile_pixel_direction: the direction of a tile's pixel.
fn tile_pixel_direction(pixel: u32) -> PixelDirection {
    let xy = render_tile_pixel(params.frame, pixel);
    return camera_direction(params.camera, xy.x, xy.y, params.frame.virtual_width,
                            params.frame.virtual_height);
}

// Twin of twin::member_light (core: the band's interpolated light in
// TownField::luminance_integral): member k's output times its kernel value, its error bound (the
// field's spread factor times its spread plus its band noise times its light) and its field.
fn member_light(k: u32, zenith: f32, azimuth: f32) -> vec3<f32> {
    let w = tparams.members + MEMBER_WORDS * k;
    let field = tdata[w + 3u];
    let f = tdata[tparams.field_directory + field];
    let ts = kernel_value_and_spread(f, tables_f32(w + 2u), FRAC_PI_2 - zenith,
                                     azimuth - tables_f32(w + 1u));
    let scale = tables_f32(w);
    let bound = scale * (tables_f32(f + FIELD_BAND_SPREAD_FACTOR) * ts.y
                         + tables_f32(f + FIELD_BAND_NOISE) * ts.x);
    return vec3<f32>(scale * ts.x, bound, f32(field));
}

// A band item carries its town's error bound in pad0 (f32 bits) until band_direct_main replaces
// it: band_sum_main reads only value, evaluations and incomplete.
@compute @workgroup_size(WORKGROUP_SIZE)
fn band_light_main(@builtin(global_invocation_id) id: vec3<u32>,
                   @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    let members = tparams.member_count;
    if index >= tparams.band_count * members {
        return;
    }
    let dir = tile_pixel_direction(band_pixels[index / members]);
    var town = vec3<f32>(0.0);
    if dir.in_sky {
        town = member_light(index % members, dir.zenith, dir.azimuth);
    }
    band_items[index] = GpuItem(town.x, 0u, 0u, bitcast<u32>(town.y));
}

// Twin of twin::band_threshold (core: the loop of TownField::luminance_integral that evaluates
// the towns with the largest error bounds until the rest fit the share): the bound at and above
// which a field's towns are evaluated directly, by bisection on the sum of the bounds below it,
// with the sum of the interpolated lights for the CPU's running total (a town's direct value is
// within its bound of its interpolated one, so the two differ only in a town at the threshold).
// Its `incomplete` is 1 when the loops stopped short (lavapipe stops an invocation's loops after
// 65535 iterations in all: 24 passes over more than about 2,700 towns).
fn band_threshold(slot: u32, field: u32) -> GpuItem {
    let members = tparams.member_count;
    let f = tdata[tparams.field_directory + field];
    var total = 0.0;
    var largest = 0.0;
    var done = 0u;
    for (var k = 0u; k < members; k++) {
        done += 1u;
        if tdata[tparams.members + MEMBER_WORDS * k + 3u] != field {
            continue;
        }
        let it = band_items[slot * members + k];
        total += it.value;
        largest = max(largest, bitcast<f32>(it.pad0));
    }
    if total <= 0.0 {
        return GpuItem(HUGE_BOUND, 0u, select(1u, 0u, done == members), 0u);
    }
    let allowed = tables_f32(f + FIELD_BAND_SHARE) * max(total, tables_f32(f + FIELD_BAND_FLOOR));
    var lo = 0.0;
    var hi = largest * 1.000001;
    for (var step = 0u; step < BAND_BISECTIONS; step++) {
        let mid = 0.5 * (lo + hi);
        var below = 0.0;
        for (var k = 0u; k < members; k++) {
            done += 1u;
            if tdata[tparams.members + MEMBER_WORDS * k + 3u] != field {
                continue;
            }
            let bound = bitcast<f32>(band_items[slot * members + k].pad0);
            if bound < mid {
                below += bound;
            }
        }
        if below <= allowed {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let complete = done == members * (BAND_BISECTIONS + 1u);
    return GpuItem(max(lo, 1e-30), 0u, select(1u, 0u, complete), 0u);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn band_select_main(@builtin(global_invocation_id) id: vec3<u32>,
                    @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    let fields = tparams.field_count;
    if index >= tparams.band_count * fields {
        return;
    }
    let slot = index / fields;
    let field = index % fields;
    band_sums[slot * (fields + 1u) + field] = band_threshold(slot, field);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn band_direct_main(@builtin(global_invocation_id) id: vec3<u32>,
                    @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    let members = tparams.member_count;
    if index >= tparams.band_count * members {
        return;
    }
    let slot = index / members;
    let k = index % members;
    let w = tparams.members + MEMBER_WORDS * k;
    let field = tdata[w + 3u];
    let bound = bitcast<f32>(band_items[index].pad0);
    if bound < band_sums[slot * (tparams.field_count + 1u) + field].value {
        return;
    }
    let dir = tile_pixel_direction(band_pixels[slot]);
    let f = tdata[tparams.field_directory + field];
    var unit = cities[tdata[f + FIELD_TEMPLATE]];
    unit.distance_km = tables_f32(w + 2u);
    let r = city_item(unit, dir.zenith, wrap_angle(dir.azimuth - tables_f32(w + 1u)), 0u,
                      params.method);
    band_items[index] = GpuItem(tables_f32(w) * max(r.value, 0.0), r.evaluations, r.incomplete,
                                ITEM_DIRECT);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn band_sum_main(@builtin(global_invocation_id) id: vec3<u32>,
                 @builtin(num_workgroups) groups: vec3<u32>) {
    let slot = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if slot >= tparams.band_count {
        return;
    }
    let members = tparams.member_count;
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var incomplete = 0u;
    for (var k = 0u; k < members; k++) {
        let it = band_items[slot * members + k];
        kahan_add(&total, it.value);
        evaluations = saturating_add(evaluations, it.evaluations);
        incomplete += it.incomplete;
    }
    // A threshold whose loops stopped short makes the pixel incomplete too.
    for (var field = 0u; field < tparams.field_count; field++) {
        incomplete += band_sums[slot * (tparams.field_count + 1u) + field].incomplete;
    }
    band_sums[slot * (tparams.field_count + 1u) + tparams.field_count] =
        GpuItem(total.sum, evaluations, incomplete, 0u);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn fast_items_main(@builtin(global_invocation_id) id: vec3<u32>,
                   @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    let per_pixel = params.items_per_pixel;
    if per_pixel == 0u || index >= params.frame.tile_pixels * per_pixel {
        return;
    }
    let dir = tile_pixel_direction(index / per_pixel);
    if !dir.in_sky {
        items[index] = GpuItem(0.0, 0u, 0u, ITEM_TABLE);
        return;
    }
    let at = fast_item_city(index % per_pixel, params.method);
    items[index] = fast_table_item(at.x, dir.zenith, dir.azimuth, at.y, params.method);
}

// Twin of twin::fields_value: the fields' light in a pixel (cd km^-2), with the evaluations and
// incomplete lines of its horizon band: where the pixel is in the band, the band's sums of the
// fields that sum each town plus the rows of those whose band is by rows; else each field's rows.
fn fields_value(pixel: u32, zenith: f32, azimuth: f32) -> GpuItem {
    let slot = band_slot(pixel);
    let in_band = slot < tparams.band_count;
    var result = GpuItem(0.0, 0u, 0u, 0u);
    if in_band {
        result = band_sums[slot * (tparams.field_count + 1u) + tparams.field_count];
    }
    for (var k = 0u; k < tparams.field_count; k++) {
        let f = tdata[tparams.field_directory + k];
        if !in_band || tdata[f + FIELD_BAND_BY_ROWS] != 0u {
            result.value += field_value(f, zenith, azimuth);
        }
    }
    return result;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn fast_faint_main(@builtin(global_invocation_id) id: vec3<u32>,
                   @builtin(num_workgroups) groups: vec3<u32>) {
    let pixel = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if pixel >= params.frame.tile_pixels || tparams.faint_count == 0u {
        return;
    }
    let dir = tile_pixel_direction(pixel);
    if !dir.in_sky {
        return;
    }
    let base = pixel * params.items_per_pixel;
    // The pixel's total and the faint cities' bounds, as FastSky::luminance has them before its
    // faint loop.
    var total = fields_value(pixel, dir.zenith, dir.azimuth).value;
    for (var k = 0u; k < params.items_per_pixel; k++) {
        total += items[base + k].value;
    }
    var remaining = 0.0;
    for (var k = 0u; k < tparams.faint_count; k++) {
        let c = tdata[tparams.faint_order + k];
        if items[base + tdata[tparams.item_first + c]].pad0 == ITEM_FAINT {
            remaining += faint_bound(c);
        }
    }
    for (var k = 0u; k < tparams.faint_count; k++) {
        let c = tdata[tparams.faint_order + k];
        let first = base + tdata[tparams.item_first + c];
        if items[first].pad0 != ITEM_FAINT {
            continue;
        }
        if remaining <= tparams.share * max(total - remaining, 0.0) {
            break;
        }
        for (var i = 0u; i < city_item_count(cities[c], params.method); i++) {
            items[first + i].pad0 = ITEM_REDO;
        }
        remaining -= faint_bound(c);
    }
}

// Twin of twin::faint_bound (core: CityTable::faint_bound): the faint band's bound of the city in
// slot c, cd km^-2.
fn faint_bound(c: u32) -> f32 {
    let h = tdata[tparams.table_directory + c];
    return tables_f32(h + TABLE_FAINT_BOUND);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn fast_redo_main(@builtin(global_invocation_id) id: vec3<u32>,
                  @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    let per_pixel = params.items_per_pixel;
    if per_pixel == 0u || index >= params.frame.tile_pixels * per_pixel
        || items[index].pad0 != ITEM_REDO {
        return;
    }
    let dir = tile_pixel_direction(index / per_pixel);
    let at = fast_item_city(index % per_pixel, params.method);
    let city = cities[at.x];
    let r = city_item(city, dir.zenith, wrap_angle(dir.azimuth - city.azimuth_rad), at.y,
                      params.method);
    items[index] = GpuItem(r.value, r.evaluations, r.incomplete, ITEM_DIRECT);
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn fast_pixels_main(@builtin(global_invocation_id) id: vec3<u32>,
                    @builtin(num_workgroups) groups: vec3<u32>) {
    let pixel = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if pixel >= params.frame.tile_pixels {
        return;
    }
    let dir = tile_pixel_direction(pixel);
    if !dir.in_sky {
        pixels[pixel] = GpuPixel(0.0, 0u, 0u, 0u);
        return;
    }
    let fields = fields_value(pixel, dir.zenith, dir.azimuth);
    var total = KahanSum(fields.value, 0.0);
    var evaluations = fields.evaluations;
    var incomplete = fields.incomplete;
    let base = pixel * params.items_per_pixel;
    for (var k = 0u; k < params.items_per_pixel; k++) {
        let it = items[base + k];
        kahan_add(&total, it.value);
        evaluations = saturating_add(evaluations, it.evaluations);
        incomplete += it.incomplete;
    }
    pixels[pixel] = GpuPixel(max(total.sum, 0.0) * CD_M2_PER_CD_KM2, evaluations, 1u, incomplete);
}
