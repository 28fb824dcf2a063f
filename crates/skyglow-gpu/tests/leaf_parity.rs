//! Every mirrored WGSL leaf function on the GPU against its f32 twin on the CPU, over tables of
//! inputs that include the hard regions (horizon, β → 0, tiny and huge D, the series/direct switch
//! of g(x), phase-function kinks, disks seen from inside). Same f32 inputs on both sides, so the
//! differences are the GPU's own arithmetic (its exp, sin, atan2, ...).

mod common;

use bytemuck::Zeroable;
use common::{TABLE_HEADER, Table, gpu, rel};
use skyglow_core::{Camera, Method, Scene, Sky};
use skyglow_gpu::harness::{Leaf, LeafHarness, LeafInput, twin_leaf};
use skyglow_gpu::layout::{GpuCamera, GpuCity, GpuMethod, tag};
use skyglow_gpu::scenes::{hard_flat_scene, hard_method, hard_scene};
use skyglow_model::methods::FastParams;

struct Case<'a> {
    leaf: Leaf,
    cities: &'a [GpuCity],
    camera: GpuCamera,
    method: GpuMethod,
    inputs: Vec<LeafInput>,
    /// Denominator floor of the relative error, per output.
    floor: f32,
    /// Allowed p99 and max, and why.
    p99: f64,
    max: f64,
    reason: &'static str,
}

fn run(h: &LeafHarness, c: &Case, name: &str) -> Table {
    let got = h
        .run(c.leaf, c.cities, &c.camera, &c.method, &c.inputs)
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    let mut t = Table::new(name);
    for (input, g) in c.inputs.iter().zip(&got) {
        let want = twin_leaf(c.leaf, c.cities, &c.camera, &c.method, input);
        let e = g
            .iter()
            .zip(&want)
            .map(|(g, w)| rel(f64::from(*g), f64::from(*w), f64::from(c.floor)))
            .fold(0.0, f64::max);
        t.push(e, || format!("in {input:?}: gpu {g:?} twin {want:?}"));
    }
    t
}

fn radians(deg: &[f64]) -> Vec<f32> {
    deg.iter().map(|d| d.to_radians() as f32).collect()
}

const ZENITH_DEG: [f64; 9] = [0.0, 30.0, 60.0, 80.0, 85.0, 88.0, 89.0, 89.9, 89.99];
const BETA_DEG: [f64; 8] = [0.0, 0.001, 0.5, 2.0, 30.0, 90.0, 150.0, 180.0];
const DISTANCE_KM: [f32; 7] = [0.01, 0.5, 2.0, 10.0, 100.0, 300.0, 1000.0];

fn line_inputs(heights: &[f32], extra: &[[f32; 3]]) -> Vec<LeafInput> {
    let mut v = Vec::new();
    for z in radians(&ZENITH_DEG) {
        for b in radians(&BETA_DEG) {
            for d in DISTANCE_KM {
                for &a in heights {
                    for e in extra {
                        v.push([z, b, d, a, e[0], e[1], e[2], 0.0]);
                    }
                }
            }
        }
    }
    v
}

