//! `skyglow render`: an image of the sky to OpenEXR and, optionally, a false-colour PNG.

use crate::args::{CameraName, RenderArgs};
use crate::out::{progress_bar, say};
use crate::plan::{PlanBar, Timings};
use crate::scene_arg;
use anyhow::{Context, Result, bail};
use skyglow_core::job::JobRender;
use skyglow_core::render::never_cancelled;
use skyglow_core::render::output::write_exr_with_channels;
use skyglow_core::{Camera, Frame, RenderJob};
use skyglow_output::{MagnitudeRange, write_colour_png_with_text, write_false_colour_png_labelled};
use std::time::Instant;

/// The largest image side accepted, pixels.
const MAX_SIDE: usize = 16384;

/// What a render produced: luminance (with its plan, as JSON), or colour.
enum Outcome {
    Luminance(Box<JobRender>, String),
    Colour(crate::colour::ColourRender),
}

/// Parse "WIDTHxHEIGHT".
pub fn parse_size(text: &str) -> Result<(usize, usize)> {
    let parse = |s: &str| {
        s.trim()
            .parse::<usize>()
            .ok()
            .filter(|&v| v > 0 && v <= MAX_SIDE)
    };
    let parts: Vec<&str> = text.split(['x', 'X']).collect();
    match parts.as_slice() {
        [w, h] => match (parse(w), parse(h)) {
            (Some(w), Some(h)) => Ok((w, h)),
            _ => bail!(
                "--size must be WIDTHxHEIGHT with each side from 1 to {MAX_SIDE}, got `{text}`"
            ),
        },
        _ => bail!("--size must be WIDTHxHEIGHT (for example 512x512), got `{text}`"),
    }
}

