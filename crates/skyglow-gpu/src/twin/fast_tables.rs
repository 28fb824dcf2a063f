//! The twin of `shaders/fast_tables.wgsl`: the fast method from its tables. `data` is the tables
//! buffer (`crate::tables::TablesUpload::words`), `p` the passes' parameters.

use super::common::{asinh_f32, rem_euclid_tau, wrap_angle};
use super::render::render_tile_pixel;
use super::sky::{PixelDirection, camera_direction, city_item, city_item_count};
use crate::layout::consts::*;
use crate::layout::{GpuCity, GpuItem, GpuMethod, GpuTablesParams, HUGE_BOUND};
use crate::tables::{MEMBER_WORDS, NO_TABLE, field_word as fw, item_status, table_word as tw};

/// Word `i` of the tables buffer read as an f32.
#[inline]
pub fn tables_f32(data: &[u32], i: u32) -> f32 {
    f32::from_bits(data[i as usize])
}

/// Core: `fast::interp::Warp::forward`.
#[inline]
pub fn warp_forward(fine_rad: f32, coarse_rad: f32, angle: f32) -> f32 {
    asinh_f32(angle / fine_rad) + angle / coarse_rad
}

/// Core: `fast::interp::catmull_rom`.
#[inline]
pub fn catmull_rom(t: f32) -> [f32; 4] {
    let t2 = t * t;
    let t3 = t2 * t;
    [
        0.5 * (-t3 + 2.0 * t2 - t),
        0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
        0.5 * (-3.0 * t3 + 4.0 * t2 + t),
        0.5 * (t3 - t2),
    ]
}

/// Core: `fast::horizon::edge_elevation`; `tan_chi < 0`: no edge.
pub fn edge_elevation(tan_chi: f32, beta: f32) -> f32 {
    if tan_chi < 0.0 {
        return 0.0;
    }
    (-beta.cos() * tan_chi).max(0.0).atan()
}

/// Core: `fast::horizon::table_edge`.
pub fn table_edge(tan_chi: f32, beta: f32) -> f32 {
    if tan_chi < 0.0 {
        return 0.0;
    }
    let rounding = skyglow_core::fast::horizon::EDGE_ROUNDING as f32;
    let x = -beta.cos();
    let ramp = if x <= 0.0 {
        0.0
    } else if x < 2.0 * rounding {
        x * x / (4.0 * rounding)
    } else {
        x - rounding
    };
    (ramp * tan_chi).atan()
}

/// Core: `CityTable::interpolate`, of the table at header `h`.
pub fn city_table_interpolate(data: &[u32], h: u32, beta: f32, elevation: f32) -> f32 {
    let g = |w: u32| tables_f32(data, h + w);
    let columns = data[(h + tw::COLUMNS) as usize];
    let rows = data[(h + tw::ROWS) as usize];
    let fx = warp_forward(g(tw::WARP_FINE), g(tw::WARP_COARSE), beta) / g(tw::STEP_BETA) + 1.0;
    let fy = warp_forward(
        g(tw::ELEVATION_WARP_FINE),
        g(tw::ELEVATION_WARP_COARSE),
        elevation,
    ) / g(tw::STEP_ELEVATION)
        + 1.0;
    let ix = fx.floor().clamp(1.0, (columns - 3) as f32) as u32;
    let iy = fy.floor().clamp(1.0, (rows - 3) as f32) as u32;
    let wx = catmull_rom((fx - ix as f32).clamp(0.0, 1.0));
    let wy = catmull_rom((fy - iy as f32).clamp(0.0, 1.0));
    let values = data[(h + tw::VALUES) as usize];
    let mut sum = 0.0;
    for (b, wyb) in wy.iter().enumerate() {
        let row = values + (iy - 1 + b as u32) * columns + ix - 1;
        let line = wx[0] * tables_f32(data, row)
            + wx[1] * tables_f32(data, row + 1)
            + wx[2] * tables_f32(data, row + 2)
            + wx[3] * tables_f32(data, row + 3);
        sum += wyb * line;
    }
    sum
}

