//! The fast method from its tables on the GPU (`GpuRenderer::prepare_tables`) against the same
//! tables on the CPU (`FastSky::luminance`, the same `FastSky`), on the default scene, a far city
//! and a scene of towns summed as a field (its horizon band included), and against the
//! reference on sampled pixels. Run with `--nocapture` to see the numbers.
//!
//! The bounds, and why: the GPU reads the CPU's table values (f32 there too) and interpolates them
//! in f32 at its own f32 directions (1e-7 rad off the CPU's f64 ones), so a pixel from the tables
//! agrees to a few 1e-6; the direct rule where either falls back to it agrees to the direct rule's
//! own parity row (5e-4, tests/render_parity.rs). A decision taken on the edge of its threshold
//! (a direct zone's radius, the faint band's threshold and budget, which towns of the horizon band
//! are evaluated directly) can go the other way in f32; then the two pixels are two answers of
//! the same algorithm, each within the tolerance of the reference, and they differ by at most
//! the tolerance. So: p99 of the relative difference within 1e-4, its max within the tolerance,
//! and every sampled pixel within the tolerance of the reference (plus the f32 rows' 5e-4).

mod common;

use common::gpu;
use skyglow_core::fast::field::BandRule;
use skyglow_core::fast::sky::FastSky;
use skyglow_core::plan::RenderPlan;
use skyglow_core::render::compare::{ImageErrors, compare_images};
use skyglow_core::render::{
    CpuRenderer, Evaluator, PreparedRenderer, never_cancelled, no_progress,
};
use skyglow_core::scene::City;
use skyglow_core::{Camera, EffectSetting, Frame, Method, Scene, Sky};
use skyglow_gpu::GpuRenderer;
use skyglow_gpu::scenes::horizon_camera;
use skyglow_model::methods::FastParams;
use std::sync::Arc;

/// Pixels below this fraction of the image's brightest are not compared (as render_parity.rs).
const FLOOR: f64 = 1e-6;
/// The fast method's tolerance in these tests.
const TOLERANCE: f64 = 0.01;
/// The p99 of the GPU's relative difference from the CPU (see the module's comment).
const P99: f64 = 1e-4;
/// The f32 parity row of the direct rule (tests/render_parity.rs).
const F32_DIRECT: f64 = 5e-4;

fn far_city_scene() -> Scene {
    let mut scene = Scene {
        cities: vec![City::point("far", 0.0, 600.0, 1.0e7)],
        ..Scene::default()
    };
    scene.atmosphere.k = 1.0;
    scene.effects.earth_curvature = EffectSetting::On;
    scene
}

struct Case {
    name: &'static str,
    scene: Scene,
    camera: Camera,
    size: (usize, usize),
}

fn cases() -> Vec<Case> {
    vec![
        Case {
            name: "default",
            scene: Scene::default(),
            camera: Camera::AllSky,
            size: (64, 64),
        },
        Case {
            name: "far-city",
            scene: far_city_scene(),
            camera: horizon_camera(),
            size: (96, 32),
        },
        Case {
            // 120 towns: one field (20 and more of a kind), its horizon band (below 0.2°) in the
            // bottom three rows, summed there town by town.
            name: "towns-120",
            scene: Scene::random_towns(120, 3),
            camera: Camera::Panorama {
                top_zenith_deg: 88.0,
            },
            size: (96, 24),
        },
        Case {
            // A region of 2,100 towns: two fields, the towns from 10 km on with their band from
            // the field's rows, the few nearer ones summed there town by town.
            name: "region-2100",
            scene: Scene::towns(2_100),
            camera: Camera::Panorama {
                top_zenith_deg: 88.0,
            },
            size: (96, 24),
        },
        Case {
            // 240 towns on their own ground (0 to 1 km, the observer at 1.5 km): those from
            // 10 km on one field over heights (a kernel a node of height), the others tables.
            name: "heights-240",
            scene: Scene::random_towns_on_ground(240, 5, 1.0, 1.5),
            camera: Camera::Panorama {
                top_zenith_deg: 88.0,
            },
            size: (96, 24),
        },
        Case {
            // 600 towns within 15 km of a point 40 km away: one field whose rows are finer than
            // its kernel's (its light rises from the towns' horizon edges, 0.2° to 0.45° away
            // from them) and whose kernel's rings start each column at the ring's edge.
            name: "cluster-600",
            scene: Scene::town_cluster(600, 40.0, 60.0, 15.0),
            camera: Camera::Panorama {
                top_zenith_deg: 89.0,
            },
            size: (96, 24),
        },
    ]
}

