// The integrand of the master integral for one element and one line of sight (core:
// integrand.rs), its tail bound and its breakpoints.

// Twin of Optics::has_aerosols (twin::optics_has_aerosols).
fn optics_has_aerosols(o: GpuOptics) -> bool {
    return o.aerosol_extinction_per_km > 0.0 || o.aerosol_scattering_per_km > 0.0;
}

// Twin of Optics::columns (twin::optics_columns): molecular and aerosol columns, km.
fn optics_columns(o: GpuOptics, start_height_km: f32, length_km: f32, cos_zenith: f32) -> vec2<f32> {
    let aerosols = optics_has_aerosols(o);
    if o.earth == EARTH_FLAT {
        let m = flat_column_km(o.molecular_scale_per_km, start_height_km, length_km, cos_zenith);
        var a = 0.0;
        if aerosols {
            a = flat_column_km(o.aerosol_scale_per_km, start_height_km, length_km, cos_zenith);
        }
        return vec2<f32>(m, a);
    }
    let m = curved_column_km(o.molecular_scale_per_km, o.sphere_radius_km, start_height_km,
                             length_km, cos_zenith, o.column_max_efolds);
    var a = 0.0;
    if aerosols {
        a = curved_column_km(o.aerosol_scale_per_km, o.sphere_radius_km, start_height_km,
                             length_km, cos_zenith, o.column_max_efolds);
    }
    return vec2<f32>(m, a);
}

// Twin of Optics::optical_depth (twin::optics_optical_depth).
fn optics_optical_depth(o: GpuOptics, molecular_km: f32, aerosol_km: f32) -> f32 {
    return o.molecular_per_km * molecular_km + o.aerosol_extinction_per_km * aerosol_km;
}

// Twin of Optics::double_scattering_factor (twin::optics_double_scattering_factor).
fn optics_double_scattering_factor(o: GpuOptics, molecular_km: f32, aerosol_km: f32) -> f32 {
    if o.double_scattering == 0u {
        return 1.0;
    }
    return 1.0 + DOUBLE_SCATTERING_MOLECULAR_WEIGHT * o.molecular_per_km * molecular_km
        + o.aerosol_scattering_per_km * aerosol_km;
}

// Twin of Optics::scattering (twin::optics_scattering).
fn optics_scattering(o: GpuOptics, height_km: f32, omega: f32, cos_omega: f32) -> f32 {
    var value = o.molecular_per_km * exp(-o.molecular_scale_per_km * height_km)
        * rayleigh_phase(cos_omega);
    if o.aerosol_scattering_per_km > 0.0 {
        value += o.aerosol_scattering_per_km * exp(-o.aerosol_scale_per_km * height_km)
            * aerosol_phase_value(o.aerosol_phase, omega);
    }
    return value;
}

// Twin of twin::LineIntegrand (core: integrand::LineIntegrand).
struct LineIntegrand {
    line: SightLine,
    end_km: f32,
    end_bounded: bool,
}

// Twin of LineIntegrand::new (twin::line_integrand_new).
fn line_integrand_new(o: GpuOptics, zenith: f32, beta: f32, distance_km: f32,
                      observer_height_km: f32) -> LineIntegrand {
    var line = sight_line_new(zenith, beta, distance_km, observer_height_km, o.earth,
                              o.sphere_radius_km);
    line.miss_distance_km = max(line.miss_distance_km, MIN_MISS_DISTANCE_KM);
    var end_km = UNBOUNDED_KM;
    var end_bounded = false;
    if o.earth == EARTH_FLAT && line.cos_zenith > 0.0 {
        let rise = o.flat_top_km - line.observer_height_km;
        end_km = max(min(rise / max(line.cos_zenith, 1.0e-30), UNBOUNDED_KM), line.start_km);
        end_bounded = true;
    }
    return LineIntegrand(line, end_km, end_bounded);
}

// Twin of LineIntegrand::value with u - u* given (twin::line_integrand_value_at_offset).
fn line_integrand_value_at_offset(o: GpuOptics, f: LineIntegrand, u: f32, dx: f32) -> f32 {
    let line = f.line;
    if !line.visible || u < line.start_km || u > f.end_km {
        return 0.0;
    }
    let p = sight_line_at_offset(line, u, dx);
    let intensity = emission_intensity_cd(o, p.psi, p.cos_psi);
    if intensity <= 0.0 {
        return 0.0;
    }
    let xq = optics_columns(o, 0.0, p.s_km, p.cos_psi);
    let qo = optics_columns(o, line.observer_height_km, u, line.cos_zenith);
    let tau = optics_optical_depth(o, xq.x + qo.x, xq.y + qo.y);
    let ds = optics_double_scattering_factor(o, xq.x, xq.y);
    let scatter = optics_scattering(o, p.height_km, p.omega, p.cos_omega);
    return intensity / (p.s_km * p.s_km) * exp(-tau) * ds * scatter;
}