#[test]
fn every_leaf_function_on_the_gpu_matches_its_f32_twin() {
    let Some(ctx) = gpu() else { return };
    let h = LeafHarness::new(ctx).expect("the leaf harness builds");
    let none_cam = GpuCamera::zeroed();
    let uniform = GpuMethod::new(&Method::from_name("uniform").expect("uniform")).expect("gpu");

    let default_sky = Sky::prepare(
        &Scene::default(),
        &skyglow_core::RenderPlan::for_scene(&Scene::default()),
    );
    let flat_sky = Sky::prepare(
        &hard_flat_scene(),
        &skyglow_core::RenderPlan::for_scene(&hard_flat_scene()),
    );
    let hard_sky = Sky::prepare(
        &hard_scene(),
        &skyglow_core::RenderPlan::for_scene(&hard_scene()),
    );
    let curved: Vec<GpuCity> = default_sky.cities.iter().map(GpuCity::from).collect();
    let flat: Vec<GpuCity> = flat_sky.cities.iter().map(GpuCity::from).collect();
    let hard: Vec<GpuCity> = hard_sky.cities.iter().map(GpuCity::from).collect();
    assert_eq!(flat[0].optics.earth, tag::EARTH_FLAT);
    assert_eq!(curved[0].optics.earth, tag::EARTH_CURVED);

    let scalars: Vec<LeafInput> = [
        0.0f32, 1e-9, -1e-9, 1e-6, 1e-3, 0.1, 0.3, 0.4999, 0.5, 0.5001, 0.7, 1.0, 2.0, 5.0, 20.0,
        80.0, -0.2, -0.7, -3.0, 3.2, 6.3, -6.3, 1e4, 1e8,
    ]
    .iter()
    .map(|&x| [x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    .collect();
    let mut flat_columns = Vec::new();
    let mut curved_columns = Vec::new();
    for k in [0.104f32, 0.716, 0.952] {
        for h0 in [0.0f32, 1.0, 5.0] {
            for l in [0.01f32, 1.0, 30.0, 300.0, 1000.0, 1e4] {
                for mu in [0.0f32, 1e-6, 1.7e-3, 0.0349, 0.5, 1.0] {
                    flat_columns.push([k, h0, l, mu, 0.0, 0.0, 0.0, 0.0]);
                    curved_columns.push([k, 6371.0, h0, l, mu, 20.0, 36.0, 0.0]);
                }
            }
        }
    }
    // Grazing columns, where the core splits the range at the branch point w_c (several graded
    // panels), as a far city's light and a near-horizontal line of sight see them.
    let mut grazing_columns = Vec::new();
    for k in [0.104f32, 0.716, 0.952] {
        for h0 in [0.0f32, 2.0] {
            for l in [100.0f32, 200.0, 300.0, 600.0, 1000.0] {
                for mu in [0.0f32, 1e-4, 3e-4, 1e-3, 1e-2] {
                    grazing_columns.push([k, 6371.0, h0, l, mu, 20.0, 36.0, 0.0]);
                }
            }
        }
    }
    let mut phases = Vec::new();
    for w in [
        0.0f64, 1.0, 5.0, 9.999, 10.001, 45.0, 89.999, 90.001, 110.0, 123.999, 124.001, 170.0,
        180.0,
    ] {
        for p in [tag::PHASE_GARSTANG1986, tag::PHASE_GARSTANG1991] {
            phases.push([
                w.to_radians() as f32,
                p as f32,
                w as f32,
                0.0,
                0.0,
                0.0,
                0.0,
                0.0,
            ]);
        }
    }
    let emissions: Vec<LeafInput> = radians(&[0.0, 10.0, 45.0, 80.0, 89.9, 90.0, 90.1])
        .iter()
        .map(|&p| [p, p.cos(), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let mut sight_lines = Vec::new();
    for earth in [tag::EARTH_FLAT as f32, tag::EARTH_CURVED as f32] {
        for v in line_inputs(
            &[0.0, 0.5, 5.0],
            &[[earth, 6371.0, 0.3], [earth, 6371.0, 45.0]],
        ) {
            sight_lines.push(v);
        }
    }
    let integrand_inputs = line_inputs(&[0.0, 2.0], &[[0.7, 30.0, 0.0], [80.0, 2100.0, 0.0]]);
    let breakpoint_inputs = line_inputs(&[0.0, 2.0], &[[0.0; 3]]);
    let ladder_inputs = line_inputs(&[0.0, 2.0], &[[3.0, 0.0, 0.0], [2.0, 0.0, 0.0]]);
    // Far cities (the light of a line of sight hundreds of km before its closest approach, the
    // case the ladder is for), with the fast method at 0.01 and at 1e-3.
    let mut far_lines = Vec::new();
    for z in radians(&[0.0, 30.0, 60.0, 80.0, 85.0, 88.0, 89.0, 89.5, 89.9]) {
        for b in radians(&[0.0, 2.0, 30.0, 90.0, 180.0]) {
            for d in [300.0f32, 450.0, 600.0, 800.0, 1000.0] {
                for a in [0.0f32, 1.0] {
                    far_lines.push([z, b, d, a, 3.0, 0.0, 0.0, 0.0]);
                }
            }
        }
    }
    let mut line_integrals = Vec::new();
    for z in radians(&[0.0, 60.0, 85.0, 89.0, 89.9]) {
        for b in radians(&[0.0, 0.5, 10.0, 90.0, 180.0]) {
            for d in [0.01f32, 1.0, 10.0, 100.0] {
                line_integrals.push([z, b, d, 0.0, 3.0, 0.0, 0.0, 0.0]);
            }
        }
    }
    let home = hard
        .iter()
        .position(|c| c.disk_radius_km > 0.0)
        .expect("the hard scene has a disk city") as f32;
    // The disk leaf integrates every element of a disk in one invocation. With the graded loop of
    // the curved columns, lavapipe counts about six loop iterations per evaluation against its
    // 65535 (see extinction.wgsl): the default 12 x 8 rule's 17,280 evaluations at 89° no longer
    // fit, the hard scenes' 4 x 3 rule's do. (The renderer takes one element per invocation.)
    let disk_method = GpuMethod::new(&hard_method("uniform").expect("uniform")).expect("gpu");
    let mut disks = Vec::new();
    for z in radians(&[0.0, 45.0, 80.0, 89.0]) {
        for b in radians(&[0.0, 1.0, 45.0, 179.0]) {
            for t in [-3.0f32, -1.0, 0.0, 0.5, 3.0] {
                disks.push([z, b, t, 0.0, 0.0, 0.0, 0.0, home]);
            }
        }
    }
    let mut cases = vec![
        (
            "scalars (sinh, cosh, asinh, wrap, g, P_R)",
            Case {
                leaf: Leaf::Scalars,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: scalars,
                floor: 1e-30,
                p99: 1e-5,
                max: 1e-5,
                reason: "a few ulps of the GPU's exp and log, times arguments up to 88",
            },
        ),
        (
            "flat_column_km",
            Case {
                leaf: Leaf::FlatColumn,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: flat_columns,
                floor: 1e-30,
                p99: 1e-6,
                max: 1e-5,
                reason: "exp of arguments up to 1e4 · k",
            },
        ),
        (
            "curved_column_km",
            Case {
                leaf: Leaf::CurvedColumn,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: curved_columns,
                floor: 1e-30,
                p99: 1e-6,
                max: 1e-5,
                reason: "20 GL nodes of exp and sqrt",
            },
        ),
        (
            "curved_column_km (grazing)",
            Case {
                leaf: Leaf::CurvedColumn,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: grazing_columns,
                floor: 1e-30,
                p99: 1e-6,
                max: 1e-5,
                reason: "a 20-node panel to 2 w_c and up to 17 graded 10-node panels of exp and sqrt",
            },
        ),
        (
            "aerosol and Rayleigh phase",
            Case {
                leaf: Leaf::Phase,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: phases,
                floor: 1e-30,
                p99: 1e-6,
                max: 1e-5,
                reason: "exp and sin of degrees",
            },
        ),
        (
            "emission_intensity_cd",
            Case {
                leaf: Leaf::Emission,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: emissions,
                floor: 1e-30,
                p99: 1e-6,
                max: 1e-5,
                reason: "polynomial: rounding only",
            },
        ),
        (
            "sight_line_new / at / height_km",
            Case {
                leaf: Leaf::SightLine,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: sight_lines,
                floor: 1e-3,
                p99: 5e-5,
                max: 1e-3,
                reason: "the GPU's atan2 (WGSL allows 4096 ulps; lavapipe's is off by up to 1e-4 relative at small angles); lengths against 1 m",
            },
        ),
        (
            "line_integrand_value / tail / columns (curved)",
            Case {
                leaf: Leaf::Integrand,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: integrand_inputs.clone(),
                floor: 1e-20,
                p99: 1e-4,
                max: 1e-2,
                reason: "grazing lines: the GPU's trig near 90° moves u0 and the emission cut-off",
            },
        ),
        (
            "line_integrand_value / tail / columns (flat, K=3)",
            Case {
                leaf: Leaf::Integrand,
                cities: &flat,
                camera: none_cam,
                method: uniform,
                inputs: integrand_inputs,
                floor: 1e-20,
                p99: 1e-4,
                max: 1e-2,
                reason: "as above, with Garstang 1991 aerosols and no DS",
            },
        ),
        (
            "line_integrand_breakpoints",
            Case {
                leaf: Leaf::Breakpoints,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: breakpoint_inputs,
                floor: 1e-3,
                p99: 1e-5,
                max: 1e-3,
                reason: "u* − s_min cot ω and scale heights / cos z",
            },
        ),
        (
            "line_integrand_ladder / ladder_next (curved)",
            Case {
                leaf: Leaf::Ladder,
                cities: &curved,
                camera: none_cam,
                method: uniform,
                inputs: ladder_inputs.clone(),
                floor: 1e-3,
                p99: 1e-5,
                max: 1e-3,
                reason: "the breakpoints' f32 (u* − s_min cot ω, scale heights / cos z); the rungs \
                     are sums and products, exact on both sides",
            },
        ),
        (
            "line_integrand_ladder / ladder_next (flat)",
            Case {
                leaf: Leaf::Ladder,
                cities: &flat,
                camera: none_cam,
                method: uniform,
                inputs: ladder_inputs,
                floor: 1e-3,
                p99: 1e-5,
                max: 1e-3,
                reason: "as above, up to the end of the flat atmosphere",
            },
        ),
        (
            "disk_integrate_fixed / outer / chord (uniform)",
            Case {
                leaf: Leaf::Disk,
                cities: &hard,
                camera: none_cam,
                method: disk_method,
                inputs: disks,
                floor: 1e-6,
                p99: 1e-4,
                max: 1e-2,
                reason: "up to 84 elements' line integrals (4 x 3 per piece), each like uniform's",
            },
        ),
    ];
    let split = "the samplers follow their samples; a paper split decided by a hair moves the sum \
                 by that trapezoid's error";
    let ladder = "as the samplers above: the ladder's panels follow the breakpoints' f32";
    let coarse = |name: &str| hard_method(name).expect("a method");
    let fast = |tolerance: f64| Method::Fast(FastParams { tolerance });
    for (label, method, inputs, reason) in [
        (
            "uniform_line_integral",
            coarse("uniform"),
            &line_integrals,
            split,
        ),
        (
            "paper_line_integral",
            coarse("paper"),
            &line_integrals,
            split,
        ),
        (
            "fast_direct_line_integral",
            coarse("fast"),
            &line_integrals,
            split,
        ),
        // Far cities, the case the ladder is for, at the default tolerance and a tight one.
        (
            "fast_direct_line_integral (far cities, 0.01)",
            fast(0.01),
            &far_lines,
            ladder,
        ),
        (
            "fast_direct_line_integral (far cities, 1e-3)",
            fast(1e-3),
            &far_lines,
            ladder,
        ),
    ] {
        cases.push((
            label,
            Case {
                leaf: Leaf::LineIntegral,
                cities: &curved,
                camera: none_cam,
                method: GpuMethod::new(&method).expect("gpu"),
                inputs: inputs.clone(),
                floor: 1e-6,
                p99: 1e-4,
                max: 2e-2,
                reason,
            },
        ));
    }
    for (name, camera) in [
        ("camera_direction (all-sky)", Camera::AllSky),
        (
            "camera_direction (panorama)",
            Camera::Panorama {
                top_zenith_deg: 30.0,
            },
        ),
        (
            "camera_direction (perspective)",
            Camera::Perspective {
                yaw_deg: 200.0,
                pitch_deg: 10.0,
                fov_deg: 70.0,
            },
        ),
    ] {
        let mut inputs = Vec::new();
        for (w, hgt) in [(16u32, 16u32), (33, 17), (7, 64)] {
            for y in 0..hgt {
                for x in 0..w {
                    inputs.push([x as f32, y as f32, w as f32, hgt as f32, 0.0, 0.0, 0.0, 0.0]);
                }
            }
        }
        cases.push((
            name,
            Case {
                leaf: Leaf::Camera,
                cities: &curved,
                camera: GpuCamera::from(&camera),
                method: uniform,
                inputs,
                floor: 1e-3,
                p99: 1e-5,
                max: 5e-5,
                reason: "the GPU's atan2 (up to 2e-5 relative on lavapipe); the sky mask must match exactly",
            },
        ));
    }

    let mut rows = vec![TABLE_HEADER.to_string()];
    let mut problems = Vec::new();
    for (name, case) in &cases {
        let t = run(&h, case, name);
        rows.push(t.row());
        if let Err(e) = t.check(case.p99, case.max, case.reason) {
            problems.push(e);
        }
    }
    eprintln!(
        "\nGPU leaf functions against the f32 twin on {}:\n{}\n",
        ctx.summary().label(),
        rows.join("\n")
    );
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_leaf_comparison_catches_a_one_percent_error() {
    // The comparator can fail: the twin's outputs scaled by 1.01 are far outside every row.
    let Some(ctx) = gpu() else { return };
    let h = LeafHarness::new(ctx).expect("the leaf harness builds");
    let cities: Vec<GpuCity> = Sky::prepare(
        &Scene::default(),
        &skyglow_core::RenderPlan::for_scene(&Scene::default()),
    )
    .cities
    .iter()
    .map(GpuCity::from)
    .collect();
    let m = GpuMethod::new(&Method::from_name("uniform").expect("uniform")).expect("gpu");
    let inputs: Vec<LeafInput> = [0.1f32, 0.7, 3.0]
        .iter()
        .map(|&x| [x, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0])
        .collect();
    let got = h
        .run(Leaf::Scalars, &cities, &GpuCamera::zeroed(), &m, &inputs)
        .expect("runs");
    let mut t = Table::new("perturbed");
    for (input, g) in inputs.iter().zip(&got) {
        let want = twin_leaf(Leaf::Scalars, &cities, &GpuCamera::zeroed(), &m, input);
        let e = f64::from((g[5] - 1.01 * want[5]).abs() / want[5].abs());
        t.push(e, String::new);
    }
    assert!(t.check(1e-6, 1e-5, "negative test").is_err());
}
