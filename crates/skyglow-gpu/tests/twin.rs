//! The f32 twin (the shaders' formulation, on the CPU) against the core's f64 over hard inputs:
//! horizon zenith angles 85–90°, β → 0, D from 0.01 to 1000 km, K = 0..5, observer heights
//! 0..5 km, near-horizontal X→Q paths and long paths where exp underflows. No GPU needed.
//! Run with `--nocapture` to see the error table.

mod common;

use common::{TABLE_HEADER, Table, rel};
use skyglow_core::scene::City;
use skyglow_core::{EffectSetting, Method, Scene, Sky};
use skyglow_gpu::layout::{GpuCity, GpuMethod, tag};
use skyglow_gpu::twin;
use skyglow_model::atmosphere::{AerosolPhase, rayleigh_phase};
use skyglow_model::extinction::{
    ColumnRule, curved_column_km, flat_column_km, one_minus_exp_ratio,
};
use skyglow_model::geometry::{Earth, ElementPosition};
use skyglow_model::integrand::LineIntegrand;
use skyglow_model::methods::{LineContext, line_integral};

/// One city `d` km due north of an observer at `a` km, K = `k`, on a flat or curved Earth.
fn sky(d: f64, a: f64, k: f64, curved: bool, phase: AerosolPhase) -> Sky {
    let mut scene = Scene::default();
    scene.observer.altitude_km = a;
    scene.atmosphere.k = k;
    scene.atmosphere.aerosol_phase = phase;
    scene.effects.earth_curvature = if curved {
        EffectSetting::On
    } else {
        EffectSetting::Off
    };
    scene.cities = vec![City::point("X", 0.0, d, 1.0e5)];
    Sky::prepare(&scene, &skyglow_core::RenderPlan::for_scene(&scene))
}

/// `x` rounded to f32 and back: the core is given exactly the inputs the twin gets, so that the
/// tables measure the f32 formulation, not the rounding of the inputs (an f32 zenith angle near
/// the horizon is itself only good to 6e-8 rad; the render parity tests include that).
fn r32(x: f64) -> f64 {
    f64::from(x as f32)
}

const DISTANCES: [f64; 9] = [0.01, 0.1, 1.0, 2.0, 10.0, 50.0, 100.0, 300.0, 1000.0];
const ZENITHS: [f64; 10] = [0.0, 30.0, 60.0, 85.0, 87.0, 88.0, 89.0, 89.5, 89.9, 89.99];
const BETAS: [f64; 8] = [0.0, 1e-3, 0.5, 2.0, 10.0, 45.0, 90.0, 180.0];

