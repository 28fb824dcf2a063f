// Disk cities (core: disk.rs), a city's integral (core: sky.rs), the cameras (core: camera.rs)
// and one pixel (core: render.rs).

// Twin of twin::DiskOuter (core: disk::Outer).
struct DiskOuter {
    outside: bool,
    points: array<f32, DISK_MAX_BREAKPOINTS>,
    count: u32,
}

// Twin of twin::disk_ridge_half_width (core: disk::ridge_half_width).
fn disk_ridge_half_width(zenith: f32) -> f32 {
    return 4.0 * abs(cos(zenith));
}

// Twin of twin::disk_ridge_offset (core: disk::ridge_offsets): the half-width of ladder slot k
// beside a ridge of half-width `ridge` (slot 0: the ridge's own), or a negative value where core
// has none. Near a ground crossing (core: disk::azimuth_offsets) slot 0 is the ridge's or the
// widest step, and every step of the ladder is kept.
fn disk_ridge_offset(ridge: f32, k: u32, near_crossing: bool) -> f32 {
    let width = DISK_RIDGE_MAX_HALF_WIDTH / pow(DISK_RIDGE_LADDER_RATIO, f32(k));
    if near_crossing {
        return select(width, min(ridge, DISK_RIDGE_MAX_HALF_WIDTH), k == 0u);
    }
    if ridge >= DISK_RIDGE_MAX_HALF_WIDTH {
        return -1.0;
    }
    if k == 0u {
        return ridge;
    }
    return select(-1.0, width, width > ridge);
}

// Twin of twin::sort_disk_breakpoints: sort_ascending (common.wgsl) for the disk's longer array,
// the same adjacent-swap insertion sort (WGSL has no generic array length).
fn sort_disk_breakpoints(values: ptr<function, array<f32, DISK_MAX_BREAKPOINTS>>, n: u32) {
    for (var i = 1u; i < n; i++) {
        for (var j = i; j > 0u; j--) {
            let a = (*values)[j - 1u];
            let b = (*values)[j];
            if a <= b {
                break;
            }
            (*values)[j - 1u] = b;
            (*values)[j] = a;
        }
    }
}

// Core's geometry::GroundCrossing (twin: Option<[distance, sin elevation]>), and whether there is
// one.
struct GroundCrossing {
    exists: bool,
    distance_km: f32,
    sin_elevation: f32,
}

// Twin of twin::ground_crossing (core: geometry::ground_crossing): where the line of sight rises
// through the ground of a city above the observer.
fn ground_crossing(zenith: f32, observer_height_km: f32, o: GpuOptics) -> GroundCrossing {
    let none = GroundCrossing(false, 0.0, 0.0);
    let a = observer_height_km;
    if a >= 0.0 || zenith > FRAC_PI_2 {
        return none;
    }
    var sin_z = sin(zenith);
    var cos_z = cos(zenith);
    if zenith >= HORIZON_ZENITH {
        sin_z = 1.0;
        cos_z = 0.0;
    }
    if o.earth == EARTH_CURVED {
        let r = o.sphere_radius_km;
        let ra = r + a;
        let q = a * (2.0 * r + a);
        let b = ra * cos_z;
        let u = -q / (b + sqrt(b * b - q));
        let sin_e = (u + b) / r;
        return GroundCrossing(sin_e > 0.0, r * atan2(u * sin_z, ra + u * cos_z), sin_e);
    }
    // A flat Earth's line of sight at the horizon never reaches the city's ground.
    if cos_z <= 0.0 {
        return none;
    }
    return GroundCrossing(true, -a * sin_z / cos_z, cos_z);
}

// Twin of twin::disk_crossing (core: Disk::crossing_near): the crossing if it is near the disk.
fn disk_crossing(city: GpuCity, zenith: f32, beta: f32) -> GroundCrossing {
    var c = ground_crossing(zenith, city.observer_height_km, city.optics);
    let d = city.distance_km;
    let rho = c.distance_km;
    let half = sin(0.5 * beta);
    let from_centre_sq = (rho - d) * (rho - d) + 4.0 * rho * d * half * half;
    let near = DISK_CROSSING_NEAR_RADII * city.disk_radius_km;
    c.exists = c.exists && from_centre_sq < near * near;
    return c;
}

// Twin of twin::asinh_odd: asinh, odd, so that large negative arguments keep their precision.
fn asinh_odd(x: f32) -> f32 {
    let m = abs(x);
    return sign(x) * log(m + sqrt(m * m + 1.0));
}