/// Core: `CityTable::lookup`: `[1, b in cd km⁻²]` from the table at header `h`, or `[0, 0]`
/// where the city is evaluated directly.
pub fn city_table_lookup(data: &[u32], h: u32, zenith: f32, azimuth: f32) -> [f32; 2] {
    let g = |w: u32| tables_f32(data, h + w);
    let direct = [0.0, 0.0];
    if data[(h + tw::BYPASS) as usize] != 0 {
        return direct;
    }
    let beta = wrap_angle(azimuth - g(tw::AZIMUTH)).abs();
    let elevation = (FRAC_PI_2 - zenith).clamp(0.0, FRAC_PI_2);
    let cos_direct = g(tw::COS_DIRECT);
    if cos_direct <= 1.0 {
        let ce = elevation.cos();
        let v = [ce * beta.cos(), ce * beta.sin(), elevation.sin()];
        let d = [g(tw::DIRECTION), g(tw::DIRECTION + 1), g(tw::DIRECTION + 2)];
        if v[0] * d[0] + v[1] * d[1] + v[2] * d[2] > cos_direct {
            return direct;
        }
    }
    let tan_chi = g(tw::EDGE_TAN_CHI);
    let above_edge = elevation - edge_elevation(tan_chi, beta);
    let above_table_edge = elevation - table_edge(tan_chi, beta);
    if above_edge < 0.0 {
        return [1.0, 0.0];
    }
    let low_top = g(tw::LOW_TOP);
    if low_top >= 0.0 && above_edge < low_top && beta < g(tw::LOW_BETA) {
        return direct;
    }
    if above_edge < g(tw::FIRST_ELEVATION) {
        return direct;
    }
    let ln_b = city_table_interpolate(data, h, beta, above_table_edge);
    [1.0, (ln_b.exp() - g(tw::FLOOR)).max(0.0)]
}

/// Core: `Kernel::row_position`, of the field at header `f`.
pub fn kernel_row_position(data: &[u32], f: u32, elevation: f32) -> f32 {
    let g = |w: u32| tables_f32(data, f + w);
    warp_forward(
        g(fw::ELEVATION_WARP_FINE),
        g(fw::ELEVATION_WARP_COARSE),
        elevation.clamp(0.0, FRAC_PI_2),
    ) / g(fw::STEP_ELEVATION)
        + 1.0
}

/// Core: `Kernel::row_stencil`: the first row of the kernel's stencil at `elevation` and its
/// weights, of the field at header `f`.
fn kernel_rows(data: &[u32], f: u32, elevation: f32) -> (u32, [f32; 4]) {
    let rows = data[(f + fw::KERNEL_ROWS) as usize];
    let y = kernel_row_position(data, f, elevation);
    let i = y.floor().clamp(1.0, rows as f32 - 3.0) as u32;
    (i, catmull_rom((y - i as f32).clamp(0.0, 1.0)))
}

/// Core: `Kernel::column_stencil`: the four columns (mirrored at 0 and π) around β and their
/// weights, of the field at header `f`.
fn kernel_columns(data: &[u32], f: u32, beta: f32) -> ([u32; 4], [f32; 4]) {
    let g = |w: u32| tables_f32(data, f + w);
    let columns = data[(f + fw::KERNEL_COLUMNS) as usize];
    let b = wrap_angle(beta).abs();
    let x =
        warp_forward(g(fw::AZIMUTH_WARP_FINE), g(fw::AZIMUTH_WARP_COARSE), b) / g(fw::STEP_AZIMUTH);
    let i = x.floor().clamp(0.0, columns as f32 - 2.0) as i32;
    let last = columns as i32 - 1;
    let j = [0, 1, 2, 3].map(|a| {
        let j = (i - 1 + a).abs();
        (if j > last { 2 * last - j } else { j }) as u32
    });
    (j, catmull_rom((x - i as f32).clamp(0.0, 1.0)))
}

/// Core: `Kernel::ring_ln`: ln(T + floor) of the ring at ring-table entry `entry` in column
/// `column` at `elevation` (the column's rows start at its edge).
pub fn kernel_ring_column(data: &[u32], f: u32, entry: u32, column: u32, elevation: f32) -> f32 {
    let columns = data[(f + fw::KERNEL_COLUMNS) as usize];
    let values = data[(entry + 2) as usize];
    let edge = tables_f32(data, data[(entry + 3) as usize] + column);
    let (i, w) = kernel_rows(data, f, elevation - edge);
    let mut sum = 0.0;
    for (a, wa) in w.iter().enumerate() {
        sum += wa * tables_f32(data, values + (i - 1 + a as u32) * columns + column);
    }
    sum
}