/// The largest floor under ln T of the four rings a town `distance_km` away is interpolated from.
fn rings_floor(kernel: &skyglow_core::fast::field::KernelData, distance_km: f64) -> f64 {
    let x = (distance_km.ln() - kernel.ln_distance0) / kernel.ring_step;
    let k = (x.floor() as usize).clamp(1, kernel.rings.len() - 3);
    (k - 1..=k + 2)
        .map(|r| kernel.rings[r].floor)
        .fold(0.0, f64::max)
}

/// The CPU's and the GPU's images of one case from the same tables, and the tables.
fn render_both(
    ctx: &'static skyglow_gpu::GpuContext,
    case: &Case,
) -> (
    Arc<Sky>,
    skyglow_core::Rendered,
    skyglow_core::Rendered,
    f64,
) {
    let sky = Arc::new(Sky::prepare(
        &case.scene,
        &RenderPlan::everything(&case.scene),
    ));
    let params = FastParams {
        tolerance: TOLERANCE,
    };
    let frame = Frame::whole(case.camera, case.size.0, case.size.1);
    let fast = FastSky::build(&sky, &params);
    if case.name.starts_with("heights") {
        assert!(
            fast.fields().iter().any(|f| f.height_nodes() > 1),
            "{}: no field over heights",
            case.name
        );
    }
    if case.name.starts_with("cluster") {
        assert!(
            fast.fields().iter().any(|f| f.export().row_factor > 1),
            "{}: no field with rows finer than its kernel's",
            case.name
        );
    }
    let mut renderer = GpuRenderer::new(ctx).expect("a renderer");
    renderer.prepare_tables(&sky, &fast).expect("uploads");
    let (gpu, timing) = renderer
        .render_to_end(&frame, &no_progress)
        .unwrap_or_else(|e| panic!("{}: {e}", case.name));
    // Tiles of 37 pixels cut rows and the horizon band anywhere: the same image.
    let mut tiled = GpuRenderer::with_options(
        ctx,
        skyglow_gpu::RendererOptions {
            max_tile_pixels: 37,
            ..skyglow_gpu::RendererOptions::default()
        },
    )
    .expect("a renderer");
    tiled.prepare_tables(&sky, &fast).expect("uploads");
    let (parts, timing_tiled) = tiled.render_to_end(&frame, &no_progress).expect("renders");
    assert!(timing_tiled.tiles > 50, "{} tiles", timing_tiled.tiles);
    assert_eq!(parts, gpu, "{}: tiling changed the image", case.name);
    let cpu = CpuRenderer::new(Evaluator::Tables(std::sync::Arc::new(fast)))
        .render(&frame, &no_progress, &never_cancelled)
        .expect("never cancelled");
    (sky, cpu, gpu, timing.gpu_seconds)
}

fn check(name: &str, stats: &ImageErrors) {
    assert_eq!(stats.mask_mismatches, 0, "{name}: sky masks differ");
    assert!(stats.compared > 0, "{name}: nothing compared");
    assert!(
        stats.p99 <= P99 && stats.max <= TOLERANCE,
        "{name}: GPU against CPU tables {} (p99 bound {P99:e}, max bound {TOLERANCE})",
        stats.describe()
    );
}

#[test]
fn fast_from_tables_renders_on_the_gpu_as_on_the_cpu() {
    let Some(ctx) = gpu() else { return };
    let mut lines = Vec::new();
    for case in cases() {
        let (_, cpu, gpu, seconds) = render_both(ctx, &case);
        let stats = compare_images(&gpu.image, &cpu.image, FLOOR);
        lines.push(format!(
            "| {:9} | {}x{} | {} | evaluations GPU {} CPU {} | {:.0} ms GPU",
            case.name,
            case.size.0,
            case.size.1,
            stats.describe(),
            gpu.evaluations,
            cpu.evaluations,
            1e3 * seconds
        ));
        eprintln!("{}", lines.last().expect("a line"));
        check(case.name, &stats);
        // The bounds can fail: 1e-3 more light everywhere is caught by the p99 bound.
        let mut brighter = gpu.image.clone();
        brighter
            .luminance_cd_m2
            .iter_mut()
            .for_each(|v| *v *= 1.001);
        assert!(compare_images(&brighter, &cpu.image, FLOOR).p99 > P99);
    }
    eprintln!(
        "\nfast from tables, GPU against CPU:\n{}\n",
        lines.join("\n")
    );
}

