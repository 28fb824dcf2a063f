//! Probe: the most integrand evaluations one item (line integral) takes, per method and scene.
use skyglow_core::Sky;
use skyglow_gpu::layout::{GpuCamera, GpuCity, GpuMethod};
use skyglow_gpu::scenes::{hard_flat_scene, hard_scene, horizon_camera};
use skyglow_gpu::twin;

fn main() {
    let (w, h) = (32u32, 16u32);
    for (sname, scene) in [
        ("hard", hard_scene()),
        ("hard-flat", hard_flat_scene()),
        ("default", skyglow_core::Scene::default()),
    ] {
        let sky = Sky::new(&scene);
        let cities: Vec<GpuCity> = sky.cities.iter().map(GpuCity::from).collect();
        let cam = GpuCamera::from(&horizon_camera());
        for name in ["uniform", "paper", "fast"] {
            let m = GpuMethod::new(&skyglow_gpu::scenes::hard_method(name).unwrap()).unwrap();
            let mut worst = (0u32, 0u32, 0u32, 0usize, 0u32);
            let mut total = 0u64;
            for y in 0..h {
                for x in 0..w {
                    let d = twin::camera_direction(&cam, x, y, w, h);
                    if !d.in_sky {
                        continue;
                    }
                    for (ci, c) in cities.iter().enumerate() {
                        let beta = twin::wrap_angle(d.azimuth - c.azimuth_rad);
                        for item in 0..twin::city_item_count(c, &m) {
                            let r = twin::city_item(c, d.zenith, beta, item, &m);
                            total += r.evaluations as u64;
                            if r.evaluations > worst.0 {
                                worst = (r.evaluations, x, y, ci, item);
                            }
                        }
                    }
                }
            }
            let _ = &mut worst;
            println!(
                "{sname} {name}: total {total} evals; worst item {} evals at pixel ({}, {}) city {} item {}",
                worst.0, worst.1, worst.2, worst.3, worst.4
            );
        }
    }
}
