//! `skyglow report`: what observers and planners read (Falchi et al. 2023's indicators, the
//! illuminances, an SQM reading, a Bortle class, each city's share), as a table or one JSON object;
//! and the natural sky's EXR channels for `render`.

use crate::args::ReportArgs;
use crate::plan::Timings;
use crate::scene_arg;
use anyhow::Result;
use serde_json::{Value, json};
use skyglow_core::plan::Views;
use skyglow_core::products::indicators::{Grid, GridSpec, PerCity};
use skyglow_core::products::natural::NaturalSky;
use skyglow_core::products::report::{LUMINANCE_LABELS, NATURAL_SKY_MODEL, Report, SQM_MODEL};
use skyglow_core::render::Image;
use skyglow_core::{Camera, Scene, Sky};
use skyglow_model::methods::Method;
use skyglow_model::units::cd_m2_to_mag_arcsec2;
use std::fmt::Write as _;
use std::time::Instant;

/// The natural sky's channels for a render's EXR: `natural.Y` and `total.Y` (cd/m²) when the scene
/// adds the natural sky, none otherwise (so that today's files do not change).
pub fn natural_channels(
    scene: &Scene,
    camera: &Camera,
    image: &Image,
) -> Vec<(&'static str, Vec<f32>)> {
    if !scene.natural.enabled {
        return Vec::new();
    }
    let natural = NaturalSky::for_scene(scene).image(camera, image.width, image.height);
    let total = natural
        .iter()
        .zip(&image.luminance_cd_m2)
        .map(|(n, a)| n + a)
        .collect();
    vec![("natural.Y", natural), ("total.Y", total)]
}

/// The EXR's `units` attribute: what each channel holds.
pub fn units_attribute(scene: &Scene) -> String {
    if scene.natural.enabled {
        format!(
            "Y: luminance in cd/m2 (artificial light only); A: 1 = sky, 0 = below the horizon; natural.Y: the natural sky (Krisciunas & Schaefer 1991, zenith {} mag/arcsec2), cd/m2; total.Y = Y + natural.Y",
            scene.natural.zenith_mag_arcsec2
        )
    } else {
        // Word for word what files said before the natural sky existed.
        "Y: luminance in cd/m2 (artificial light only, natural sky not added); A: 1 = sky, 0 = below the horizon".to_string()
    }
}

pub use skyglow_core::products::report::Measurement;

/// Measure `scene` with `method` (core's [`skyglow_core::products::report::measure`]).
pub fn measure(scene: &Scene, method: &Method, spec: GridSpec) -> Result<Measurement> {
    skyglow_core::products::report::measure(scene, method, spec).map_err(anyhow::Error::msg)
}

/// [`measure`] phase by phase into `timings`, with the planner's bar on stderr: the plan, the
/// sky prepared under it, the cities' own tables and the two grids' directions.
fn measure_timed(
    scene: &Scene,
    method: &Method,
    spec: GridSpec,
    timings: &mut Timings,
) -> Result<Measurement> {
    if matches!(method, Method::Reference(_)) {
        // Refused, and the core says why.
        return measure(scene, method, spec);
    }
    let (plan, plan_s) = crate::plan::planned(scene, &Views::hemisphere(), method);
    timings.plan(&plan, plan_s);
    let sky = timings.time("prepare", "", || Sky::prepare(scene, &plan));
    let natural = NaturalSky::for_scene(scene);
    let directions = spec.directions() + spec.halved().directions();
    let (fine, coarse) = {
        let tables = match method {
            Method::Fast(_) => {
                let simulated = sky.simulated.iter().filter(|&&on| on).count();
                format!("one for each of the {simulated} cities simulated")
            }
            _ => "none: each direction integrated".to_string(),
        };
        let cities = timings.time("tables", &tables, || PerCity::new(&sky, method));
        let grids = format!("{directions} directions");
        timings.time("evaluation", &grids, || {
            (
                cities.measure(&Grid::new(spec), &natural),
                cities.measure(&Grid::new(spec.halved()), &natural),
            )
        })
    };
    timings.count("directions", directions as u64);
    Ok(Measurement {
        directions,
        sky,
        natural,
        fine,
        coarse,
    })
}

