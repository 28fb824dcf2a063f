//! The twin of `shaders/sky.wgsl`: a city's integral (a point, or a disk's elements; core:
//! `disk`), the cameras' directions and one pixel over the cities (core: `sky` and `camera`).

use super::common::{
    KahanSum, LineResult, gauss_legendre_node, kahan_add, rem_euclid_tau, sort_ascending,
    wrap_angle,
};
use super::methods::method_line_integral;
use crate::layout::consts::*;
use crate::layout::{
    DISK_CROSSING_NEAR_RADII, DISK_MAX_BREAKPOINTS, DISK_MAX_PIECES, DISK_RIDGE_LADDER_RATIO,
    DISK_RIDGE_LADDER_STEPS, DISK_RIDGE_MAX_HALF_WIDTH, GpuCamera, GpuCity, GpuMethod, GpuOptics,
    GpuPixel, tag,
};

/// Breakpoints of the disk's outer variable (core: `Disk::outer`): τ outside, α inside.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskOuter {
    /// Whether the observer is outside the disk (the variable is τ).
    pub outside: bool,
    /// The breakpoints, increasing: `points[..count]`.
    pub points: [f32; DISK_MAX_BREAKPOINTS as usize],
    /// How many.
    pub count: u32,
}

/// Twin of `disk::ridge_half_width`.
pub fn disk_ridge_half_width(zenith: f32) -> f32 {
    4.0 * zenith.cos().abs()
}

/// Twin of `disk::ridge_offsets`: the half-width of ladder slot `k` beside a ridge of half-width
/// `ridge` (`disk_ridge_half_width`; slot 0: the ridge's own), or none where core has none;
/// `near_crossing`: the line of sight rises through the disk's ground near it (core:
/// `disk::azimuth_offsets`), where slot 0 is the ridge's or the widest step and every step is kept.
pub fn disk_ridge_offset(ridge: f32, k: u32, near_crossing: bool) -> Option<f32> {
    let width = DISK_RIDGE_MAX_HALF_WIDTH / DISK_RIDGE_LADDER_RATIO.powi(k as i32);
    if near_crossing {
        return Some(if k == 0 {
            ridge.min(DISK_RIDGE_MAX_HALF_WIDTH)
        } else {
            width
        });
    }
    if ridge >= DISK_RIDGE_MAX_HALF_WIDTH {
        return None;
    }
    if k == 0 {
        return Some(ridge);
    }
    (width > ridge).then_some(width)
}

/// The disk's breakpoints sorted in place: WGSL needs a second [`sort_ascending`] for their longer
/// array.
pub fn sort_disk_breakpoints(values: &mut [f32]) {
    sort_ascending(values);
}

/// Twin of `geometry::ground_crossing`: where the line of sight rises through the ground of a city
/// above the observer, [distance, sine of the elevation there], or none.
pub fn ground_crossing(zenith: f32, observer_height_km: f32, o: &GpuOptics) -> Option<[f32; 2]> {
    let a = observer_height_km;
    if a >= 0.0 || zenith > FRAC_PI_2 {
        return None;
    }
    let (sin_z, cos_z) = if zenith >= HORIZON_ZENITH {
        (1.0, 0.0)
    } else {
        zenith.sin_cos()
    };
    let (distance_km, sin_elevation) = if o.earth == tag::EARTH_CURVED {
        let r = o.sphere_radius_km;
        let ra = r + a;
        let q = a * (2.0 * r + a);
        let b = ra * cos_z;
        let u = -q / (b + (b * b - q).sqrt());
        (r * (u * sin_z).atan2(ra + u * cos_z), (u + b) / r)
    } else {
        (-a * sin_z / cos_z, cos_z)
    };
    (distance_km.is_finite() && sin_elevation > 0.0).then_some([distance_km, sin_elevation])
}

/// Twin of `Disk::crossing_near` for `city` (a disk) at (zenith, relative azimuth `beta`).
pub fn disk_crossing(city: &GpuCity, zenith: f32, beta: f32) -> Option<[f32; 2]> {
    let (d, r) = (city.distance_km, city.disk_radius_km);
    ground_crossing(zenith, city.observer_height_km, &city.optics).filter(|c| {
        let rho = c[0];
        let half = (0.5 * beta).sin();
        let from_centre_sq = (rho - d) * (rho - d) + 4.0 * rho * d * half * half;
        from_centre_sq < (DISK_CROSSING_NEAR_RADII * r).powi(2)
    })
}