// Twin of twin::disk_radial_node (core: disk::Radial): node j of radial piece k of the chord
// [rho1, rho2] at element azimuth alpha: (rho, its weight with the map's derivative, whether the
// piece is used).
fn disk_radial_node(rho1: f32, rho2: f32, alpha: f32, beta: f32, crossing: GroundCrossing, n: u32,
                    k: u32, j: u32) -> vec3<f32> {
    let plain = vec3<f32>(disk_clustered_node(rho1, rho2, n, j), select(0.0, 1.0, k == 0u));
    let delta = wrap_angle(beta - alpha);
    let sin_d = sin(delta);
    let cos_d = cos(delta);
    if !crossing.exists || cos_d <= 0.0 {
        return plain;
    }
    let centre_km = crossing.distance_km * cos_d;
    let near_km = max(crossing.distance_km * abs(sin_d), MIN_MISS_DISTANCE_KM);
    let beyond_km = near_km / crossing.sin_elevation;
    var width = near_km;
    var a = 0.0;
    var b = 0.0;
    if centre_km <= rho1 || centre_km >= rho2 {
        // The chord lies on one side of the centre: its side's width, the span in halves.
        if centre_km <= rho1 {
            width = beyond_km;
        }
        let s1 = asinh_odd((rho1 - centre_km) / width);
        let s2 = asinh_odd((rho2 - centre_km) / width);
        let mid = 0.5 * (s1 + s2);
        a = select(mid, s1, k == 0u);
        b = select(s2, mid, k == 0u);
    } else if k == 0u {
        a = asinh_odd((rho1 - centre_km) / near_km);
    } else {
        width = beyond_km;
        b = asinh_odd((rho2 - centre_km) / beyond_km);
    }
    let node = disk_clustered_node(a, b, n, j);
    return vec3<f32>(max(centre_km + width * sinh(node.x), 0.0),
                     node.y * width * cosh(node.x), 1.0);
}

// Twin of twin::disk_radial_pieces: two radial pieces for a city above the observer, else one.
fn disk_radial_pieces(city: GpuCity) -> u32 {
    return select(1u, 2u, city.observer_height_km < 0.0);
}

// Twin of Disk::outer (twin::disk_outer); near_crossing as disk_crossing found.
fn disk_outer(centre_distance_km: f32, radius_km: f32, beta: f32, zenith: f32,
              near_crossing: bool) -> DiskOuter {
    let d = centre_distance_km;
    let r = radius_km;
    let ridge = disk_ridge_half_width(zenith);
    var raw: array<f32, DISK_MAX_BREAKPOINTS>;
    var n = 0u;
    let outside = d >= r;
    if outside {
        raw[0] = -FRAC_PI_2;
        raw[1] = 0.0;
        raw[2] = FRAC_PI_2;
        n = 3u;
        let s = d * sin(beta) / r;
        if cos(beta) > 0.0 && abs(s) < 1.0 {
            let crossing = asin(s);
            raw[n] = crossing;
            n += 1u;
            let dtau_dalpha = cos(beta) * d / max(r * cos(crossing), 1e-12);
            for (var k = 0u; k <= DISK_RIDGE_LADDER_STEPS; k++) {
                let width = disk_ridge_offset(ridge, k, near_crossing);
                if width < 0.0 {
                    continue;
                }
                let low = crossing - width * dtau_dalpha;
                let high = crossing + width * dtau_dalpha;
                if abs(low) <= FRAC_PI_2 {
                    raw[n] = low;
                    n += 1u;
                }
                if abs(high) <= FRAC_PI_2 {
                    raw[n] = high;
                    n += 1u;
                }
            }
        }
    } else {
        raw[0] = -PI;
        raw[1] = -FRAC_PI_2;
        raw[2] = 0.0;
        raw[3] = FRAC_PI_2;
        raw[4] = PI;
        let b = wrap_angle(beta);
        raw[5] = b;
        n = 6u;
        for (var k = 0u; k <= DISK_RIDGE_LADDER_STEPS; k++) {
            let width = disk_ridge_offset(ridge, k, near_crossing);
            if width < 0.0 {
                continue;
            }
            if abs(b - width) <= PI {
                raw[n] = b - width;
                n += 1u;
            }
            if abs(b + width) <= PI {
                raw[n] = b + width;
                n += 1u;
            }
        }
    }
    sort_disk_breakpoints(&raw, n);
    var out: DiskOuter;
    out.outside = outside;
    out.count = 0u;
    for (var i = 0u; i < n; i++) {
        let v = raw[i];
        if out.count > 0u && out.points[out.count - 1u] == v {
            continue;
        }
        out.points[out.count] = v;
        out.count += 1u;
    }
    return out;
}

