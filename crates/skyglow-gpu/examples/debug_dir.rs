//! Debug: one pixel, core against twin, city by city.
use skyglow_core::{Camera, Method, Scene, Sky};
use skyglow_gpu::layout::{GpuCamera, GpuCity, GpuMethod};
use skyglow_gpu::twin;

fn main() {
    let a: Vec<usize> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (x, y, w, h) = (a[0], a[1], a[2], a[3]);
    let sky = Sky::new(&Scene::default());
    let cam = Camera::AllSky;
    let dir = cam.direction(x, y, w, h).unwrap();
    let td = twin::camera_direction(
        &GpuCamera::from(&cam),
        x as u32,
        y as u32,
        w as u32,
        h as u32,
    );
    println!(
        "core dir z={:.9} az={:.9}; twin z={:.9} az={:.9}",
        dir.zenith_rad, dir.azimuth_rad, td.zenith, td.azimuth
    );
    for name in ["uniform", "paper", "fast"] {
        let method = Method::from_name(name).unwrap();
        let gm = GpuMethod::new(&method).unwrap();
        for c in &sky.cities {
            let r = c.integral(dir, &method);
            let g = GpuCity::from(c);
            let t = twin::prepared_city_integral(&g, td.zenith, td.azimuth, &gm);
            let t2 = twin::prepared_city_integral(
                &g,
                dir.zenith_rad as f32,
                dir.azimuth_rad as f32,
                &gm,
            );
            println!(
                "{name} {}: core {:.7e} ({}) twin {:.7e} ({}) rel {:.2e}; twin at core dir rel {:.2e}",
                c.name,
                r.value,
                r.evaluations,
                t.value,
                t.evaluations,
                (t.value as f64 - r.value) / r.value,
                (t2.value as f64 - r.value) / r.value
            );
        }
    }
}