/// asinh as WGSL computes it here (odd, so that large negative arguments keep their precision).
pub fn asinh_odd(x: f32) -> f32 {
    let m = x.abs();
    (m + (m * m + 1.0).sqrt()).ln().copysign(x)
}

/// Twin of `disk::Radial`: node `j` of radial piece `k` of the chord [ρ1, ρ2] at element azimuth
/// α, [ρ, its weight with the map's derivative], or none for an unused piece.
#[allow(clippy::too_many_arguments)]
pub fn disk_radial_node(
    rho1: f32,
    rho2: f32,
    alpha: f32,
    beta: f32,
    crossing: Option<[f32; 2]>,
    n: u32,
    k: u32,
    j: u32,
) -> Option<[f32; 2]> {
    let plain = (k == 0).then(|| disk_clustered_node(rho1, rho2, n, j));
    let Some([distance_km, sin_elevation]) = crossing else {
        return plain;
    };
    let (sin_d, cos_d) = wrap_angle(beta - alpha).sin_cos();
    if cos_d <= 0.0 {
        return plain;
    }
    // The GPU's elements have the point cities' floor (1 mm, `MIN_MISS_DISTANCE_KM`).
    let centre_km = distance_km * cos_d;
    let near_km = (distance_km * sin_d.abs()).max(MIN_MISS_DISTANCE_KM);
    let beyond_km = near_km / sin_elevation;
    let span = |width: f32| {
        [
            asinh_odd((rho1 - centre_km) / width),
            asinh_odd((rho2 - centre_km) / width),
        ]
    };
    let half = |[a, b]: [f32; 2]| {
        let mid = 0.5 * (a + b);
        if k == 0 { [a, mid] } else { [mid, b] }
    };
    let (width, [a, b]) = if centre_km <= rho1 {
        (beyond_km, half(span(beyond_km)))
    } else if centre_km >= rho2 {
        (near_km, half(span(near_km)))
    } else if k == 0 {
        (near_km, [span(near_km)[0], 0.0])
    } else {
        (beyond_km, [0.0, span(beyond_km)[1]])
    };
    let [s, weight_s] = disk_clustered_node(a, b, n, j);
    Some([
        (centre_km + width * s.sinh()).max(0.0),
        weight_s * width * s.cosh(),
    ])
}

/// How many radial pieces a disk city's chords have: two for a city above the observer (the
/// crossing's, [`disk_radial_node`]), else one.
pub fn disk_radial_pieces(city: &GpuCity) -> u32 {
    if city.observer_height_km < 0.0 { 2 } else { 1 }
}

/// Twin of `Disk::outer`; `near_crossing` as `Disk::crossing_near` found.
pub fn disk_outer(
    centre_distance_km: f32,
    radius_km: f32,
    beta: f32,
    zenith: f32,
    near_crossing: bool,
) -> DiskOuter {
    let (d, r) = (centre_distance_km, radius_km);
    let ridge = disk_ridge_half_width(zenith);
    let mut raw = [0.0f32; DISK_MAX_BREAKPOINTS as usize];
    let mut n = 0usize;
    let mut push = |v: f32, limit: f32| {
        if v.abs() <= limit {
            raw[n] = v;
            n += 1;
        }
    };
    let outside = d >= r;
    if outside {
        push(-FRAC_PI_2, FRAC_PI_2);
        push(0.0, FRAC_PI_2);
        push(FRAC_PI_2, FRAC_PI_2);
        let s = d * beta.sin() / r;
        if beta.cos() > 0.0 && s.abs() < 1.0 {
            let crossing = s.asin();
            push(crossing, FRAC_PI_2);
            let dtau_dalpha = beta.cos() * d / (r * crossing.cos()).max(1e-12);
            for k in 0..=DISK_RIDGE_LADDER_STEPS {
                if let Some(width) = disk_ridge_offset(ridge, k, near_crossing) {
                    push(crossing - width * dtau_dalpha, FRAC_PI_2);
                    push(crossing + width * dtau_dalpha, FRAC_PI_2);
                }
            }
        }
    } else {
        push(-PI, PI);
        push(-FRAC_PI_2, PI);
        push(0.0, PI);
        push(FRAC_PI_2, PI);
        push(PI, PI);
        let b = wrap_angle(beta);
        push(b, PI);
        for k in 0..=DISK_RIDGE_LADDER_STEPS {
            if let Some(width) = disk_ridge_offset(ridge, k, near_crossing) {
                push(b - width, PI);
                push(b + width, PI);
            }
        }
    }
    sort_disk_breakpoints(&mut raw[..n]);
    let mut out = DiskOuter {
        outside,
        points: [0.0; DISK_MAX_BREAKPOINTS as usize],
        count: 0,
    };
    for &v in raw.iter().take(n) {
        if out.count > 0 && out.points[out.count as usize - 1] == v {
            continue;
        }
        out.points[out.count as usize] = v;
        out.count += 1;
    }
    out
}