pub fn run(args: ReportArgs) -> Result<()> {
    let mut timings = Timings::start();
    let mut named = scene_arg::resolve_with_site(args.scene.as_deref(), &args.site)?;
    let method = scene_arg::method(&args.method, &mut named.scene)?;
    let cities = format!("{} cities", named.scene.cities.len());
    timings.phase("scene", timings.elapsed(), cities);
    let start = Instant::now();
    let m = measure_timed(&named.scene, &method, GridSpec::REPORT, &mut timings)?;
    let seconds = start.elapsed().as_secs_f64();
    let mut report = to_json(&m, None);
    report["scene"] = json!(named.name);
    report["method"] = json!(method.describe());
    report["seconds"] = json!(seconds);
    if args.colour {
        report["colour"] = timings.time("colour", "the zenith and the brightest horizon", || {
            crate::colour::report(&named.scene, &method)
        });
    }
    report["timings"] = timings.json();
    let text = if args.json {
        serde_json::to_string_pretty(&report)? + "\n"
    } else if args.colour {
        table(&report) + &crate::colour::report_lines(&report["colour"])
    } else {
        table(&report)
    };
    timings.time("output", "", || crate::out::stdout(&text))?;
    if args.timings {
        timings.print();
    }
    Ok(())
}

/// The report as one JSON object (the report's documented keys, GUIDE.md): with `factors`, of the sky with each city's
/// light scaled by its factor. The values are core's [`Report`]; this only names them.
pub fn to_json(m: &Measurement, factors: Option<&[f64]>) -> Value {
    let r = Report::new(m, factors);
    let mut out = json!({});
    for i in &r.luminances {
        let stem = i.key;
        out[format!("{stem}_cd_m2")] = json!(i.artificial);
        out[format!("{stem}_natural_cd_m2")] = json!(i.natural);
        out[format!("{stem}_total_cd_m2")] = json!(i.total());
        out[format!("{stem}_mag_arcsec2")] = json!(i.total_mag_arcsec2());
        out[format!("{stem}_artificial_mag_arcsec2")] = json!(i.artificial_mag_arcsec2());
        out[format!("{stem}_ratio_to_natural")] = json!(i.ratio_to_natural());
        out[format!("{stem}_quadrature_error_cd_m2")] = json!(i.quadrature_error);
    }
    for i in [&r.horizontal_illuminance, &r.max_vertical_illuminance] {
        let stem = i.key;
        out[format!("{stem}_lux")] = json!(i.artificial);
        out[format!("{stem}_natural_lux")] = json!(i.natural);
        out[format!("{stem}_ratio_to_natural")] = json!(i.ratio_to_natural());
        out[format!("{stem}_quadrature_error_lux")] = json!(i.quadrature_error);
    }
    out["max_vertical_illuminance_facing_deg"] = json!(r.max_vertical_facing_deg);
    out["sqm_zenith_mag_arcsec2"] = json!(r.sqm_zenith_mag_arcsec2);
    out["bortle_class"] = json!(r.bortle_class);
    out["nelm_mag"] = json!(r.nelm_mag);
    if let Some(f) = &r.fractions {
        out["sky_fraction_above_10_percent"] = json!(f.above_10_percent);
        out["sky_fraction_above_100_percent"] = json!(f.above_100_percent);
        out["cities"] = json!(
            r.cities
                .iter()
                .map(|c| json!({"name": c.name, "zenith_share": c.zenith_share, "all_sky_share": c.all_sky_share}))
                .collect::<Vec<_>>()
        );
    }
    out["natural_sky"] = json!({
        "model": NATURAL_SKY_MODEL,
        "zenith_cd_m2": r.natural.zenith_cd_m2,
        "zenith_mag_arcsec2": cd_m2_to_mag_arcsec2(r.natural.zenith_cd_m2),
        "extinction_mag_per_airmass": r.natural.extinction_mag_per_airmass,
    });
    out["grid"] = json!({
        "fine": r.grids.0,
        "coarse": r.grids.1,
        "directions": r.grids.2,
        "quadrature_error": "|fine - coarse| of each value; the method's own tolerance comes on top",
    });
    out["sqm_model"] = json!(SQM_MODEL);
    out
}

