// The leaf-function harness: evaluates one library function (chosen by leaf.function, a tag of
// harness::Leaf) over a table of inputs, two vec4 in and four vec4 out per case, so that every
// mirrored function can be compared with its twin (harness::twin_leaf) on the same f32 inputs.

@group(0) @binding(0) var<uniform> leaf: LeafParams;
@group(0) @binding(1) var<storage, read> cities: array<GpuCity>;
@group(0) @binding(2) var<storage, read> gauss_legendre: array<vec2<f32>>;
@group(0) @binding(3) var<storage, read> leaf_inputs: array<vec4<f32>>;
@group(0) @binding(4) var<storage, read_write> leaf_outputs: array<vec4<f32>>;

// The function this pipeline evaluates (a harness::Leaf tag; leaf.function repeats it): one
// pipeline per leaf keeps each compile small.
override LEAF_FUNCTION: u32 = 0u;

// Twin of harness::twin_leaf.
fn leaf_eval(a: vec4<f32>, b: vec4<f32>) -> array<vec4<f32>, 4> {
    var out: array<vec4<f32>, 4>;
    let city_index = min(u32(b.w), max(leaf.city_count, 1u) - 1u);
    let city = cities[city_index];
    let o = city.optics;
    switch LEAF_FUNCTION {
        case LEAF_SCALARS: {
            let x = a.x;
            out[0] = vec4<f32>(sinh_f32(x), cosh_f32(x), asinh_f32(x), wrap_angle(x));
            out[1] = vec4<f32>(rem_euclid_tau(x), one_minus_exp_ratio(x), rayleigh_phase(x), 0.0);
        }
        case LEAF_FLAT_COLUMN: {
            out[0].x = flat_column_km(a.x, a.y, a.z, a.w);
        }
        case LEAF_CURVED_COLUMN: {
            out[0].x = curved_column_km(a.x, a.y, a.z, a.w, b.x, b.z);
        }
        case LEAF_PHASE: {
            let phase = u32(a.y);
            out[0] = vec4<f32>(aerosol_phase_value(phase, a.x), aerosol_phase_sup_beyond(phase, a.x),
                               aerosol_phase_value_deg(phase, a.z), 0.0);
        }
        case LEAF_EMISSION: {
            out[0] = vec4<f32>(emission_intensity_cd(o, a.x, a.y), emission_max_intensity_cd(o),
                               0.0, 0.0);
        }
        case LEAF_SIGHT_LINE: {
            let line = sight_line_new(a.x, a.y, a.z, a.w, u32(b.x), b.y);
            let p = sight_line_at(line, b.z);
            out[0] = vec4<f32>(line.cos_zenith, line.element_distance_km, line.closest_approach_km,
                               line.miss_distance_km);
            out[1] = vec4<f32>(line.rise_per_km, line.plane_height_km, line.start_km,
                               select(0.0, 1.0, line.visible));
            out[2] = vec4<f32>(p.s_km, p.height_km, p.psi, p.cos_psi);
            out[3] = vec4<f32>(p.omega, p.cos_omega, sight_line_height_km(line, b.z),
                               sight_line_distance_at_scattering_angle(line, b.y));
        }
        case LEAF_INTEGRAND: {
            let f = line_integrand_new(o, a.x, a.y, a.z, a.w);
            let u = b.x;
            out[0] = vec4<f32>(line_integrand_value(o, f, u), line_integrand_tail_bound(o, f, b.y),
                               f.end_km, select(0.0, 1.0, f.end_bounded));
            let p = sight_line_at(f.line, u);
            let xq = optics_columns(o, 0.0, p.s_km, p.cos_psi);
            let qo = optics_columns(o, f.line.observer_height_km, u, f.line.cos_zenith);
            out[1] = vec4<f32>(xq.x, xq.y, qo.x, qo.y);
            out[2] = vec4<f32>(optics_optical_depth(o, xq.x + qo.x, xq.y + qo.y),
                               optics_double_scattering_factor(o, xq.x, xq.y),
                               optics_scattering(o, p.height_km, p.omega, p.cos_omega),
                               emission_intensity_cd(o, p.psi, p.cos_psi));
        }
        case LEAF_BREAKPOINTS: {
            let f = line_integrand_new(o, a.x, a.y, a.z, a.w);
            let bp = line_integrand_breakpoints(o, f);
            out[0] = vec4<f32>(f32(bp.count), bp.points[0], bp.points[1], bp.points[2]);
            out[1] = vec4<f32>(bp.points[3], bp.points[4], bp.points[5], bp.points[6]);
        }
        case LEAF_LINE_INTEGRAL: {
            let f = line_integrand_new(o, a.x, a.y, a.z, a.w);
            let r = method_line_integral(o, a.x, a.y, a.z, a.w, leaf.method);
            out[0] = vec4<f32>(r.value, f32(r.evaluations), paper_range_end(f, a.z, leaf.method),
                               fast_to_w(f, b.x));
            out[1].x = f32(r.incomplete);
        }
        case LEAF_DISK: {
            let r = disk_integrate_fixed(city, a.x, a.y, leaf.method);
            let near_crossing = disk_crossing(city, a.x, a.y).exists;
            let outer = disk_outer(city.distance_km, city.disk_radius_km, a.y, a.x, near_crossing);
            let chord = disk_chord(city.distance_km, city.disk_radius_km, outer.outside, a.z);
            out[0] = vec4<f32>(r.value, f32(r.evaluations), f32(r.incomplete),
                               select(0.0, 1.0, outer.outside));
            out[1] = vec4<f32>(f32(outer.count), outer.points[0], outer.points[1], outer.points[2]);
            out[2] = vec4<f32>(outer.points[3], outer.points[4], outer.points[5], outer.points[6]);
            out[3] = chord;
        }
        case LEAF_CAMERA: {
            let d = camera_direction(leaf.camera, u32(a.x), u32(a.y), u32(a.z), u32(a.w));
            out[0] = vec4<f32>(select(0.0, 1.0, d.in_sky), d.zenith, d.azimuth, 0.0);
        }
        case LEAF_CITY: {
            let r = prepared_city_integral(city, a.x, a.y, leaf.method);
            out[0] = vec4<f32>(r.value, f32(r.evaluations), f32(r.incomplete), 0.0);
        }
        case LEAF_PIXEL: {
            let p = render_pixel(leaf.camera, leaf.method, u32(a.x), u32(a.y), u32(a.z), u32(a.w),
                                 leaf.city_count);
            out[0] = vec4<f32>(p.luminance_cd_m2, f32(p.evaluations), f32(p.in_sky),
                               f32(p.incomplete));
        }
        case LEAF_LADDER: {
            let f = line_integrand_new(o, a.x, a.y, a.z, a.w);
            let points = line_integrand_breakpoints(o, f);
            let first_far = fast_first_far(f, points);
            var ladder = line_integrand_ladder(f, points, first_far, b.x);
            var walked: array<f32, 16>;
            var count = 1u;
            var sum = ladder.last;
            var recent = vec3<f32>(0.0, 0.0, 0.0);
            while !ladder.done {
                if !ladder_next(&ladder) {
                    continue;
                }
                if count <= 10u {
                    walked[count + 1u] = ladder.last;
                }
                recent = vec3<f32>(recent.y, recent.z, ladder.last);
                sum += ladder.last;
                count += 1u;
            }
            out[0] = vec4<f32>(f32(count), first_far, walked[2], walked[3]);
            out[1] = vec4<f32>(walked[4], walked[5], walked[6], walked[7]);
            out[2] = vec4<f32>(walked[8], walked[9], walked[10], walked[11]);
            out[3] = vec4<f32>(recent, sum);
        }
        default: {}
    }
    return out;
}

@compute @workgroup_size(WORKGROUP_SIZE)
fn leaf_main(@builtin(global_invocation_id) id: vec3<u32>,
             @builtin(num_workgroups) groups: vec3<u32>) {
    let index = id.x + id.y * groups.x * WORKGROUP_SIZE;
    if index >= leaf.count {
        return;
    }
    let out = leaf_eval(leaf_inputs[2u * index], leaf_inputs[2u * index + 1u]);
    for (var k = 0u; k < 4u; k++) {
        leaf_outputs[4u * index + k] = out[k];
    }
}