pub fn run(args: RenderArgs) -> Result<()> {
    let mut timings = Timings::start();
    let (width, height) = parse_size(&args.size)?;
    let camera = match args.camera {
        CameraName::Allsky => Camera::AllSky,
        CameraName::Panorama => Camera::Panorama {
            top_zenith_deg: 0.0,
        },
        CameraName::Perspective => {
            if !(args.fov > 0.0 && args.fov < 179.0) {
                bail!("--fov must be between 0 and 179 degrees, got {}", args.fov);
            }
            if !(args.yaw.is_finite()
                && args.pitch.is_finite()
                && (-90.0..=90.0).contains(&args.pitch))
            {
                bail!("--yaw must be finite and --pitch between -90 and 90 degrees");
            }
            Camera::Perspective {
                yaw_deg: args.yaw,
                pitch_deg: args.pitch,
                fov_deg: args.fov,
            }
        }
    };
    let mut named = scene_arg::resolve_with_site(args.scene.as_deref(), &args.site)?;
    let method = scene_arg::method(&args.method, &mut named.scene)?;
    let cities = format!("{} cities", named.scene.cities.len());
    timings.phase("scene", timings.elapsed(), cities);
    let bar = progress_bar("rendering", height as u64, "rows");
    let start = Instant::now();
    let frame = Frame::whole(camera, width, height);
    let colour = args.colour || args.colour_png.is_some();
    let rendered = if colour {
        let progress = |done: usize, total: usize| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
        };
        let c = crate::colour::render(&named.scene, &frame, &method, args.backend, &progress);
        bar.finish_and_clear();
        let c = c.context("rendering on the GPU (try --backend cpu)")?;
        let skies = format!("plan, tables and pixels of {} node skies", c.colour.skies);
        timings.phase("colour", start.elapsed().as_secs_f64(), skies);
        Outcome::Colour(c)
    } else {
        let job = RenderJob::new(named.scene.clone(), method.clone(), camera, width, height);
        let planning = PlanBar::start();
        let plan_progress = |done: usize, total: usize| {
            planning.progress(done, total);
            if done == total {
                // The rows' bar from here: the tables, then the rows.
                bar.reset();
            }
        };
        let first_row = std::sync::Once::new();
        let progress = |done: usize, _total: usize| {
            // The time left from the rows' own rate, not the tables'.
            first_row.call_once(|| bar.reset_eta());
            bar.set_position(done as u64);
        };
        let result = job.render_with_plan_progress(
            &args.backend,
            &plan_progress,
            &progress,
            &never_cancelled,
        );
        bar.finish_and_clear();
        let result = result.context("rendering on the GPU (try --backend cpu)")?;
        let t = result.times;
        timings.plan(&result.sky.plan, t.plan_s);
        timings.phase("prepare", t.prepare_s, "");
        let on = format!("the renderer, on {}", result.placement.device_label());
        timings.phase("tables", t.tables_s, on);
        let evaluations = result.rendered.evaluations;
        let note = format!("{evaluations} evaluations, the tables' included");
        timings.phase("pixels", t.pixels_s, note);
        timings.count("evaluations", evaluations);
        let plan = serde_json::to_string(&result.sky.plan)?;
        Outcome::Luminance(Box::new(result), plan)
    };
    let output = Instant::now();
    let (image, evaluations, placement) = match &rendered {
        Outcome::Colour(c) => (&c.colour.image, c.colour.evaluations, &c.placement),
        Outcome::Luminance(r, _) => (&r.rendered.image, r.rendered.evaluations, &r.placement),
    };
    let (backend, used) = (placement.device_label(), placement.device_name());
    match &rendered {
        Outcome::Colour(c) => say!(
            "backend: {} ({} node skies)",
            placement.describe(),
            c.colour.skies
        ),
        Outcome::Luminance(..) => say!("backend: {}", placement.describe()),
    }
    let seconds = start.elapsed().as_secs_f64();
    if let Some(bad) = image
        .luminance_cd_m2
        .iter()
        .find(|v| !v.is_finite() || **v < 0.0)
    {
        bail!("the render produced an invalid pixel value ({bad}); no file written");
    }
    let mut units = crate::report::units_attribute(&named.scene);
    let mut attributes = vec![
        ("method", method.describe()),
        ("scene", named.name.clone()),
        ("camera", camera.name().to_string()),
        ("backend", backend),
        ("evaluations", evaluations.to_string()),
    ];
    let mut extra = crate::report::natural_channels(&named.scene, &camera, image);
    match &rendered {
        Outcome::Luminance(_, plan) => attributes.push(("plan", plan.clone())),
        Outcome::Colour(c) => {
            units = format!("{units}; {}", crate::colour::UNITS);
            extra.extend(crate::colour::channels(&c.colour));
            let lamps: Vec<String> = crate::colour::lamps(&named.scene)
                .iter()
                .map(|(l, n)| format!("{l} ({n} cities)"))
                .collect();
            attributes.push(("lamps", lamps.join(", ")));
            attributes.push((
                "wavelength_nodes_nm",
                format!("{:?}", skyglow_core::products::colour::DEFAULT_NODES_NM),
            ));
        }
    }
    attributes.push(("units", units));
    write_exr_with_channels(&args.output, image, &extra, &attributes).context("writing the EXR")?;
    if let Some(png) = &args.png {
        let title = format!("{} · {}", method.name(), camera.name());
        let labels =
            crate::labels::city_labels(&named.scene, &camera, width, height, args.label_cities);
        let drawn = write_false_colour_png_labelled(
            png,
            image,
            MagnitudeRange::covering(image),
            &title,
            &labels,
            &attributes,
        )
        .context("writing the PNG")?;
        if !labels.is_empty() {
            let names: Vec<String> = drawn
                .iter()
                .map(|&i| format!("{} (x = {:.0})", labels[i].text, labels[i].x))
                .collect();
            say!(
                "labelled {} of the {} brightest cities: {}",
                drawn.len(),
                labels.len(),
                names.join(", ")
            );
        }
    }
    if let (Some(png), Outcome::Colour(c)) = (&args.colour_png, &rendered) {
        let rgb: Vec<[f32; 3]> = c
            .colour
            .bands
            .iter()
            .map(|b| b.linear_srgb().map(|v| v as f32))
            .collect();
        write_colour_png_with_text(png, image, &rgb, &attributes)
            .context("writing the colour PNG")?;
    }
    let pngs = [&args.png, &args.colour_png]
        .iter()
        .filter(|p| p.is_some())
        .count();
    let files = ["the EXR", "the EXR and a PNG", "the EXR and two PNGs"][pngs];
    timings.phase("output", output.elapsed().as_secs_f64(), files);
    let sky_pixels = image.in_sky.iter().filter(|&&s| s).count().max(1);
    say!(
        "rendered {width}x{height} ({}) with {} in {seconds:.3} s on {used}: {:.1} evaluations per sky pixel; wrote {}{}",
        camera.name(),
        method.describe(),
        evaluations as f64 / sky_pixels as f64,
        args.output.display(),
        [&args.png, &args.colour_png]
            .iter()
            .filter_map(|p| p.as_ref())
            .map(|p| format!(" and {}", p.display()))
            .collect::<String>()
    );
    if args.timings {
        timings.print();
    }
    Ok(())
}