/// One chord of the disk (core: `Disk::chord`): α, dα/dt, ρ1, ρ2.
pub fn disk_chord(centre_distance_km: f32, radius_km: f32, outside: bool, t: f32) -> [f32; 4] {
    let (d, r) = (centre_distance_km, radius_km);
    if outside {
        let sin_alpha = (r / d) * t.sin();
        let alpha = sin_alpha.clamp(-1.0, 1.0).asin();
        let cos_alpha = alpha.cos();
        let half_chord = r * t.cos();
        let dalpha = if cos_alpha > 0.0 {
            (r / d) * t.cos() / cos_alpha
        } else {
            0.0
        };
        let mid = d * cos_alpha;
        [alpha, dalpha, (mid - half_chord).max(0.0), mid + half_chord]
    } else {
        let (s, c) = t.sin_cos();
        let edge = d * c + (r * r - d * d * s * s).max(0.0).sqrt();
        [t, 1.0, 0.0, edge]
    }
}

/// The element one item integrates (a point city's centre, or one element of a disk city), and
/// its weight.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CityElement {
    /// Whether the item has an element (unused disk slots have none).
    pub in_use: bool,
    /// Ground distance of the element, km.
    pub distance_km: f32,
    /// Relative azimuth of the line of sight against the element, radians.
    pub beta: f32,
    /// The element's weight in the city's integral.
    pub weight: f32,
}

/// Node `i` of the n-point rule on [a, b] after core's clustering map x = a + (b − a)(3s² − 2s³)
/// (core: `disk::clustered`): the point and its weight, the map's derivative included.
pub fn disk_clustered_node(a: f32, b: f32, n: u32, i: u32) -> [f32; 2] {
    let [x, w] = gauss_legendre_node(n, i);
    let span = b - a;
    let s = 0.5 + 0.5 * x;
    [
        a + span * s * s * (3.0 - 2.0 * s),
        0.5 * w * span * 6.0 * s * (1.0 - s),
    ]
}

/// One element of `Disk::integrate_fixed`: piece `p` of the outer variable, its azimuth node `i`,
/// radial piece `k` and radial node `j`, with its whole weight (both clustered rules, dα/dt, ρ and 1/(π R_c²)), so that the
/// disk integral is the plain sum of its weighted elements.
#[allow(clippy::too_many_arguments)]
pub fn disk_element(
    city: &GpuCity,
    beta: f32,
    crossing: Option<[f32; 2]>,
    outer: &DiskOuter,
    [p, i, k, j]: [u32; 4],
    m: &GpuMethod,
) -> CityElement {
    let none = CityElement {
        in_use: false,
        distance_km: 0.0,
        beta: 0.0,
        weight: 0.0,
    };
    if p + 1 >= outer.count {
        return none;
    }
    let (d, r) = (city.distance_km, city.disk_radius_km);
    let (t0, t1) = (outer.points[p as usize], outer.points[p as usize + 1]);
    let [t, weight_t] = disk_clustered_node(t0, t1, m.disk_azimuth_nodes, i);
    let [alpha, dalpha, rho1, rho2] = disk_chord(d, r, outer.outside, t);
    if dalpha == 0.0 || rho2 <= rho1 {
        return none;
    }
    let Some([rho, weight_rho]) =
        disk_radial_node(rho1, rho2, alpha, beta, crossing, m.disk_radial_nodes, k, j)
    else {
        return none;
    };
    CityElement {
        in_use: true,
        distance_km: rho,
        beta: wrap_angle(beta - alpha),
        weight: weight_t * weight_rho * dalpha * rho / (PI * r * r),
    }
}

