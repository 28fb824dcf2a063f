//! Debug: the core's integrand at the start of a line, and just after it.
use skyglow_core::geometry::ElementPosition;
use skyglow_core::integrand::LineIntegrand;
use skyglow_core::scene::City;
use skyglow_core::{Scene, Sky};

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (d, z, b) = (a[0], a[1], a[2]);
    let mut scene = Scene::default();
    scene.atmosphere.k = 0.0;
    scene.cities = vec![City::point("X", 0.0, d, 1.0e5)];
    let sky = Sky::new(&scene);
    let c = &sky.cities[0];
    let pos = ElementPosition {
        distance_km: c.distance_km,
        observer_height_km: c.observer_height_km,
    };
    let f = LineIntegrand::new(
        &c.optics,
        f64::from(z.to_radians() as f32),
        f64::from(b.to_radians() as f32),
        pos,
    );
    let s = f.line.start_km;
    let p = f.line.at(s);
    if a.len() > 3 {
        paper_case(d, z, b, a[3]);
        return;
    }
    println!(
        "start {s} value(start) {:e} value(start+1e-9) {:e} cos_psi(start) {:e} psi-pi/2 {:e}",
        f.value(s),
        f.value(s + 1e-9),
        p.cos_psi,
        p.psi - std::f64::consts::FRAC_PI_2
    );
}

/// Paper evaluations of one line, core against twin.
#[allow(dead_code)]
fn paper_case(d: f64, z: f64, b: f64, k: f64) {
    use skyglow_core::methods::{LineContext, line_integral};
    let mut scene = Scene::default();
    scene.atmosphere.k = k;
    scene.atmosphere.aerosol_phase = skyglow_core::AerosolPhase::Garstang1991;
    scene.cities = vec![City::point("X", 0.0, d, 1.0e5)];
    let sky = Sky::new(&scene);
    let c = &sky.cities[0];
    let (zr, br) = (
        f64::from(z.to_radians() as f32),
        f64::from(b.to_radians() as f32),
    );
    let pos = ElementPosition {
        distance_km: c.distance_km,
        observer_height_km: c.observer_height_km,
    };
    let f = LineIntegrand::new(&c.optics, zr, br, pos);
    let m = skyglow_core::Method::from_name("paper").unwrap();
    let r = line_integral(
        &m,
        &f,
        &LineContext {
            zenith: zr,
            beta: br,
            position: pos,
        },
    );
    let g = skyglow_gpu::layout::GpuCity::from(c);
    let gm = skyglow_gpu::layout::GpuMethod::new(&m).unwrap();
    let t = skyglow_gpu::twin::method_line_integral(
        &g.optics,
        zr as f32,
        br as f32,
        c.distance_km as f32,
        0.0,
        &gm,
    );
    println!(
        "paper: core {} ({} evals) twin {} ({} evals); line {:?}",
        r.value, r.evaluations, t.value, t.evaluations, f.line
    );
}