/// Core: `Kernel::ring_at`: T of ring `ring` at (e, β), cd km⁻².
pub fn kernel_ring_value(data: &[u32], f: u32, ring: u32, elevation: f32, beta: f32) -> f32 {
    let entry = data[(f + fw::RING_TABLE) as usize] + fw::RING_WORDS * ring;
    let (columns, w) = kernel_columns(data, f, beta);
    let mut ln = 0.0;
    for (a, wa) in w.iter().enumerate() {
        ln += wa * kernel_ring_column(data, f, entry, columns[a], elevation);
    }
    (ln.exp() - tables_f32(data, entry + 1)).max(0.0)
}

/// Core: `Kernel::ring_weights` and `Kernel::value`: T of a unit city at `distance_km`, (e, β).
pub fn kernel_value(data: &[u32], f: u32, distance_km: f32, elevation: f32, beta: f32) -> f32 {
    let ring_count = data[(f + fw::RING_COUNT) as usize];
    let table = data[(f + fw::RING_TABLE) as usize];
    let x = (distance_km.ln() - tables_f32(data, f + fw::LN_DISTANCE0))
        / tables_f32(data, f + fw::RING_STEP);
    let k = x.floor().clamp(1.0, ring_count as f32 - 3.0) as u32;
    let t = x - k as f32;
    let l = [
        -t * (t - 1.0) * (t - 2.0) / 6.0,
        (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
        -(t + 1.0) * t * (t - 2.0) / 2.0,
        (t + 1.0) * t * (t - 1.0) / 6.0,
    ];
    let mut sum = 0.0;
    for (a, la) in l.iter().enumerate() {
        let ring = k - 1 + a as u32;
        let ratio = tables_f32(data, table + fw::RING_WORDS * ring) / distance_km;
        sum += la * ratio * ratio * kernel_ring_value(data, f, ring, elevation, beta);
    }
    sum.max(0.0)
}

/// Core: `aggregate::periodic` on row `row` of the field at header `f`.
pub fn field_periodic(data: &[u32], f: u32, row: u32, phi: f32) -> f32 {
    let entry = data[(f + fw::ROW_TABLE) as usize] + 2 * row;
    let offset = data[entry as usize];
    let n = data[(entry + 1) as usize] as i32;
    let p = rem_euclid_tau(phi) / TAU * n as f32;
    let i = p.floor();
    let w = catmull_rom(p - i);
    let mut sum = 0.0;
    for (a, wa) in w.iter().enumerate() {
        let j = ((i as i32 - 1 + a as i32) % n + n) % n;
        sum += wa * tables_f32(data, offset + j as u32);
    }
    sum
}

/// Core: `TownField::value`: the field at header `f` from its rows (above its horizon band, or
/// in it where its band is by rows), cd km⁻².
pub fn field_value(data: &[u32], f: u32, zenith: f32, azimuth: f32) -> f32 {
    let rows = data[(f + fw::ROWS) as usize];
    let factor = data[(f + fw::ROW_FACTOR) as usize] as f32;
    let y = (kernel_row_position(data, f, FRAC_PI_2 - zenith) - 1.0) * factor + 1.0;
    let i = y.floor().clamp(1.0, rows as f32 - 3.0) as u32;
    let w = catmull_rom((y - i as f32).clamp(0.0, 1.0));
    let mut ln = 0.0;
    for (a, wa) in w.iter().enumerate() {
        ln += wa * field_periodic(data, f, i - 1 + a as u32, azimuth);
    }
    (ln.exp() - tables_f32(data, f + fw::FLOOR)).max(0.0)
}

/// The place of tile pixel `pixel` in the sorted band list, or its length when it is not there.
pub fn band_slot(band_pixels: &[u32], pixel: u32) -> u32 {
    band_pixels
        .binary_search(&pixel)
        .map_or(band_pixels.len() as u32, |i| i as u32)
}

/// The table branch of `FastSky::luminance` for item `item` of the city in slot `c`: from its
/// table (item 0 carries the value, its status [`item_status::FAINT`] in the faint band) or by
/// the direct rule.
#[allow(clippy::too_many_arguments)]
pub fn fast_table_item(
    data: &[u32],
    p: &GpuTablesParams,
    cities: &[GpuCity],
    c: u32,
    zenith: f32,
    azimuth: f32,
    item: u32,
    m: &GpuMethod,
) -> GpuItem {
    let city = &cities[c as usize];
    let h = data[(p.table_directory + c) as usize];
    if h != NO_TABLE {
        let t = city_table_lookup(data, h, zenith, azimuth);
        if t[0] > 0.0 {
            if item != 0 {
                return GpuItem {
                    value: 0.0,
                    evaluations: 0,
                    incomplete: 0,
                    pad0: item_status::TABLE,
                };
            }
            let faint = t[1] < p.faint_of_peak * tables_f32(data, h + tw::OPEN_PEAK);
            return GpuItem {
                value: t[1],
                evaluations: 0,
                incomplete: 0,
                pad0: if faint {
                    item_status::FAINT
                } else {
                    item_status::TABLE
                },
            };
        }
    }
    let r = city_item(
        city,
        zenith,
        wrap_angle(azimuth - city.azimuth_rad),
        item,
        m,
    );
    GpuItem {
        value: r.value,
        evaluations: r.evaluations,
        incomplete: r.incomplete,
        pad0: item_status::DIRECT,
    }
}

/// The slot and the item within it of item `item` of a pixel, over the first `city_count` slots.
pub fn fast_item_city(cities: &[GpuCity], city_count: u32, item: u32, m: &GpuMethod) -> [u32; 2] {
    let mut rest = item;
    for (c, city) in cities.iter().enumerate().take(city_count as usize) {
        let count = city_item_count(city, m);
        if rest < count {
            return [c as u32, rest];
        }
        rest -= count;
    }
    [city_count, 0]
}

/// The direction of a tile's pixel (the render kernel's `render_tile_pixel` then
/// `camera_direction`).
pub fn tile_pixel_direction(params: &crate::layout::RenderParams, pixel: u32) -> PixelDirection {
    let [x, y] = render_tile_pixel(&params.frame, pixel);
    camera_direction(
        &params.camera,
        x,
        y,
        params.frame.virtual_width,
        params.frame.virtual_height,
    )
}

/// Core: `Kernel::ring_at_linear`: T of ring `ring` at (e, β) by bilinear interpolation of
/// ln(T + floor) on the cell around it (each column's rows from its edge), cd km⁻².
pub fn kernel_ring_linear(data: &[u32], f: u32, ring: u32, elevation: f32, beta: f32) -> f32 {
    let g = |w: u32| tables_f32(data, f + w);
    let rows = data[(f + fw::KERNEL_ROWS) as usize];
    let columns = data[(f + fw::KERNEL_COLUMNS) as usize];
    let entry = data[(f + fw::RING_TABLE) as usize] + fw::RING_WORDS * ring;
    let values = data[(entry + 2) as usize];
    let edges = data[(entry + 3) as usize];
    let x = warp_forward(
        g(fw::AZIMUTH_WARP_FINE),
        g(fw::AZIMUTH_WARP_COARSE),
        wrap_angle(beta).abs(),
    ) / g(fw::STEP_AZIMUTH);
    let j = x.floor().clamp(0.0, columns as f32 - 2.0) as u32;
    let tx = (x - j as f32).clamp(0.0, 1.0);
    let along_rows = |c: u32| {
        let y = kernel_row_position(data, f, elevation - tables_f32(data, edges + c));
        let i = y.floor().clamp(1.0, rows as f32 - 3.0) as u32;
        let ty = (y - i as f32).clamp(0.0, 1.0);
        let v = |r: u32| tables_f32(data, values + r * columns + c);
        (1.0 - ty) * v(i) + ty * v(i + 1)
    };
    let ln = (1.0 - tx) * along_rows(j) + tx * along_rows(j + 1);
    (ln.exp() - tables_f32(data, entry + 1)).max(0.0)
}

/// Core: `Kernel::value_and_spread`: T of a unit city at `distance_km`, (e, β), and its spread
/// (the difference from the linear interpolation in d, e and β).
pub fn kernel_value_and_spread(
    data: &[u32],
    f: u32,
    distance_km: f32,
    elevation: f32,
    beta: f32,
) -> [f32; 2] {
    let cubic = kernel_value(data, f, distance_km, elevation, beta);
    let ring_count = data[(f + fw::RING_COUNT) as usize];
    let table = data[(f + fw::RING_TABLE) as usize];
    let x = (distance_km.ln() - tables_f32(data, f + fw::LN_DISTANCE0))
        / tables_f32(data, f + fw::RING_STEP);
    let k = x.floor().clamp(1.0, ring_count as f32 - 3.0) as u32;
    let t = (x - k as f32).clamp(0.0, 1.0);
    let ring = |r: u32| {
        let ratio = tables_f32(data, table + fw::RING_WORDS * r) / distance_km;
        ratio * ratio * kernel_ring_linear(data, f, r, elevation, beta)
    };
    let linear = (1.0 - t) * ring(k) + t * ring(k + 1);
    [cubic, (cubic - linear).abs()]
}

/// Member `k`'s output times its interpolated kernel value in (zenith, azimuth) (core: the
/// band's light in `TownField::luminance_integral`), its error bound there (the field's spread
/// factor times its spread plus its band noise times its light) and its field.
pub fn member_light(
    data: &[u32],
    p: &GpuTablesParams,
    k: u32,
    zenith: f32,
    azimuth: f32,
) -> [f32; 3] {
    let w = p.members + MEMBER_WORDS * k;
    let field = data[(w + 3) as usize];
    let f = data[(p.field_directory + field) as usize];
    let [t, spread] = kernel_value_and_spread(
        data,
        f,
        tables_f32(data, w + 2),
        FRAC_PI_2 - zenith,
        azimuth - tables_f32(data, w + 1),
    );
    let scale = tables_f32(data, w);
    let bound = scale
        * (tables_f32(data, f + fw::BAND_SPREAD_FACTOR) * spread
            + tables_f32(data, f + fw::BAND_NOISE) * t);
    [scale * t, bound, field as f32]
}

/// The error bound at and above which a field's towns in a band pixel are evaluated directly
/// (core: the loop of `TownField::luminance_integral`; see the WGSL's comment), from that pixel's
/// `towns` (light and bound, one per member of every field), as a [`GpuItem`] (its `incomplete`
/// is for the WGSL's loops stopped short, never here).
pub fn band_threshold(
    data: &[u32],
    p: &GpuTablesParams,
    towns: &[[f32; 2]],
    field: u32,
) -> GpuItem {
    let f = data[(p.field_directory + field) as usize];
    let of_field = |k: usize| data[(p.members + MEMBER_WORDS * k as u32 + 3) as usize] == field;
    let item = |value: f32| GpuItem {
        value,
        evaluations: 0,
        incomplete: 0,
        pad0: 0,
    };
    let mut total = 0.0f32;
    let mut largest = 0.0f32;
    for (k, &[light, bound]) in towns.iter().enumerate() {
        if of_field(k) {
            total += light;
            largest = largest.max(bound);
        }
    }
    if total <= 0.0 {
        return item(HUGE_BOUND);
    }
    let allowed =
        tables_f32(data, f + fw::BAND_SHARE) * total.max(tables_f32(data, f + fw::BAND_FLOOR));
    let (mut lo, mut hi) = (0.0f32, largest * 1.000001);
    for _ in 0..crate::tables::BAND_BISECTIONS {
        let mid = 0.5 * (lo + hi);
        let below: f32 = towns
            .iter()
            .enumerate()
            .filter(|&(k, &[_, bound])| of_field(k) && bound < mid)
            .map(|(_, &[_, bound])| bound)
            .sum();
        if below <= allowed {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    item(lo.max(1e-30))
}

/// The fields' light in tile pixel `pixel` (cd km⁻²), with the evaluations and incomplete lines
/// of its horizon band: where the pixel is in the band, the band's sums (`band_sums`,
/// `field_count + 1` per band pixel, the last the sum) of the fields that sum each town, plus the
/// rows of the fields whose band is by rows; else each field's rows.
pub fn fields_value(
    data: &[u32],
    p: &GpuTablesParams,
    band_pixels: &[u32],
    band_sums: &[GpuItem],
    pixel: u32,
    zenith: f32,
    azimuth: f32,
) -> GpuItem {
    let slot = band_slot(&band_pixels[..p.band_count as usize], pixel);
    let in_band = slot < p.band_count;
    let mut result = if in_band {
        band_sums[(slot * (p.field_count + 1) + p.field_count) as usize]
    } else {
        GpuItem {
            value: 0.0,
            evaluations: 0,
            incomplete: 0,
            pad0: 0,
        }
    };
    for k in 0..p.field_count {
        let f = data[(p.field_directory + k) as usize];
        if !in_band || data[(f + fw::BAND_BY_ROWS) as usize] != 0 {
            result.value += field_value(data, f, zenith, azimuth);
        }
    }
    result
}

/// Core: `CityTable::faint_bound` of the city in slot `c`, cd km⁻².
pub fn faint_bound(data: &[u32], p: &GpuTablesParams, c: u32) -> f32 {
    let h = data[(p.table_directory + c) as usize];
    tables_f32(data, h + tw::FAINT_BOUND)
}
