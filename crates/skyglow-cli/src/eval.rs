//! `skyglow eval`: the luminance in one direction.

use crate::args::EvalArgs;
use crate::plan::Timings;
use crate::scene_arg;
use anyhow::{Result, bail};
use serde_json::json;
use skyglow_core::plan::Views;
use skyglow_core::products::natural::NaturalSky;
use skyglow_core::{Direction, Sky};
use skyglow_model::units::{cd_m2_to_mag_arcsec2, cd_m2_to_nanolamberts};
use std::fmt::Write as _;
use std::time::Instant;

pub fn run(args: EvalArgs) -> Result<()> {
    let mut timings = Timings::start();
    if !(args.zenith.is_finite() && (0.0..=90.0).contains(&args.zenith)) {
        bail!(
            "--zenith must be between 0 and 90 degrees (the sky), got {}",
            args.zenith
        );
    }
    if !args.azimuth.is_finite() {
        bail!(
            "--azimuth must be a finite number of degrees, got {}",
            args.azimuth
        );
    }
    let mut named = scene_arg::resolve_with_site(args.scene.as_deref(), &args.site)?;
    let method = scene_arg::method(&args.method, &mut named.scene)?;
    let cities = format!("{} cities", named.scene.cities.len());
    timings.phase("scene", timings.elapsed(), cities);
    let dir = Direction::from_degrees(args.zenith, args.azimuth);
    // The plan for this one direction (the reference simulates everything not forced off).
    let views = Views::Directions(vec![dir]);
    let (plan, plan_s) = crate::plan::planned(&named.scene, &views, &method);
    timings.plan(&plan, plan_s);
    let sky = timings.time("prepare", "", || Sky::prepare(&named.scene, &plan));
    let start = Instant::now();
    let e = sky.eval(dir, &method);
    let evaluations = format!("{} evaluations", e.evaluations);
    timings.phase("evaluation", start.elapsed().as_secs_f64(), evaluations);
    timings.count("evaluations", e.evaluations);
    let colour = args.colour.then(|| {
        timings.time("colour", "each lamp's spectrum at its nodes", || {
            crate::colour::eval(&named.scene, dir, &method)
        })
    });
    // The natural sky is added only where the scene asks (`[natural] enabled`), beside the
    // artificial `luminance_cd_m2`, which stays the artificial light (docs/scene-format.md, [natural]).
    let natural = named
        .scene
        .natural
        .enabled
        .then(|| NaturalSky::for_scene(&named.scene).luminance_cd_m2(dir));
    let nl = cd_m2_to_nanolamberts(e.luminance_cd_m2);
    let mag = cd_m2_to_mag_arcsec2(e.luminance_cd_m2);
    let error = e
        .error_estimate_cd_m2
        .is_finite()
        .then_some(e.error_estimate_cd_m2);
    let mut text = String::new();
    if args.json {
        let per_city: Vec<_> = sky
            .cities
            .iter()
            .zip(&e.per_city_cd_m2)
            .map(|(c, l)| json!({ "name": c.name, "luminance_cd_m2": l }))
            .collect();
        let mut out = json!({
            "luminance_cd_m2": e.luminance_cd_m2,
            "nanolamberts": nl,
            "mag_arcsec2": mag,
            "method": method.name(),
            "method_settings": method.describe(),
            "evaluations": e.evaluations,
            "error_estimate_cd_m2": error,
            "per_city": per_city,
            "zenith_deg": args.zenith,
            "azimuth_deg": args.azimuth,
            "scene": named.name,
            "natural_sky_added": natural.is_some(),
            "plan": sky.plan,
        });
        if let Some(n) = natural {
            let total = e.luminance_cd_m2 + n;
            out["natural_cd_m2"] = json!(n);
            out["total_cd_m2"] = json!(total);
            out["total_mag_arcsec2"] = json!(cd_m2_to_mag_arcsec2(total));
            out["ratio_to_natural"] = json!(e.luminance_cd_m2 / n);
        }
        if let Some(c) = &colour {
            let mut j = crate::colour::json(c);
            j["lamps"] = json!(crate::colour::lamps(&named.scene));
            j["wavelength_nodes_nm"] = json!(skyglow_core::products::colour::DEFAULT_NODES_NM);
            j["node_error_bound"] = json!(skyglow_core::products::colour::NODE_ERROR_BOUND);
            out["colour"] = j;
        }
        out["timings"] = timings.json();
        writeln!(text, "{}", serde_json::to_string_pretty(&out)?)?;
    } else {
        writeln!(text, "scene      {}", named.name)?;
        writeln!(
            text,
            "direction  zenith {}°, azimuth {}°",
            args.zenith, args.azimuth
        )?;
        writeln!(text, "method     {}", method.describe())?;
        writeln!(
            text,
            "luminance  {:.6e} cd/m2 = {:.6e} nL (artificial light only)",
            e.luminance_cd_m2, nl
        )?;
        match mag {
            Some(m) => writeln!(text, "           {m:.3} mag/arcsec2 (V)")?,
            None => writeln!(text, "           no light: no magnitude")?,
        }
        if let Some(n) = natural {
            let total = e.luminance_cd_m2 + n;
            writeln!(
                text,
                "natural    {n:.6e} cd/m2; total {total:.6e} cd/m2 = {:.3} mag/arcsec2 (V); artificial/natural {:.4}",
                cd_m2_to_mag_arcsec2(total).unwrap_or(f64::NAN),
                e.luminance_cd_m2 / n
            )?;
        }
        if let Some(err) = error {
            writeln!(text, "error      ±{err:.2e} cd/m2 (estimate)")?;
        }
        if let Some(c) = &colour {
            writeln!(text, "colour     {}", crate::colour::line(c))?;
        }
        writeln!(text, "evaluations {}", e.evaluations)?;
        for (c, l) in sky.cities.iter().zip(&e.per_city_cd_m2) {
            writeln!(text, "  {:20} {:.6e} cd/m2", c.name, l)?;
        }
    }
    timings.time("output", "", || crate::out::stdout(&text))?;
    if args.timings {
        timings.print();
    }
    Ok(())
}