fn scalar_tables() -> Vec<(Table, f64, f64, &'static str)> {
    let mut g = Table::new("one_minus_exp_ratio");
    for x in [
        0.0, 1e-9, -1e-9, 1e-6, 1e-4, 0.01, -0.01, 0.1, 0.3, 0.49, 0.4999, 0.5, 0.5001, 0.51, 1.0,
        2.0, 5.0, 30.0, 100.0, 1e4, -0.3, -0.6, -5.0,
    ] {
        let x = r32(x);
        let want = one_minus_exp_ratio(x);
        let got = f64::from(twin::one_minus_exp_ratio(x as f32));
        g.push(rel(got, want, 1e-300), || format!("x={x}"));
    }
    let mut flat = Table::new("flat_column_km");
    let mut curved = Table::new("curved_column_km (R=6371)");
    for k in [0.104, 0.716, 0.952] {
        for h0 in [0.0, 1.0, 5.0] {
            for l in [0.01, 1.0, 30.0, 100.0, 300.0, 1000.0, 1.0e4] {
                // Grazing paths (1e-4 to 1e-2) are where the core splits the column at its
                // branch point into graded panels.
                for mu in [
                    0.0, 1e-6, 1e-4, 3e-4, 1e-3, 1.7e-3, 1e-2, 0.0349, 0.087, 0.5, 1.0,
                ] {
                    let (k, h0, l, mu) = (r32(k), r32(h0), r32(l), r32(mu));
                    let want = flat_column_km(k, h0, l, mu);
                    let got = f64::from(twin::flat_column_km(
                        k as f32, h0 as f32, l as f32, mu as f32,
                    ));
                    flat.push(rel(got, want, 1e-30), || {
                        format!("k={k} h0={h0} L={l} mu={mu}")
                    });
                    let rule = ColumnRule::REFERENCE;
                    let want = curved_column_km(k, 6371.0, h0, l, mu, rule);
                    let got = f64::from(twin::curved_column_km(
                        k as f32,
                        6371.0,
                        h0 as f32,
                        l as f32,
                        mu as f32,
                        rule.nodes as u32,
                        rule.max_efolds as f32,
                    ));
                    curved.push(rel(got, want, 1e-30), || {
                        format!("k={k} h0={h0} L={l} mu={mu}")
                    });
                }
            }
        }
    }
    let mut phase = Table::new("rayleigh_phase, AerosolPhase::value");
    for w in [
        0.0, 1.0, 5.0, 9.999, 10.001, 30.0, 60.0, 89.999, 90.001, 110.0, 123.999, 124.001, 150.0,
        179.0, 180.0,
    ] {
        let r = r32(f64::to_radians(w));
        phase.push(
            rel(
                f64::from(twin::rayleigh_phase(r.cos() as f32)),
                rayleigh_phase(r.cos()),
                0.0,
            ),
            || format!("rayleigh w={w}"),
        );
        for (p, t) in [
            (AerosolPhase::Garstang1986, tag::PHASE_GARSTANG1986),
            (AerosolPhase::Garstang1991, tag::PHASE_GARSTANG1991),
        ] {
            let got = f64::from(twin::aerosol_phase_value(t, r as f32));
            phase.push(rel(got, p.value(r), 0.0), || format!("{p:?} w={w}"));
            let got = f64::from(twin::aerosol_phase_sup_beyond(t, r as f32));
            phase.push(rel(got, p.sup_beyond(r), 0.0), || {
                format!("{p:?} sup_beyond w={w}")
            });
        }
    }
    vec![
        (
            g,
            1e-6,
            1e-6,
            "a 9-term series near 0, exp beyond: a few ulps",
        ),
        (
            flat,
            1e-6,
            5e-6,
            "exp(-k h0) L g(x): a few ulps; exp(-k h0) of h0 = 5 km and k L up to 1e4",
        ),
        (
            curved,
            1e-6,
            1e-5,
            "f32 heights of a 6371 km sphere (|P| - R without cancellation); grazing paths in \
             graded panels from the branch point, as the core",
        ),
        (
            phase,
            1e-6,
            2e-6,
            "exp of arguments up to 9: exp's f32 error times the argument",
        ),
    ]
}

/// The integrand along every hard line, at points that matter: just past u0, u* and u* ± s_min,
/// beyond the element, and far out where exp underflows.
fn integrand_tables() -> (Table, Table, Table) {
    let mut values = Table::new("LineIntegrand::value");
    let mut tails = Table::new("LineIntegrand::tail_bound");
    let mut breaks = Table::new("LineIntegrand::breakpoints");
    for curved in [true, false] {
        for k in [0.0, 1.0, 5.0] {
            for a in [0.0, 0.5, 5.0] {
                for d in DISTANCES {
                    let sky = sky(r32(d), r32(a), k, curved, AerosolPhase::Garstang1986);
                    let c = &sky.cities[0];
                    let g = GpuCity::from(c);
                    for z in ZENITHS {
                        for b in BETAS {
                            let (zr, br) = (r32(z.to_radians()), r32(b.to_radians()));
                            let pos = ElementPosition {
                                distance_km: c.distance_km,
                                observer_height_km: c.observer_height_km,
                            };
                            let f = LineIntegrand::new(&c.optics, zr, br, pos);
                            let tf = twin::line_integrand_new(
                                &g.optics,
                                zr as f32,
                                br as f32,
                                c.distance_km as f32,
                                c.observer_height_km as f32,
                            );
                            let l = f.line.element_distance_km;
                            let case = |u: f64| {
                                format!(
                                    "{} K={k} A={a} D={d} z={z} b={b} u={u:.4e}",
                                    if curved { "curved" } else { "flat" }
                                )
                            };
                            if !f.line.visible {
                                continue;
                            }
                            let s0 = f.line.start_km;
                            let us = f.line.closest_approach_km;
                            let sm = f.line.miss_distance_km;
                            for u in [
                                s0 * (1.0 + 1e-4) + 1e-4,
                                us,
                                us - sm,
                                us + sm,
                                us + 10.0 * sm,
                                2.0 * l + 1.0,
                                100.0,
                                1000.0,
                                1.0e4,
                            ] {
                                let u = r32(u);
                                if u <= s0 || u >= f.end_km {
                                    continue;
                                }
                                let want = f.value(u);
                                let got =
                                    f64::from(twin::line_integrand_value(&g.optics, &tf, u as f32));
                                // Below 1e-30 cd km^-3 (far below any visible luminance) f32
                                // underflows; absolute errors there are counted against 1e-30.
                                values.push(rel(got, want, 1e-30), || case(u));
                            }
                            for upper in [2.0 * l + 1.0, 10.0 * l + 10.0, 1000.0] {
                                let upper = r32(upper);
                                let want = f.tail_bound(upper);
                                if !want.is_finite() || upper >= f.end_km {
                                    continue;
                                }
                                let got = f64::from(twin::line_integrand_tail_bound(
                                    &g.optics,
                                    &tf,
                                    upper as f32,
                                ));
                                tails.push(rel(got, want, 1e-30), || case(upper));
                            }
                            let want = f.breakpoints();
                            let got = twin::line_integrand_breakpoints(&g.optics, &tf);
                            // Both lists, compared point by point against the scale of the line.
                            let scale = l.max(1.0);
                            let e = if want.len() == got.count as usize {
                                want.iter()
                                    .zip(&got.points)
                                    .map(|(w, g)| (f64::from(*g) - w).abs() / scale.max(w.abs()))
                                    .fold(0.0, f64::max)
                            } else {
                                1.0
                            };
                            breaks.push(e, || {
                                format!("{} got {:?}", case(0.0), &got.points[..got.count as usize])
                            });
                        }
                    }
                }
            }
        }
    }
    (values, tails, breaks)
}