/// The report as a table for people.
pub fn table(r: &Value) -> String {
    let f = |key: &str| r[key].as_f64().unwrap_or(f64::NAN);
    let mut t = String::new();
    let _ = writeln!(
        t,
        "scene {}  ({}; {:.2} s)",
        r["scene"].as_str().unwrap_or("?"),
        r["method"].as_str().unwrap_or("?"),
        f("seconds")
    );
    let _ = writeln!(
        t,
        "natural sky: {:.2} mag/arcsec2 at the zenith ({:.1} ucd/m2), Krisciunas & Schaefer 1991, k = {:.3} mag/airmass\n",
        r["natural_sky"]["zenith_mag_arcsec2"]
            .as_f64()
            .unwrap_or(f64::NAN),
        r["natural_sky"]["zenith_cd_m2"]
            .as_f64()
            .unwrap_or(f64::NAN)
            * 1e6,
        r["natural_sky"]["extinction_mag_per_airmass"]
            .as_f64()
            .unwrap_or(f64::NAN)
    );
    let _ = writeln!(
        t,
        "{:<36} {:>12} {:>12} {:>9} {:>12} {:>10}",
        "indicator", "artificial", "natural", "art/nat", "total", "quad. err"
    );
    for (stem, label) in LUMINANCE_LABELS {
        let _ = writeln!(
            t,
            "{:<36} {:>12.4e} {:>12.4e} {:>9.4} {:>7.3} mag {:>10.1e}   (cd/m2; mag/arcsec2)",
            label,
            f(&format!("{stem}_cd_m2")),
            f(&format!("{stem}_natural_cd_m2")),
            f(&format!("{stem}_ratio_to_natural")),
            f(&format!("{stem}_mag_arcsec2")),
            f(&format!("{stem}_quadrature_error_cd_m2")),
        );
    }
    for (stem, label) in [
        ("horizontal_illuminance", "horizontal illuminance"),
        ("max_vertical_illuminance", "largest vertical illuminance"),
    ] {
        let _ = writeln!(
            t,
            "{:<36} {:>12.4e} {:>12.4e} {:>9.4} {:>12} {:>10.1e}   (lux)",
            label,
            f(&format!("{stem}_lux")),
            f(&format!("{stem}_natural_lux")),
            f(&format!("{stem}_ratio_to_natural")),
            "",
            f(&format!("{stem}_quadrature_error_lux")),
        );
    }
    let _ = writeln!(
        t,
        "  (the vertical surface faces azimuth {:.0}°)\n",
        f("max_vertical_illuminance_facing_deg")
    );
    let _ = writeln!(
        t,
        "SQM-L at the zenith      {:.2} mag/arcsec2 (natural sky included)",
        f("sqm_zenith_mag_arcsec2")
    );
    let _ = writeln!(
        t,
        "Bortle class             {}",
        r["bortle_class"].as_u64().unwrap_or(0)
    );
    let _ = writeln!(t, "naked-eye limit (NELM)   {:.2} mag", f("nelm_mag"));
    let _ = writeln!(
        t,
        "sky brighter than natural by 10 %: {:.1} % of the hemisphere; by 100 %: {:.1} %\n",
        100.0 * f("sky_fraction_above_10_percent"),
        100.0 * f("sky_fraction_above_100_percent")
    );
    let _ = writeln!(
        t,
        "{:<28} {:>12} {:>14}",
        "city", "zenith share", "all-sky share"
    );
    for c in r["cities"].as_array().map(Vec::as_slice).unwrap_or(&[]) {
        let _ = writeln!(
            t,
            "{} {:>11.1} % {:>13.1} %",
            crate::table::left(c["name"].as_str().unwrap_or("?"), 28),
            100.0 * c["zenith_share"].as_f64().unwrap_or(0.0),
            100.0 * c["all_sky_share"].as_f64().unwrap_or(0.0)
        );
    }
    let g = &r["grid"];
    let _ = writeln!(
        t,
        "\nquadrature: {} zenith rows x {} azimuths against half that ({} directions); error = |difference|",
        g["fine"]["zenith_nodes_per_panel"].as_u64().unwrap_or(0) * 4,
        g["fine"]["azimuth_steps"].as_u64().unwrap_or(0),
        g["directions"].as_u64().unwrap_or(0)
    );
    t
}