#[test]
fn fast_from_tables_on_the_gpu_keeps_the_tolerance_against_the_reference() {
    let Some(ctx) = gpu() else { return };
    let reference = Method::from_name("reference").expect("reference");
    for case in cases() {
        let (sky, _, gpu, _) = render_both(ctx, &case);
        let frame = Frame::whole(case.camera, case.size.0, case.size.1);
        let (w, h) = case.size;
        let peak = gpu
            .image
            .luminance_cd_m2
            .iter()
            .fold(0f32, |a, &b| a.max(b)) as f64;
        let mut worst: f64 = 0.0;
        let mut sampled = 0;
        // A stratified sample: every 7th pixel of every 4th row, the bottom row always (the
        // horizon band, where a field's towns are evaluated directly); for the region's 2,100
        // towns (each reference pixel integrates every one) every 12th of the bottom and the
        // middle rows.
        let large = case.scene.cities.len() > 200;
        let (row_step, column_step) = if large { (h / 2, 12) } else { (4, 7) };
        for y in (0..h).step_by(row_step).chain([h - 1]) {
            for x in (y % 7..w).step_by(column_step) {
                let Some(dir) = frame.direction(x, y) else {
                    continue;
                };
                let want = sky.eval(dir, &reference).luminance_cd_m2;
                if want < FLOOR * peak {
                    continue;
                }
                let got = f64::from(gpu.image.get(x, y));
                worst = worst.max((got - want).abs() / want);
                sampled += 1;
            }
        }
        eprintln!(
            "{}: {sampled} pixels against the reference, max relative error {worst:.2e}",
            case.name
        );
        assert!(
            sampled >= 10,
            "{}: only {sampled} pixels sampled",
            case.name
        );
        assert!(
            worst <= TOLERANCE + F32_DIRECT,
            "{}: {worst:.3e} against the reference",
            case.name
        );
    }
}