// Twin of Disk::chord (twin::disk_chord): alpha, d alpha / dt, rho1, rho2.
fn disk_chord(centre_distance_km: f32, radius_km: f32, outside: bool, t: f32) -> vec4<f32> {
    let d = centre_distance_km;
    let r = radius_km;
    if outside {
        let sin_alpha = (r / d) * sin(t);
        let alpha = asin(clamp(sin_alpha, -1.0, 1.0));
        let cos_alpha = cos(alpha);
        let half_chord = r * cos(t);
        var dalpha = 0.0;
        if cos_alpha > 0.0 {
            dalpha = (r / d) * cos(t) / cos_alpha;
        }
        let mid = d * cos_alpha;
        return vec4<f32>(alpha, dalpha, max(mid - half_chord, 0.0), mid + half_chord);
    }
    let s = sin(t);
    let c = cos(t);
    let edge = d * c + sqrt(max(r * r - d * d * s * s, 0.0));
    return vec4<f32>(t, 1.0, 0.0, edge);
}

// Twin of twin::CityElement: the element one item integrates, and its weight.
struct CityElement {
    in_use: bool,
    distance_km: f32,
    beta: f32,
    weight: f32,
}

// Twin of twin::disk_clustered_node (core: disk::clustered): node i of the n-point rule on
// [a, b] after the map x = a + (b - a)(3s^2 - 2s^3), and its weight with the map's derivative.
fn disk_clustered_node(a: f32, b: f32, n: u32, i: u32) -> vec2<f32> {
    let g = gauss_legendre_node(n, i);
    let span = b - a;
    let s = 0.5 + 0.5 * g.x;
    return vec2<f32>(a + span * s * s * (3.0 - 2.0 * s), 0.5 * g.y * span * 6.0 * s * (1.0 - s));
}

// Twin of twin::disk_element: element (piece p, azimuth node i, radial piece k, radial node j)
// of Disk::integrate_fixed, with its whole weight (both rules, d alpha / dt, rho, 1 / (pi R^2)).
fn disk_element(city: GpuCity, beta: f32, crossing: GroundCrossing, outer: DiskOuter, p: u32,
                i: u32, k: u32, j: u32, m: GpuMethod) -> CityElement {
    let none = CityElement(false, 0.0, 0.0, 0.0);
    if p + 1u >= outer.count {
        return none;
    }
    let d = city.distance_km;
    let r = city.disk_radius_km;
    let nt = disk_clustered_node(outer.points[p], outer.points[p + 1u], m.disk_azimuth_nodes, i);
    let chord = disk_chord(d, r, outer.outside, nt.x);
    let alpha = chord.x;
    let dalpha = chord.y;
    let rho1 = chord.z;
    let rho2 = chord.w;
    if dalpha == 0.0 || rho2 <= rho1 {
        return none;
    }
    let nr = disk_radial_node(rho1, rho2, alpha, beta, crossing, m.disk_radial_nodes, k, j);
    if nr.z == 0.0 {
        return none;
    }
    let rho = nr.x;
    let weight = nt.y * nr.y * dalpha * rho / (PI * r * r);
    return CityElement(true, rho, wrap_angle(beta - alpha), weight);
}

// Twin of twin::city_item_count: 1 for a point city, every element slot for a disk city.
fn city_item_count(city: GpuCity, m: GpuMethod) -> u32 {
    if city.disk_radius_km > 0.0 {
        return DISK_MAX_PIECES * m.disk_azimuth_nodes * m.disk_radial_nodes
            * disk_radial_pieces(city);
    }
    return 1u;
}

// Twin of twin::city_element: the element of item `item` of the city, at relative azimuth beta.
fn city_element(city: GpuCity, zenith: f32, beta: f32, item: u32, m: GpuMethod) -> CityElement {
    if city.disk_radius_km <= 0.0 {
        return CityElement(item == 0u, city.distance_km, beta, 1.0);
    }
    let radial_slots = m.disk_radial_nodes * disk_radial_pieces(city);
    let per_piece = m.disk_azimuth_nodes * radial_slots;
    let p = item / per_piece;
    let i = (item % per_piece) / radial_slots;
    let k = (item % radial_slots) / m.disk_radial_nodes;
    let j = item % m.disk_radial_nodes;
    let crossing = disk_crossing(city, zenith, beta);
    let outer = disk_outer(city.distance_km, city.disk_radius_km, beta, zenith, crossing.exists);
    return disk_element(city, beta, crossing, outer, p, i, k, j, m);
}

// Twin of twin::city_item: item `item` of the city at (zenith, relative azimuth beta), its line
// integral times its weight. The only place a line integral is started, so that each sampler is
// compiled once.
fn city_item(city: GpuCity, zenith: f32, beta: f32, item: u32, m: GpuMethod) -> LineResult {
    let e = city_element(city, zenith, beta, item, m);
    if !e.in_use || zenith > FRAC_PI_2 {
        return LineResult(0.0, 0u, 0u);
    }
    let line = method_line_integral(city.optics, zenith, e.beta, e.distance_km,
                                    city.observer_height_km, m);
    return LineResult(line.value * e.weight, line.evaluations, line.incomplete);
}

