//! Debug: one line of sight, sample by sample, core against twin.
use skyglow_core::geometry::ElementPosition;
use skyglow_core::integrand::LineIntegrand;
use skyglow_core::{Scene, Sky};
use skyglow_gpu::layout::GpuCity;
use skyglow_gpu::twin;

fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (ci, z, az) = (a[0] as usize, a[1], a[2]);
    let sky = Sky::new(&Scene::default());
    let c = &sky.cities[ci];
    let beta = skyglow_core::sky::wrap_angle(az - c.azimuth_rad);
    let pos = ElementPosition {
        distance_km: c.distance_km,
        observer_height_km: c.observer_height_km,
    };
    let f = LineIntegrand::new(&c.optics, z, beta, pos);
    let g = GpuCity::from(c);
    let tf = twin::line_integrand_new(
        &g.optics,
        z as f32,
        beta as f32,
        c.distance_km as f32,
        c.observer_height_km as f32,
    );
    println!("core line {:?}\ntwin line {:?}", f.line, tf.line);
    let step = c.distance_km / 20.0;
    for i in 0..30 {
        let u = f.line.start_km + i as f64 * step;
        let v = f.value(u);
        let tv = twin::line_integrand_value(&g.optics, &tf, u as f32);
        let p = f.line.at(u);
        let tp = twin::sight_line_at(&tf.line, u as f32);
        println!(
            "u={u:.4} core {v:.6e} twin {tv:.6e} rel {:.2e} | psi {:.6} {:.6} cos_psi {:.3e} {:.3e}",
            (tv as f64 - v) / v,
            p.psi,
            tp.psi,
            p.cos_psi,
            tp.cos_psi
        );
    }
}
