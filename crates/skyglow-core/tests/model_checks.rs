//! docs/model.md's normalisation checks, the K = 1 extinction figures, the analytic geometry check, the
//! other tabulated sensitivities (T3, T5, T6, §6.2), and the reference's own error estimate.

mod common;
use common::*;
use skyglow_core::Method;
use skyglow_core::scene::{CityOutput, EffectSetting};
use skyglow_model::atmosphere::{AerosolPhase, Atmosphere, KReference, rayleigh_phase};
use skyglow_model::emission::{Emission, PSI4_NORMALISATION};
use skyglow_model::geometry::{Earth, ElementPosition, SightLine};
use skyglow_model::integrand::LineFunction;
use skyglow_model::methods::{FastParams, ReferenceParams, fast, reference};
use skyglow_model::quadrature::integrate_adaptive;
use std::f64::consts::{FRAC_PI_2, PI};

/// ∫ over the sphere of a function of the polar angle, 2π ∫ f(ω) sin ω dω.
fn sphere_integral(f: impl Fn(f64) -> f64, kinks_deg: &[f64]) -> f64 {
    let mut points = vec![0.0];
    points.extend(kinks_deg.iter().map(|d| d.to_radians()));
    points.push(PI);
    2.0 * PI * integrate_adaptive(&points, 1e-12, 0.0, 1000, |w| f(w) * w.sin()).value
}

#[test]
fn rayleigh_phase_integrates_to_one() {
    let v = sphere_integral(|w| rayleigh_phase(w.cos()), &[]);
    assert!((v - 1.0).abs() < 1e-10, "{v}");
}

#[test]
fn garstang_aerosol_phase_functions_integrate_to_the_published_values() {
    let f86 = sphere_integral(|w| AerosolPhase::Garstang1986.value(w), &[10.0, 90.0]);
    let f91 = sphere_integral(|w| AerosolPhase::Garstang1991.value(w), &[10.0, 124.0]);
    println!("integral of f1986 = {f86:.6}, f1991 = {f91:.6}");
    assert!((f86 - 0.99999).abs() < 1e-4, "f1986 {f86}");
    assert!((f91 - 1.0027).abs() < 1e-4, "f1991 {f91}");
    // The values at the regime changes quoted in docs/model.md 6.3.
    let at = |p: AerosolPhase, d: f64| p.value(d.to_radians());
    assert!((at(AerosolPhase::Garstang1986, 10.0) - 0.5968).abs() < 1e-4);
    assert!((at(AerosolPhase::Garstang1986, 90.0) - 0.0200).abs() < 1e-4);
    assert!((at(AerosolPhase::Garstang1991, 10.0) - 0.9341).abs() < 1e-4);
    assert!((at(AerosolPhase::Garstang1991, 10.0001) - 0.9349).abs() < 1e-4);
    assert!((at(AerosolPhase::Garstang1991, 124.0) - 0.00976).abs() < 1e-5);
    assert!((at(AerosolPhase::Garstang1991, 124.0001) - 0.01000).abs() < 1e-5);
}

#[test]
fn psi4_normalisation_is_one_over_the_integral_of_psi4_sin_psi() {
    let integral =
        integrate_adaptive(&[0.0, FRAC_PI_2], 1e-14, 0.0, 100, |p| p.powi(4) * p.sin()).value;
    assert!((1.0 / integral - PSI4_NORMALISATION).abs() < 1e-12);
    assert!(
        (PSI4_NORMALISATION - 0.554316).abs() < 1e-6,
        "{PSI4_NORMALISATION}"
    );
}

#[test]
fn emission_integrates_over_the_upper_hemisphere_to_lp_times_f_plus_g_one_minus_f() {
    for &(lp, f, g) in &[
        (1e9, 0.10, 0.15),
        (3e7, 0.15, 0.15),
        (1.0, 1.0, 0.0),
        (5.0, 0.0, 1.0),
        (2e6, 0.3, 0.05),
    ] {
        let e = Emission::from_total_output(lp, f, g);
        let flux = 2.0
            * PI
            * integrate_adaptive(&[0.0, FRAC_PI_2], 1e-13, 0.0, 100, |p| {
                e.intensity_cd(p, p.cos()) * p.sin()
            })
            .value;
        let want = lp * (f + g * (1.0 - f));
        assert!(
            (flux - want).abs() <= 1e-4 * want,
            "LP={lp} F={f} G={g}: {flux} vs {want}"
        );
        assert!((e.upward_flux_lm() - want).abs() <= 1e-10 * want);
    }
}

