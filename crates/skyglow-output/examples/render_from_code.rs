//! Build a scene in code, evaluate one direction and render an all-sky image to EXR and PNG.
//!
//!     cargo run --release -p skyglow-output --example render_from_code -- /tmp/sky

use skyglow_core::render::output::write_exr;
use skyglow_core::{Camera, City, Direction, Method, RenderJob, Scene, Sky};
use skyglow_output::{MagnitudeRange, write_false_colour_png};

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let stem = std::env::args().nth(1).unwrap_or_else(|| "sky".to_string());
    // A town 12 km north-east, a city of 300,000 as a 6 km disk 40 km west, K = 0.5.
    let mut scene = Scene {
        cities: vec![
            City::point("town", 8.5, 8.5, 20_000.0),
            City::point("city", -40.0, 0.0, 300_000.0).with_radius(6.0),
        ],
        ..Scene::default()
    };
    scene.atmosphere.k = 0.5;
    scene.validate()?;

    let sky = Sky::prepare(&scene, &skyglow_core::RenderPlan::for_scene(&scene));
    let method = Method::from_name("fast").ok_or("no fast method")?;
    let towards_city = sky.eval(Direction::from_degrees(80.0, 270.0), &method);
    println!(
        "80° from the zenith towards the city: {:.3e} cd/m2",
        towards_city.luminance_cd_m2
    );

    let rendered = RenderJob::new(scene, method.clone(), Camera::AllSky, 256, 256)
        .render_on_cpu()
        .rendered;
    let exr = format!("{stem}.exr");
    let png = format!("{stem}.png");
    write_exr(
        std::path::Path::new(&exr),
        &rendered.image,
        &[("method", method.describe())],
    )?;
    write_false_colour_png(
        std::path::Path::new(&png),
        &rendered.image,
        MagnitudeRange::covering(&rendered.image),
        "example",
    )?;
    println!("wrote {exr} and {png}");
    Ok(())
}
