// Disk cities (core: disk.rs), a city's integral (core: sky.rs), the cameras (core: camera.rs)
// and one pixel (core: render.rs).

// Twin of twin::DiskOuter (core: disk::Outer).
struct DiskOuter {
    outside: bool,
    points: array<f32, 6>,
    count: u32,
}

// Twin of Disk::outer (twin::disk_outer).
fn disk_outer(centre_distance_km: f32, radius_km: f32, beta: f32) -> DiskOuter {
    let d = centre_distance_km;
    let r = radius_km;
    var raw: array<f32, 6>;
    var n: u32;
    let outside = d >= r;
    if outside {
        raw[0] = -FRAC_PI_2;
        raw[1] = 0.0;
        raw[2] = FRAC_PI_2;
        let s = d * sin(beta) / r;
        if cos(beta) > 0.0 && abs(s) < 1.0 {
            raw[3] = asin(s);
            n = 4u;
        } else {
            n = 3u;
        }
    } else {
        raw[0] = -PI;
        raw[1] = -FRAC_PI_2;
        raw[2] = 0.0;
        raw[3] = FRAC_PI_2;
        raw[4] = PI;
        raw[5] = wrap_angle(beta);
        n = 6u;
    }
    for (var i = 1u; i < n; i++) {
        let v = raw[i];
        var j = i;
        while j > 0u && raw[j - 1u] > v {
            raw[j] = raw[j - 1u];
            j -= 1u;
        }
        raw[j] = v;
    }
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

// Twin of Disk::integrate_fixed with the method's element integral (twin::disk_integrate_fixed).
fn disk_integrate_fixed(city: GpuCity, zenith: f32, beta: f32, m: GpuMethod) -> LineResult {
    let d = city.distance_km;
    let r = city.disk_radius_km;
    let outer = disk_outer(d, r, beta);
    let no = m.disk_azimuth_nodes;
    let ni = m.disk_radial_nodes;
    var evaluations = 0u;
    var total = KahanSum(0.0, 0.0);
    for (var p = 1u; p < outer.count; p++) {
        let t0 = outer.points[p - 1u];
        let t1 = outer.points[p];
        let half_t = 0.5 * (t1 - t0);
        let mid_t = 0.5 * (t1 + t0);
        var piece = KahanSum(0.0, 0.0);
        for (var i = 0u; i < no; i++) {
            let gt = gauss_legendre_node(no, i);
            let t = mid_t + half_t * gt.x;
            let chord = disk_chord(d, r, outer.outside, t);
            let alpha = chord.x;
            let dalpha = chord.y;
            let rho1 = chord.z;
            let rho2 = chord.w;
            if dalpha == 0.0 || rho2 <= rho1 {
                continue;
            }
            let half_r = 0.5 * (rho2 - rho1);
            let mid_r = 0.5 * (rho2 + rho1);
            let beta_el = wrap_angle(beta - alpha);
            var inner = 0.0;
            for (var j = 0u; j < ni; j++) {
                let gr = gauss_legendre_node(ni, j);
                let rho = mid_r + half_r * gr.x;
                let line = method_line_integral(city.optics, zenith, beta_el, rho,
                                                city.observer_height_km, m);
                evaluations = saturating_add(evaluations, line.evaluations);
                inner += gr.y * line.value * rho;
            }
            kahan_add(&piece, gt.y * inner * half_r * dalpha);
        }
        kahan_add(&total, piece.sum * half_t);
    }
    return LineResult(total.sum / (PI * r * r), evaluations);
}

// Twin of twin::saturating_add: u32 addition that stops at the largest u32.
fn saturating_add(a: u32, b: u32) -> u32 {
    return select(a + b, 0xffffffffu, b > 0xffffffffu - a);
}

// Twin of PreparedCity::integral for a direction (twin::prepared_city_integral).
fn prepared_city_integral(city: GpuCity, zenith: f32, azimuth: f32, m: GpuMethod) -> LineResult {
    if zenith > FRAC_PI_2 {
        return LineResult(0.0, 0u);
    }
    let beta = wrap_angle(azimuth - city.azimuth_rad);
    if city.disk_radius_km > 0.0 {
        return disk_integrate_fixed(city, zenith, beta, m);
    }
    return method_line_integral(city.optics, zenith, beta, city.distance_km,
                                city.observer_height_km, m);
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
        return PixelDirection(true, r * FRAC_PI_2, rem_euclid_tau(atan2(-dx, dy)));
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
    let norm = sqrt(d0 * d0 + d1 * d1 + d2 * d2);
    let up_component = d2 / norm;
    if up_component < 0.0 {
        return none;
    }
    return PixelDirection(true, acos(clamp(up_component, -1.0, 1.0)), rem_euclid_tau(atan2(d0, d1)));
}

// Twin of twin::render_pixel (core: the per-pixel body of render::render_with), over the
// entry point's `cities` buffer.
fn render_pixel(cam: GpuCamera, m: GpuMethod, x: u32, y: u32, width: u32, height: u32,
                city_count: u32) -> GpuPixel {
    let dir = camera_direction(cam, x, y, width, height);
    if !dir.in_sky {
        return GpuPixel(0.0, 0u, 0u, 0u);
    }
    var total = KahanSum(0.0, 0.0);
    var evaluations = 0u;
    for (var i = 0u; i < city_count; i++) {
        let r = prepared_city_integral(cities[i], dir.zenith, dir.azimuth, m);
        kahan_add(&total, r.value);
        evaluations = saturating_add(evaluations, r.evaluations);
    }
    return GpuPixel(total.sum * CD_M2_PER_CD_KM2, evaluations, 1u, 0u);
}