#[test]
fn k1_extinction_is_0_33_0_21_0_15_mag_and_visibility_26_km() {
    let k1 = Atmosphere::default();
    let table = [(0.0, 0.332), (1.0, 0.213), (2.0, 0.149)];
    for (altitude, mag) in table {
        let got = k1.vertical_extinction_mag(altitude);
        println!("K=1 vertical extinction from {altitude} km: {got:.4} mag (docs/model.md {mag})");
        assert!((got - mag).abs() < 0.0015, "{altitude} km: {got}");
    }
    let vis = k1.sea_level_visibility_km();
    assert!((vis - 26.1).abs() < 0.1, "visibility {vis}");
    // Cinzano's published, rounded figures.
    assert_eq!(format!("{:.2}", k1.vertical_extinction_mag(0.0)), "0.33");
    assert_eq!(format!("{:.2}", k1.vertical_extinction_mag(1.0)), "0.21");
    assert_eq!(format!("{:.2}", k1.vertical_extinction_mag(2.0)), "0.15");
    assert_eq!(format!("{vis:.0}"), "26");
    // The rest of docs/model.md 6.1's derived table, and K = 0.35 → 65 km.
    for (k, mag, vis_km) in [
        (0.5, 0.232, 48.0),
        (2.0, 0.510, 13.6),
        (3.0, 0.662, 9.2),
        (0.35, f64::NAN, 65.0),
    ] {
        let a = Atmosphere {
            k,
            ..Atmosphere::default()
        };
        if mag.is_finite() {
            assert!(
                (a.vertical_extinction_mag(0.0) - mag).abs() < 0.0015,
                "K={k}"
            );
        }
        assert!(
            (a.sea_level_visibility_km() - vis_km).abs() < 0.01 * vis_km,
            "K={k}: {}",
            a.sea_level_visibility_km()
        );
    }
    // The sea-level convention only: the city convention changes the figure at altitude.
    let city = Atmosphere {
        k_reference: KReference::City,
        ..Atmosphere::default()
    };
    assert!((city.vertical_extinction_mag(1.0) - 0.213).abs() > 0.01);
}

/// Isotropic emission I0, a uniform isotropic scatterer β and no extinction, up to a distance U:
/// along the zenith from the ground at D the integral is I0 β/(4π) ∫₀^U du/(D² + u²), which is
/// I0 β/(4π) atan(U/D)/D, and tends to I0 β / (8 D) (docs/model.md 11.2's geometry check).
struct IsotropicTest {
    line: SightLine,
    i0_beta_over_4pi: f64,
    end_km: f64,
}

impl LineFunction for IsotropicTest {
    fn line(&self) -> &SightLine {
        &self.line
    }
    fn end_km(&self) -> f64 {
        self.end_km
    }
    fn value(&self, u: f64) -> f64 {
        let s = self.line.at(u).s_km;
        if u > self.end_km {
            0.0
        } else {
            self.i0_beta_over_4pi / (s * s)
        }
    }
    fn breakpoints(&self) -> Vec<f64> {
        vec![0.0, self.end_km]
    }
    fn tail_bound(&self, _upper_km: f64) -> f64 {
        0.0
    }
}