#[test]
fn the_twin_lookups_read_the_uploaded_tables_as_the_core_does() {
    // No GPU needed: the f32 twins of the WGSL lookups over the uploaded words against the core's
    // f64 lookups of the same tables, on a grid of directions (the packing and the formulas).
    use skyglow_gpu::tables::{NO_TABLE, TablesUpload};
    use skyglow_gpu::twin;
    let params = FastParams {
        tolerance: TOLERANCE,
    };
    for case in cases() {
        let sky = Sky::prepare(&case.scene, &RenderPlan::everything(&case.scene));
        let fast = FastSky::build(&sky, &params);
        let up = TablesUpload::new(&sky, &fast, u64::MAX).expect("uploads");
        if case.name == "region-2100" {
            let bands: Vec<BandRule> = fast.fields().iter().map(|f| f.band).collect();
            assert_eq!(
                bands,
                [BandRule::Rows, BandRule::PerTown],
                "both kinds of field"
            );
        }
        let tables: Vec<_> = fast.tables().iter().flatten().collect();
        let mut worst: f64 = 0.0;
        let mut compared = 0;
        // Lookups that fell back to the direct rule on one side only (a direct zone's or the first
        // row's edge decided the other way in f32).
        let mut flipped = 0;
        for k in 0..=40 {
            for a in 0..72 {
                let zenith = (k as f64 / 40.0 * 89.9f64).to_radians();
                let azimuth = (a as f64 * 5.0 + 0.3f64).to_radians();
                let dir = skyglow_core::sky::Direction {
                    zenith_rad: zenith,
                    azimuth_rad: azimuth,
                };
                for (s, table) in tables.iter().enumerate() {
                    let h = up.words[up.table_directory as usize + s];
                    assert_ne!(h, NO_TABLE);
                    let got = twin::city_table_lookup(&up.words, h, zenith as f32, azimuth as f32);
                    match table.value(dir) {
                        None => flipped += usize::from(got[0] != 0.0),
                        Some(_) if got[0] == 0.0 => flipped += 1,
                        Some(want) if want > 1e-3 * table.faint_bound() => {
                            worst = worst.max((f64::from(got[1]) - want).abs() / want);
                            compared += 1;
                        }
                        Some(_) => {}
                    }
                }
                let mut member = 0;
                for (i, field) in fast.fields().iter().enumerate() {
                    let f = up.words[up.field_directory as usize + i];
                    // Every 17th town's interpolated kernel (the horizon band's light), in the
                    // fields that sum their band per town (the others' towns are not members).
                    let per_town = field.band == BandRule::PerTown;
                    let band_sources = if per_town { field.members.len() } else { 0 };
                    for (c, source) in field.export().sources[..band_sources].iter().enumerate() {
                        if (member + c) % 17 == 0 {
                            let (t, spread) = field.member_kernel_spread(c, dir);
                            let want = source.0 * t;
                            let data = field.export();
                            let want_bound =
                                source.0 * (data.band_spread_factor * spread + data.band_noise * t);
                            let p = skyglow_gpu::layout::GpuTablesParams {
                                members: up.members,
                                field_directory: up.field_directory,
                                ..bytemuck::Zeroable::zeroed()
                            };
                            let [got, got_bound, _] = twin::member_light(
                                &up.words,
                                &p,
                                (member + c) as u32,
                                zenith as f32,
                                azimuth as f32,
                            );
                            // Relative to what the town adds to its field there, at least a
                            // millionth of the field and the town's share of its rings' floor (a
                            // town at its kernel's floor is nothing: below a lone cluster's
                            // horizon edges f32's exp(ln floor) − floor is all there is); the
                            // bound likewise (a difference of two f32 values).
                            let seen = want
                                .max(1e-6 * field.value(dir))
                                .max(source.0 * rings_floor(&data.kernel, source.2));
                            worst = worst.max((f64::from(got) - want).abs() / seen);
                            worst = worst.max((f64::from(got_bound) - want_bound).abs() / seen);
                            compared += 2;
                        }
                    }
                    member += band_sources;
                    if !per_town
                        || 90f64.to_radians() - zenith
                            >= skyglow_core::fast::field::HORIZON_BAND_RAD
                    {
                        let want = field.value(dir);
                        let got = twin::field_value(&up.words, f, zenith as f32, azimuth as f32);
                        // At least the field's floor under ln S (f32's ln S is that floor's
                        // rounding where the sky is dark: below a lone cluster's edges).
                        let seen = want.max(field.export().floor);
                        worst = worst.max((f64::from(got) - want).abs() / seen);
                        compared += 1;
                    }
                }
            }
        }
        eprintln!(
            "{}: {compared} lookups, twin against core max relative {worst:.2e}, {flipped} \
             fallbacks on one side only",
            case.name
        );
        assert!(compared > 1000, "{}: {compared} lookups", case.name);
        assert!(
            flipped * 1000 < compared,
            "{}: {flipped} flipped",
            case.name
        );
        // f32 directions: an azimuth rounded by 2e-7 rad is a quarter of a percent of a cell of
        // a field row of 65,536 samples (3e-4 allows for the slope of ln S across it).
        assert!(worst < 3e-4, "{}: {worst:e}", case.name);
    }
}

#[test]
fn tables_over_the_binding_limit_are_refused_with_their_size() {
    // The tables go to the GPU in one binding: over the adapter's limit (here capped to 4 KiB,
    // as lavapipe's 128 MiB would be by a huge scene) they are refused, saying what and how big.
    let Some(ctx) = gpu() else { return };
    let scene = Scene::default();
    let sky = Sky::prepare(&scene, &RenderPlan::everything(&scene));
    let fast = FastSky::build(
        &sky,
        &FastParams {
            tolerance: TOLERANCE,
        },
    );
    let options = skyglow_gpu::RendererOptions {
        max_tile_bytes: Some(4096),
        ..skyglow_gpu::RendererOptions::default()
    };
    let mut renderer = GpuRenderer::with_options(ctx, options).expect("a renderer");
    match renderer.prepare_tables(&sky, &fast) {
        Err(skyglow_gpu::GpuError::BufferTooLarge { what, bytes, limit }) => {
            assert!(what.contains("tables"), "{what}");
            assert!(bytes > limit && limit == 4096, "{bytes} > {limit}");
        }
        other => panic!("expected BufferTooLarge, got {other:?}"),
    }
    // Under the adapter's own limit the same tables go up.
    GpuRenderer::new(ctx)
        .expect("a renderer")
        .prepare_tables(&sky, &fast)
        .expect("uploads");
}
