// Geometry of one line of sight against one city element (core: geometry.rs), written relative
// to the element so that f32 keeps its accuracy.

// Twin of twin::SightLine (core: geometry::SightLine).
struct SightLine {
    cos_zenith: f32,
    observer_height_km: f32,
    sphere_radius_km: f32,
    element_distance_km: f32,
    closest_approach_km: f32,
    miss_distance_km: f32,
    rise_per_km: f32,
    plane_height_km: f32,
    start_km: f32,
    visible: bool,
}

// Twin of twin::PointGeometry (core: geometry::PointGeometry).
struct PointGeometry {
    s_km: f32,
    height_km: f32,
    psi: f32,
    cos_psi: f32,
    omega: f32,
    cos_omega: f32,
}

// Twin of SightLine::new (twin::sight_line_new).
fn sight_line_new(zenith: f32, beta: f32, distance_km: f32, observer_height_km: f32,
                  earth: u32, sphere_radius_km: f32) -> SightLine {
    // HORIZON_ZENITH is the horizon itself: a horizontal line, as the core's at pi/2.
    var sin_z = sin(zenith);
    var cos_z = cos(zenith);
    if zenith >= HORIZON_ZENITH {
        sin_z = 1.0;
        cos_z = 0.0;
    }
    let sin_b = sin(beta);
    let cos_b = cos(beta);
    let v = vec3<f32>(sin_z * cos_b, sin_z * sin_b, cos_z);
    let d = distance_km;
    let a = observer_height_km;
    var ox0 = -d;
    var ox2 = a;
    var n0 = 0.0;
    var n2 = 1.0;
    var plane_height_km = a;
    var r = 0.0;
    if earth == EARTH_CURVED {
        r = sphere_radius_km;
        let chi = d / r;
        let sin_chi = sin(chi);
        let cos_chi = cos(chi);
        let half_angle = sin(0.5 * chi);
        let sag = 2.0 * r * half_angle * half_angle;
        ox0 = -r * sin_chi;
        ox2 = a + sag;
        n0 = sin_chi;
        n2 = cos_chi;
        plane_height_km = a * cos_chi - sag;
    }
    let closest_approach_km = -(ox0 * v.x + ox2 * v.z);
    let c0 = -ox2 * v.y;
    let c1 = ox2 * v.x - ox0 * v.z;
    let c2 = ox0 * v.y;
    let miss_distance_km = sqrt(c0 * c0 + c1 * c1 + c2 * c2);
    let element_distance_km = sqrt(ox0 * ox0 + ox2 * ox2);
    let rise_per_km = v.x * n0 + v.z * n2;
    var start_km = 0.0;
    var visible = true;
    if plane_height_km < 0.0 {
        if rise_per_km > 0.0 {
            start_km = -plane_height_km / rise_per_km;
        } else {
            visible = false;
        }
    }
    return SightLine(cos_z, a, r, element_distance_km, closest_approach_km, miss_distance_km,
                     rise_per_km, plane_height_km, start_km, visible);
}

// Twin of SightLine::height_km (twin::sight_line_height_km).
fn sight_line_height_km(line: SightLine, u: f32) -> f32 {
    let a = line.observer_height_km;
    if line.sphere_radius_km <= 0.0 {
        return a + u * line.cos_zenith;
    }
    let r = line.sphere_radius_km;
    let ra = r + a;
    let rise = u * u + 2.0 * u * ra * line.cos_zenith;
    let q2 = ra * ra + rise;
    return (a * (2.0 * r + a) + rise) / (sqrt(q2) + r);
}

// Twin of SightLine::distance_at_scattering_angle, given cot omega
// (twin::sight_line_distance_at_scattering_angle).
fn sight_line_distance_at_scattering_angle(line: SightLine, cot_omega: f32) -> f32 {
    return line.closest_approach_km - line.miss_distance_km * cot_omega;
}

// Twin of SightLine::at with u - u* given exactly (twin::sight_line_at_offset).
fn sight_line_at_offset(line: SightLine, u: f32, dx: f32) -> PointGeometry {
    let s = sqrt(line.miss_distance_km * line.miss_distance_km + dx * dx);
    // Measured from u0 when the line starts below the element's horizon plane (see the twin).
    var s_cos_psi = line.plane_height_km + u * line.rise_per_km;
    if line.start_km > 0.0 {
        s_cos_psi = line.rise_per_km * (u - line.start_km);
    }
    let s_sin_psi = sqrt(max((s - s_cos_psi) * (s + s_cos_psi), 0.0));
    let psi = atan2(s_sin_psi, s_cos_psi);
    let cos_psi = select(1.0, s_cos_psi / s, s > 0.0);
    let omega = atan2(line.miss_distance_km, -dx);
    let cos_omega = select(0.0, -dx / s, s > 0.0);
    var height_km = s_cos_psi;
    if line.sphere_radius_km > 0.0 {
        height_km = sight_line_height_km(line, u);
    }
    return PointGeometry(s, height_km, psi, cos_psi, omega, cos_omega);
}

// Twin of SightLine::at (twin::sight_line_at).
fn sight_line_at(line: SightLine, u: f32) -> PointGeometry {
    return sight_line_at_offset(line, u, u - line.closest_approach_km);
}