#[test]
fn analytic_geometry_check_b_equals_i0_beta_over_8d() {
    let (i0, beta, end_km) = (1.0e6, 0.0117, 1.0e7);
    for &d in &[0.05, 1.0, 7.0, 120.0] {
        for earth in [
            Earth::Flat,
            Earth::Curved {
                sphere_radius_km: 6371.0,
            },
        ] {
            let line = SightLine::new(
                0.0,
                0.0,
                ElementPosition {
                    distance_km: d,
                    observer_height_km: 0.0,
                },
                earth,
            );
            let f = IsotropicTest {
                line,
                i0_beta_over_4pi: i0 * beta / (4.0 * PI),
                end_km,
            };
            // The closed form for a line at angle θ to the element: ∫ du / (s_min² + (u − u*)²).
            let (smin, ustar) = (line.miss_distance_km, line.closest_approach_km);
            let exact = f.i0_beta_over_4pi
                * (((end_km - ustar) / smin).atan() + (ustar / smin).atan())
                / smin;
            if earth == Earth::Flat {
                let limit = i0 * beta / (8.0 * d);
                // U = 1e7 km leaves atan(U/D) short of π/2 by D/U.
                assert!(
                    (exact - limit).abs() < 2.0 * d / end_km * limit,
                    "B = I0 beta / 8D: {exact} vs {limit}"
                );
            }
            let r = reference::line_integral(&f, 1e-10);
            assert!(
                (r.value - exact).abs() < 1e-9 * exact,
                "reference D={d} {earth:?}: {} vs {exact}",
                r.value
            );
            assert!(
                r.error >= (r.value - exact).abs(),
                "the estimate must cover the error"
            );
            let fast = fast::direct_line_integral(&f, FastParams { tolerance: 1e-4 }.rule());
            assert!(
                (fast.value - exact).abs() < 1e-4 * exact,
                "fast D={d}: {} vs {exact}",
                fast.value
            );
        }
    }
}

#[test]
fn t3_each_emission_term_alone_and_cinzanos_normalisation() {
    // Per 1e9 upward lm in that term, zenith, flat, K = 1: (D, Lambertian DS on, off, ψ⁴ on, off).
    let rows = [
        (2.0, 4.505e4, 3.713e4, 6.081e4, 4.897e4),
        (5.0, 7983.0, 6045.0, 1.568e4, 1.03e4),
        (10.0, 1792.0, 1276.0, 4393.0, 2350.0),
        (20.0, 320.9, 214.3, 903.0, 408.0),
        (50.0, 20.70, 12.15, 74.88, 32.63),
        (100.0, 1.714, 0.8514, 9.730, 3.937),
    ];
    for (d, lam_on, lam_off, psi_on, psi_off) in rows {
        for (f, g, ds, want) in [
            (0.0, 1.0, true, lam_on),
            (0.0, 1.0, false, lam_off),
            (1.0, 0.0, true, psi_on),
            (1.0, 0.0, false, psi_off),
        ] {
            let mut scene = standard_scene(d);
            scene.emission.f = f;
            scene.emission.g = g;
            scene.cities[0].output = CityOutput::Population { population: 1e6 };
            scene.effects.double_scattering = if ds {
                EffectSetting::On
            } else {
                EffectSetting::Off
            };
            let got = nanolamberts(&scene, 0.0, 0.0, &reference());
            let rel = (got - want).abs() / want;
            println!("T3 D={d} F={f} G={g} DS={ds}: {got:.5} nL vs {want} ({rel:.2e})");
            // The table has 3-4 significant figures; 0.5 % as for T1.
            assert!(rel < 0.005, "T3 D={d} F={f} DS={ds}: {got} vs {want}");
        }
    }
    for (d, want) in [(10.0, 3198.0), (50.0, 49.99)] {
        let mut scene = standard_scene(d);
        scene.emission.f = 0.15;
        scene.emission.g = 0.15;
        scene.cities[0].output = CityOutput::UpwardFlux {
            upward_flux_lm: 1e9,
        };
        let got = nanolamberts(&scene, 0.0, 0.0, &reference());
        println!("Cinzano normalisation D={d}: {got:.3} nL vs {want}");
        assert!((got - want).abs() < 0.005 * want);
    }
}