/// How many items (line integrals) a city takes per pixel: 1 for a point, and for a disk every
/// element of [`DISK_MAX_PIECES`] pieces, used or not, so that items have fixed slots.
pub fn city_item_count(city: &GpuCity, m: &GpuMethod) -> u32 {
    if city.disk_radius_km > 0.0 {
        DISK_MAX_PIECES * m.disk_azimuth_nodes * m.disk_radial_nodes * disk_radial_pieces(city)
    } else {
        1
    }
}

/// The element of item `item` of `city`, at relative azimuth `beta`.
pub fn city_element(
    city: &GpuCity,
    zenith: f32,
    beta: f32,
    item: u32,
    m: &GpuMethod,
) -> CityElement {
    if city.disk_radius_km <= 0.0 {
        return CityElement {
            in_use: item == 0,
            distance_km: city.distance_km,
            beta,
            weight: 1.0,
        };
    }
    let radial_slots = m.disk_radial_nodes * disk_radial_pieces(city);
    let per_piece = m.disk_azimuth_nodes * radial_slots;
    let p = item / per_piece;
    let i = (item % per_piece) / radial_slots;
    let k = (item % radial_slots) / m.disk_radial_nodes;
    let j = item % m.disk_radial_nodes;
    let crossing = disk_crossing(city, zenith, beta);
    let (d, r) = (city.distance_km, city.disk_radius_km);
    let outer = disk_outer(d, r, beta, zenith, crossing.is_some());
    disk_element(city, beta, crossing, &outer, [p, i, k, j], m)
}

/// Item `item` of `city` at (zenith, relative azimuth `beta`): its line integral times its
/// weight. The city's integral is the sum of its items in order.
pub fn city_item(city: &GpuCity, zenith: f32, beta: f32, item: u32, m: &GpuMethod) -> LineResult {
    let e = city_element(city, zenith, beta, item, m);
    if !e.in_use || zenith > FRAC_PI_2 {
        return LineResult::default();
    }
    let line = method_line_integral(
        &city.optics,
        zenith,
        e.beta,
        e.distance_km,
        city.observer_height_km,
        m,
    );
    LineResult {
        value: line.value * e.weight,
        evaluations: line.evaluations,
        incomplete: line.incomplete,
    }
}

/// Twin of `Disk::integrate_fixed` with the element integral of the city's method: the sum of
/// its elements, in the render's order.
pub fn disk_integrate_fixed(city: &GpuCity, zenith: f32, beta: f32, m: &GpuMethod) -> LineResult {
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut incomplete = 0u32;
    for item in 0..city_item_count(city, m) {
        let e = city_item(city, zenith, beta, item, m);
        kahan_add(&mut total, e.value);
        evaluations = saturating_add(evaluations, e.evaluations);
        incomplete += e.incomplete;
    }
    LineResult {
        value: total.sum,
        evaluations,
        incomplete,
    }
}