// Twin of Disk::integrate_fixed with the method's element integral (twin::disk_integrate_fixed):
// the sum of the disk's items in the render's order.
fn disk_integrate_fixed(city: GpuCity, zenith: f32, beta: f32, m: GpuMethod) -> LineResult {
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var incomplete = 0u;
    for (var item = 0u; item < city_item_count(city, m); item++) {
        let r = city_item(city, zenith, beta, item, m);
        kahan_add(&total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    return LineResult(total.sum, evaluations, incomplete);
}

// Twin of PreparedCity::integral for a direction (twin::prepared_city_integral): the sum of the
// city's items in order (for a disk, Disk::integrate_fixed).
fn prepared_city_integral(city: GpuCity, zenith: f32, azimuth: f32, m: GpuMethod) -> LineResult {
    let beta = wrap_angle(azimuth - city.azimuth_rad);
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var incomplete = 0u;
    for (var item = 0u; item < city_item_count(city, m); item++) {
        let r = city_item(city, zenith, beta, item, m);
        kahan_add(&total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    return LineResult(total.sum, evaluations, incomplete);
}

// Twin of twin::saturating_add: u32 addition that stops at the largest u32.
fn saturating_add(a: u32, b: u32) -> u32 {
    return select(a + b, 0xffffffffu, b > 0xffffffffu - a);
}

// Twin of twin::PixelDirection (core: Option<sky::Direction>).
struct PixelDirection {
    in_sky: bool,
    zenith: f32,
    azimuth: f32,
}

// Twin of Camera::direction + Direction::is_above_horizon (twin::camera_direction).
fn camera_direction(cam: GpuCamera, x: u32, y: u32, width: u32, height: u32) -> PixelDirection {
    let w = f32(width);
    let h = f32(height);
    let px = f32(x) + 0.5;
    let py = f32(y) + 0.5;
    let none = PixelDirection(false, 0.0, 0.0);
    if cam.kind == CAMERA_ALLSKY {
        let radius = 0.5 * min(w, h);
        let ox = px - 0.5 * w;
        let oy = 0.5 * h - py;
        if ox * ox + oy * oy > radius * radius {
            return none;
        }
        let dx = ox / radius;
        let dy = oy / radius;
        let r = min(sqrt(dx * dx + dy * dy), 1.0);
        var azimuth = 0.0;
        if dx != 0.0 || dy != 0.0 {
            azimuth = rem_euclid_tau(atan2(-dx, dy));
        }
        return PixelDirection(true, min(r * FRAC_PI_2, HORIZON_ZENITH), azimuth);
    }
    if cam.kind == CAMERA_PANORAMA {
        let azimuth = px / w * TAU;
        let top = cam.a_rad;
        let zenith = top + (py / h) * (FRAC_PI_2 - top);
        return PixelDirection(zenith <= FRAC_PI_2, zenith, rem_euclid_tau(azimuth));
    }
    let focal = 0.5 * h / tan(0.5 * cam.c_rad);
    let sx = px - 0.5 * w;
    let sy = 0.5 * h - py;
    let sin_yaw = sin(cam.a_rad);
    let cos_yaw = cos(cam.a_rad);
    let sin_pitch = sin(cam.b_rad);
    let cos_pitch = cos(cam.b_rad);
    let forward = vec3<f32>(sin_yaw * cos_pitch, cos_yaw * cos_pitch, sin_pitch);
    let right = vec3<f32>(cos_yaw, -sin_yaw, 0.0);
    let up = vec3<f32>(-sin_yaw * sin_pitch, -cos_yaw * sin_pitch, cos_pitch);
    let d0 = focal * forward.x + sx * right.x + sy * up.x;
    let d1 = focal * forward.y + sx * right.y + sy * up.y;
    let d2 = focal * forward.z + sx * right.z + sy * up.z;
    if d2 < 0.0 {
        return none;
    }
    return PixelDirection(true, min(atan2(sqrt(d0 * d0 + d1 * d1), d2), HORIZON_ZENITH),
                          rem_euclid_tau(atan2(d0, d1)));
}

// Twin of twin::render_pixel (core: the per-pixel body of render::render_with) in one
// invocation, over the entry point's `cities` buffer: the leaf harness's view of what the render
// kernel's two passes compute.
fn render_pixel(cam: GpuCamera, m: GpuMethod, x: u32, y: u32, width: u32, height: u32,
                city_count: u32) -> GpuPixel {
    let dir = camera_direction(cam, x, y, width, height);
    if !dir.in_sky {
        return GpuPixel(0.0, 0u, 0u, 0u);
    }
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    var incomplete = 0u;
    for (var c = 0u; c < city_count; c++) {
        let r = prepared_city_integral(cities[c], dir.zenith, dir.azimuth, m);
        kahan_add(&total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
        incomplete += r.incomplete;
    }
    return GpuPixel(total.sum * CD_M2_PER_CD_KM2, evaluations, 1u, incomplete);
}