/// Line integrals by every method over a subset of the hard lines.
fn line_integral_tables() -> Vec<(Table, Table)> {
    let mut out = Vec::new();
    for name in ["uniform", "paper", "fast"] {
        let method = Method::from_name(name).expect("a method");
        let gm = GpuMethod::new(&method).expect("a GPU method");
        let mut values = Table::new(&format!("{name}::line_integral"));
        let mut evals = Table::new(&format!("{name} evaluations"));
        let mut coin_flips = 0usize;
        for curved in [true, false] {
            for k in [0.0, 1.0, 5.0] {
                for a in [0.0, 5.0] {
                    // 300 to 1000 km: far cities, whose light the fast rule's ladder resolves.
                    for d in [0.01, 1.0, 10.0, 100.0, 300.0, 600.0, 1000.0] {
                        let sky = sky(r32(d), r32(a), k, curved, AerosolPhase::Garstang1991);
                        let c = &sky.cities[0];
                        let g = GpuCity::from(c);
                        for z in [0.0, 60.0, 85.0, 89.0, 89.9] {
                            for b in [0.0, 0.5, 10.0, 90.0, 180.0] {
                                let (zr, br) = (r32(f64::to_radians(z)), r32(f64::to_radians(b)));
                                let pos = ElementPosition {
                                    distance_km: c.distance_km,
                                    observer_height_km: c.observer_height_km,
                                };
                                let f = LineIntegrand::new(&c.optics, zr, br, pos);
                                let context = LineContext {
                                    zenith: zr,
                                    beta: br,
                                    position: pos,
                                };
                                if core_drops_its_u0_sample(&f) {
                                    coin_flips += 1;
                                    continue;
                                }
                                let want = line_integral(&method, &f, &context);
                                let got = twin::method_line_integral(
                                    &g.optics,
                                    zr as f32,
                                    br as f32,
                                    c.distance_km as f32,
                                    c.observer_height_km as f32,
                                    &gm,
                                );
                                let case = || {
                                    format!(
                                        "{} K={k} A={a} D={d} z={z} b={b}: {} vs {}",
                                        if curved { "curved" } else { "flat" },
                                        got.value,
                                        want.value
                                    )
                                };
                                // Below 1e-6 cd km^-2 (1e-12 cd/m2, eight orders below the natural
                                // sky) a line is invisible; errors there count against 1e-6.
                                values.push(rel(f64::from(got.value), want.value, 1e-6), case);
                                evals.push(
                                    rel(f64::from(got.evaluations), want.evaluations as f64, 1.0),
                                    || format!("D={d} z={z} b={b} K={k} A={a} curved={curved}"),
                                );
                            }
                        }
                    }
                }
            }
        }
        eprintln!(
            "{name}: {coin_flips} lines left out where the core drops its own sample at u0 \
             (cos ψ rounds to −1e-18 there; the twin measures s cos ψ from u0 and keeps it)"
        );
        out.push((values, evals));
    }
    out
}