#[test]
fn t5_t6_and_section_6_2_sensitivities() {
    let check = |what: &str, got: f64, want: f64, tol: f64| {
        let rel = (got - want).abs() / want;
        println!("{what}: {got:.4} nL vs {want} ({rel:.2e})");
        assert!(rel < tol, "{what}: {got} vs {want}");
    };
    // T6: observer height at D = 20 km, zenith.
    for (a, want) in [(0.0, 133.6), (0.5, 129.2), (2.0, 107.6)] {
        let mut scene = standard_scene(20.0);
        scene.observer.altitude_km = a;
        check(
            &format!("T6 observer at {a} km"),
            nanolamberts(&scene, 0.0, 0.0, &reference()),
            want,
            0.005,
        );
    }
    // T6: phase function at D = 20 km, z = 45° towards.
    let mut scene = standard_scene(20.0);
    check(
        "T6 f1986 z=45",
        nanolamberts(&scene, 45.0, 0.0, &reference()),
        633.8,
        0.005,
    );
    scene.atmosphere.aerosol_phase = AerosolPhase::Garstang1991;
    check(
        "T6 f1991 z=45",
        nanolamberts(&scene, 45.0, 0.0, &reference()),
        577.8,
        0.005,
    );
    // T5: b at 45° towards a city 100 km away, per 1e9 lm, K = 1 and K = 0.5.
    let mut scene = standard_scene(100.0);
    check(
        "T5 b45(100 km) K=1",
        nanolamberts(&scene, 45.0, 0.0, &reference()),
        3.33,
        0.005,
    );
    scene.atmosphere.k = 0.5;
    check(
        "T5 b45(100 km) K=0.5",
        nanolamberts(&scene, 45.0, 0.0, &reference()),
        6.38,
        0.005,
    );
    // §6.2: a city at 1.5 km, zenith at D = 50 km, in the two conventions of K.
    let mut scene = standard_scene(50.0);
    scene.cities[0].altitude_km = 1.5;
    scene.observer.altitude_km = 1.5;
    scene.atmosphere.k_reference = KReference::City;
    check(
        "6.2 city-level K",
        nanolamberts(&scene, 0.0, 0.0, &reference()),
        10.95,
        0.005,
    );
    scene.atmosphere.k_reference = KReference::SeaLevel;
    check(
        "6.2 sea-level K",
        nanolamberts(&scene, 0.0, 0.0, &reference()),
        18.9,
        0.005,
    );
}

#[test]
fn the_reference_error_estimate_covers_its_error_against_a_tighter_run() {
    let loose = Method::Reference(ReferenceParams { rel_tol: 1e-5 });
    let tight = Method::Reference(ReferenceParams { rel_tol: 1e-9 });
    for (d, z, b, curved, radius) in [
        (10.0, 0.0, 0.0, false, 0.0),
        (20.0, 85.0, 0.0, true, 0.0),
        (5.0, 89.5, 1.0, false, 0.0),
        (150.0, 70.0, 30.0, true, 0.0),
        (2.0, 60.0, 170.0, false, 0.0),
        (8.0, 80.0, 10.0, false, 5.0),
        (3.0, 30.0, 90.0, false, 5.0),
    ] {
        let mut scene = standard_scene(d);
        scene.cities[0].radius_km = radius;
        if curved {
            scene.effects.earth_curvature = EffectSetting::On;
        }
        let sky = skyglow_core::Sky::prepare(&scene, &skyglow_core::RenderPlan::fixed(&scene));
        let dir = skyglow_core::Direction::from_degrees(z, b);
        let a = sky.eval(dir, &loose);
        let t = sky.eval(dir, &tight);
        let actual = (a.luminance_cd_m2 - t.luminance_cd_m2).abs();
        println!(
            "D={d} z={z} beta={b} curved={curved} R={radius}: rel error {:.2e}, estimate {:.2e}",
            actual / t.luminance_cd_m2,
            a.error_estimate_cd_m2 / t.luminance_cd_m2
        );
        assert!(
            actual <= a.error_estimate_cd_m2 + t.error_estimate_cd_m2,
            "estimate not honest"
        );
        assert!(
            actual <= 1e-5 * t.luminance_cd_m2,
            "reference missed its tolerance: {}",
            actual / t.luminance_cd_m2
        );
    }
}