/// Twin of `PreparedCity::integral`, for a direction above the horizon: the sum of the city's
/// items in order (for a disk, `Disk::integrate_fixed`).
pub fn prepared_city_integral(
    city: &GpuCity,
    zenith: f32,
    azimuth: f32,
    m: &GpuMethod,
) -> LineResult {
    let beta = wrap_angle(azimuth - city.azimuth_rad);
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut incomplete = 0u32;
    for item in 0..city_item_count(city, m) {
        let r = city_item(city, zenith, beta, item, m);
        kahan_add(&mut total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    LineResult {
        value: total.sum,
        evaluations,
        incomplete,
    }
}

/// A pixel's direction (core: `Option<Direction>` from `Camera::direction`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PixelDirection {
    /// Whether the pixel looks at the sky.
    pub in_sky: bool,
    /// Zenith angle, radians.
    pub zenith: f32,
    /// Azimuth, radians clockwise from north, in [0, 2π).
    pub azimuth: f32,
}

/// Twin of `Camera::direction` followed by `Direction::is_above_horizon`, for pixel (x, y) of a
/// width × height image.
pub fn camera_direction(
    cam: &GpuCamera,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
) -> PixelDirection {
    let (w, h) = (width as f32, height as f32);
    let px = x as f32 + 0.5;
    let py = y as f32 + 0.5;
    let none = PixelDirection {
        in_sky: false,
        zenith: 0.0,
        azimuth: 0.0,
    };
    if cam.kind == tag::CAMERA_ALLSKY {
        let radius = 0.5 * w.min(h);
        let ox = px - 0.5 * w;
        let oy = 0.5 * h - py;
        // The disk test on the exact pixel offsets (multiples of 1/2, exact in f32 up to 4096
        // pixels), so that the sky mask is the core's bit for bit.
        if ox * ox + oy * oy > radius * radius {
            return none;
        }
        let (dx, dy) = (ox / radius, oy / radius);
        let r = (dx * dx + dy * dy).sqrt().min(1.0);
        // The centre pixel of an odd image looks at the zenith, where atan2(0, 0) is the
        // driver's choice: the core's is 0.
        let azimuth = if dx == 0.0 && dy == 0.0 {
            0.0
        } else {
            rem_euclid_tau((-dx).atan2(dy))
        };
        PixelDirection {
            in_sky: true,
            zenith: (r * FRAC_PI_2).min(HORIZON_ZENITH),
            azimuth,
        }
    } else if cam.kind == tag::CAMERA_PANORAMA {
        let azimuth = px / w * TAU;
        let top = cam.a_rad;
        let zenith = top + (py / h) * (FRAC_PI_2 - top);
        PixelDirection {
            in_sky: zenith <= FRAC_PI_2,
            zenith,
            azimuth: rem_euclid_tau(azimuth),
        }
    } else {
        let focal = 0.5 * h / (0.5 * cam.c_rad).tan();
        let (sx, sy) = (px - 0.5 * w, 0.5 * h - py);
        let (sin_yaw, cos_yaw) = cam.a_rad.sin_cos();
        let (sin_pitch, cos_pitch) = cam.b_rad.sin_cos();
        let forward = [sin_yaw * cos_pitch, cos_yaw * cos_pitch, sin_pitch];
        let right = [cos_yaw, -sin_yaw, 0.0];
        let up = [-sin_yaw * sin_pitch, -cos_yaw * sin_pitch, cos_pitch];
        let d0 = focal * forward[0] + sx * right[0] + sy * up[0];
        let d1 = focal * forward[1] + sx * right[1] + sy * up[1];
        let d2 = focal * forward[2] + sx * right[2] + sy * up[2];
        if d2 < 0.0 {
            return none;
        }
        // The core's acos(d2/|d|) as atan2, which keeps f32 accuracy near the zenith (and does
        // not depend on a driver's acos).
        PixelDirection {
            in_sky: true,
            zenith: (d0 * d0 + d1 * d1).sqrt().atan2(d2).min(HORIZON_ZENITH),
            azimuth: rem_euclid_tau(d0.atan2(d1)),
        }
    }
}

/// u32 addition that stops at the largest u32.
#[inline]
pub fn saturating_add(a: u32, b: u32) -> u32 {
    a.saturating_add(b)
}

/// One pixel: its direction, luminance (cd/m²) and evaluations, over `cities`, as the render
/// kernel's two passes compute it: every item, then per city and over cities the sums in order
/// (core: the per-pixel body of `render::render_rows`).
pub fn render_pixel(
    cam: &GpuCamera,
    m: &GpuMethod,
    x: u32,
    y: u32,
    width: u32,
    height: u32,
    cities: &[GpuCity],
) -> GpuPixel {
    let dir = camera_direction(cam, x, y, width, height);
    if !dir.in_sky {
        return GpuPixel {
            luminance_cd_m2: 0.0,
            evaluations: 0,
            in_sky: 0,
            incomplete: 0,
        };
    }
    let mut total = KahanSum::default();
    let mut evaluations = 0u32;
    let mut incomplete = 0u32;
    for city in cities {
        let r = prepared_city_integral(city, dir.zenith, dir.azimuth, m);
        kahan_add(&mut total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    GpuPixel {
        luminance_cd_m2: total.sum * CD_M2_PER_CD_KM2,
        evaluations,
        in_sky: 1,
        incomplete,
    }
}