/// Whether the core's integrand is 0 at the start of the line but not just after it: its
/// s cos ψ = plane + u0·rise rounds to a tiny negative number at u0, a coin flip that drops the
/// first sample of `uniform` and `paper` (the twin measures s cos ψ from u0 and always keeps it).
fn core_drops_its_u0_sample(f: &LineIntegrand) -> bool {
    let s = f.line.start_km;
    f.line.visible && s > 0.0 && f.value(s) == 0.0 && f.value(s + 1e-9 * (1.0 + s)) > 0.0
}

#[test]
fn the_f32_twin_follows_the_core_on_hard_inputs() {
    let mut problems = Vec::new();
    let mut rows = vec![TABLE_HEADER.to_string()];
    for (t, p99, max, reason) in scalar_tables() {
        rows.push(t.row());
        if let Err(e) = t.check(p99, max, reason) {
            problems.push(e);
        }
    }
    let (values, tails, breaks) = integrand_tables();
    for (t, p99, max, reason) in [
        (
            &values,
            2e-4,
            1e-3,
            "grazing lines (z ≥ 89.9°) through the element: s cos ψ and s_min are small \
             differences of f32 terms there",
        ),
        (
            &tails,
            1e-4,
            1e-3,
            "a bound: its columns and atan2 in f32; it only decides where the tail stops",
        ),
        (
            &breaks,
            1e-5,
            1e-3,
            "u* − s_min cot ω and h/cos z in f32, relative to the line's scale",
        ),
    ] {
        rows.push(t.row());
        if let Err(e) = t.check(p99, max, reason) {
            problems.push(e);
        }
    }
    for (values, evals) in line_integral_tables() {
        rows.push(values.row());
        rows.push(evals.row());
        if let Err(e) = values.check(
            1e-4,
            1e-2,
            "samplers follow their samples: a paper split decided by a hair moves the sum by \
             that trapezoid's error",
        ) {
            problems.push(e);
        }
    }
    eprintln!("\nf32 twin against the core's f64:\n{}\n", rows.join("\n"));
    assert!(problems.is_empty(), "{}", problems.join("\n"));
}

#[test]
fn the_twin_table_check_catches_a_one_percent_error() {
    // The comparator above can fail: a 1 % error in every case is far outside every row.
    let mut t = Table::new("perturbed");
    for x in [0.1, 0.5, 2.0] {
        let want = one_minus_exp_ratio(x);
        let got = f64::from(twin::one_minus_exp_ratio(x as f32)) * 1.01;
        t.push(rel(got, want, 0.0), || format!("x={x}"));
    }
    assert!(t.check(1e-4, 1e-3, "negative test").is_err());
}

#[test]
fn curved_geometry_in_f32_matches_the_core_sight_line() {
    // SightLine::new and at() directly, including β → 0 where s_min is a tiny difference.
    let mut t = Table::new("SightLine");
    for d in DISTANCES {
        for z in ZENITHS {
            for b in BETAS {
                let (zr, br) = (r32(z.to_radians()), r32(b.to_radians()));
                let d = r32(d);
                let pos = ElementPosition {
                    distance_km: d,
                    observer_height_km: 0.3,
                };
                let line = skyglow_model::geometry::SightLine::new(
                    zr,
                    br,
                    pos,
                    Earth::Curved {
                        sphere_radius_km: 6371.0,
                    },
                );
                let tl = twin::sight_line_new(
                    zr as f32,
                    br as f32,
                    d as f32,
                    0.3,
                    tag::EARTH_CURVED,
                    6371.0,
                );
                let l = line.element_distance_km;
                // Absolute errors in units of the line's own scale.
                for (got, want) in [
                    (tl.closest_approach_km, line.closest_approach_km),
                    (tl.element_distance_km, line.element_distance_km),
                ] {
                    t.push(rel(f64::from(got), want, l), || {
                        format!("D={d} z={z} b={b}")
                    });
                }
                // s_min relative to itself where it is above f32's angular resolution times l.
                let sm = line.miss_distance_km;
                t.push(rel(f64::from(tl.miss_distance_km), sm, 1e-6 * l), || {
                    format!("s_min D={d} z={z} b={b}")
                });
            }
        }
    }
    eprintln!("{}\n{}", TABLE_HEADER, t.row());
    t.check(
        1e-5,
        1e-3,
        "f32 angles: 6e-8 rad of z or β against the line's own angle to X",
    )
    .unwrap_or_else(|e| panic!("{e}"));
}
