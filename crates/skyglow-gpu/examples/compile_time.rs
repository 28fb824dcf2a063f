//! Probe: pipeline compile time (first 1x1 frame) per method on this adapter.
use skyglow_core::{Camera, Method, Scene, Sky};
use skyglow_gpu::{GpuContext, GpuRenderer};
use std::time::Instant;

fn main() {
    let sky = Sky::new(&Scene::default());
    let ctx = GpuContext::global().unwrap();
    for name in ["uniform", "paper", "fast"] {
        let mut r = GpuRenderer::new(ctx).unwrap();
        let m = Method::from_name(name).unwrap();
        let t = Instant::now();
        r.render(&sky, &Camera::AllSky, 1, 1, &m).unwrap();
        let first = t.elapsed().as_secs_f64();
        let t = Instant::now();
        r.render(&sky, &Camera::AllSky, 1, 1, &m).unwrap();
        println!(
            "{name}: first frame {:.1} s, second {:.3} s",
            first,
            t.elapsed().as_secs_f64()
        );
    }
}