// Twin of LineIntegrand::value (twin::line_integrand_value).
fn line_integrand_value(o: GpuOptics, f: LineIntegrand, u: f32) -> f32 {
    return line_integrand_value_at_offset(o, f, u, u - f.line.closest_approach_km);
}

// Twin of LineIntegrand::tail_bound (twin::line_integrand_tail_bound); HUGE_BOUND for infinity.
fn line_integrand_tail_bound(o: GpuOptics, f: LineIntegrand, upper_km: f32) -> f32 {
    let line = f.line;
    if !line.visible || upper_km >= f.end_km {
        return 0.0;
    }
    let gap = upper_km - line.element_distance_km;
    if gap <= 0.0 {
        return HUGE_BOUND;
    }
    let h = sight_line_height_km(line, upper_km);
    let qo = optics_columns(o, line.observer_height_km, upper_km, line.cos_zenith);
    let transmission = exp(-optics_optical_depth(o, qo.x, qo.y));
    let omega = atan2(line.miss_distance_km, line.closest_approach_km - upper_km);
    let scatter_max = o.molecular_per_km * exp(-o.molecular_scale_per_km * h) * RAYLEIGH_PHASE_MAX
        + o.aerosol_scattering_per_km * exp(-o.aerosol_scale_per_km * h)
        * aerosol_phase_sup_beyond(o.aerosol_phase, omega);
    return emission_max_intensity_cd(o) * transmission * scatter_max / gap;
}

// Twin of twin::Breakpoints.
struct Breakpoints {
    points: array<f32, MAX_BREAKPOINTS>,
    count: u32,
}

// Twin of twin::kink_cotangents: cot of the phase function's kinks, computed in f64 on the host.
fn kink_cotangents(phase: u32) -> vec2<f32> {
    if phase == PHASE_GARSTANG1991 {
        return vec2<f32>(KINK1_COT_1991, KINK2_COT_1991);
    }
    return vec2<f32>(KINK1_COT_1986, KINK2_COT_1986);
}

// Twin of LineIntegrand::breakpoints (twin::line_integrand_breakpoints).
fn line_integrand_breakpoints(o: GpuOptics, f: LineIntegrand) -> Breakpoints {
    let line = f.line;
    let start = line.start_km;
    let end = f.end_km;
    var raw: array<f32, MAX_BREAKPOINTS>;
    var n = 0u;
    raw[n] = start;
    n += 1u;
    var candidates: array<f32, 6>;
    var candidate_count = 3u;
    let cot = kink_cotangents(o.aerosol_phase);
    candidates[0] = line.closest_approach_km;
    candidates[1] = sight_line_distance_at_scattering_angle(line, cot.x);
    candidates[2] = sight_line_distance_at_scattering_angle(line, cot.y);
    if line.rise_per_km != 0.0 {
        candidates[candidate_count] = -line.plane_height_km / line.rise_per_km;
        candidate_count += 1u;
    }
    if line.cos_zenith > 1.0e-3 {
        let scales = vec2<f32>(1.0 / o.aerosol_scale_per_km, 1.0 / o.molecular_scale_per_km);
        for (var k = 0u; k < 2u; k++) {
            let rise = scales[k] - line.observer_height_km;
            if rise > 0.0 {
                candidates[candidate_count] = rise / line.cos_zenith;
                candidate_count += 1u;
            }
        }
    }
    for (var k = 0u; k < candidate_count; k++) {
        let u = candidates[k];
        if u > start && u < end && u < UNBOUNDED_KM {
            raw[n] = u;
            n += 1u;
        }
    }
    if f.end_bounded {
        raw[n] = end;
        n += 1u;
    }
    sort_ascending(&raw, n);
    var out: Breakpoints;
    out.count = 0u;
    for (var i = 0u; i < n; i++) {
        let v = raw[i];
        if out.count > 0u {
            let last = out.points[out.count - 1u];
            if abs(v - last) <= 1.0e-6 * max(abs(last), 1.0e-9) {
                continue;
            }
        }
        out.points[out.count] = v;
        out.count += 1u;
    }
    return out;
}
