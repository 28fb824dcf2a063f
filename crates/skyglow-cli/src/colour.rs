//! Colour renders and evaluations (`--colour`): the scene's node skies (skyglow_core::products::colour)
//! rendered one after the other on the chosen backend, combined pixel by pixel into the bands.

use anyhow::{Result, bail};
use serde_json::{Value, json};
use skyglow_core::job::{Placement, render_sky};
use skyglow_core::plan::Views;
use skyglow_core::products::colour::{
    BandValues, ColourImage, ColourPlan, Nodes, node_method, node_values, render_bands,
    render_bands_cpu,
};
use skyglow_core::render::{Progress, never_cancelled};
use skyglow_core::{Direction, Frame, Method, RenderPlan, Scene, Sky};
use skyglow_gpu::{Backend, Work};

/// A colour render and where its node skies ran.
pub struct ColourRender {
    /// The bands and the photopic image.
    pub colour: ColourImage,
    /// Where the node renders ran (the first one's).
    pub placement: Placement,
}

/// Render `frame` of `scene` in colour on `backend`: `progress` sees the rows of all node
/// renders in turn. A pixel that is not finite or negative fails the render (no file written).
pub fn render(
    scene: &Scene,
    frame: &Frame,
    method: &Method,
    backend: Backend,
    progress: Progress,
) -> Result<ColourRender> {
    // Whether the node skies go to a GPU does not depend on their tables.
    let work = Work {
        method,
        tabulates: false,
    };
    if let (decision, None) = backend.resolve(Some(work))? {
        // On the CPU the node skies are rendered together (one walk for all nodes).
        let colour = render_bands_cpu(scene, frame, method, progress, &never_cancelled)?;
        if let Some(bad) = colour
            .bands
            .iter()
            .flat_map(|b| b.0)
            .find(|v| !v.is_finite() || *v < 0.0)
        {
            bail!("the render produced an invalid band value ({bad}); no file written");
        }
        return Ok(ColourRender {
            colour,
            placement: decision.placement(),
        });
    }
    let skies = ColourPlan::new(scene, Nodes::default()).sky_count().max(1);
    let total = frame.height * skies;
    let mut placement = None;
    let colour = render_bands(scene, frame, method, |k, sky, method| -> Result<_> {
        let offset = |done: usize, _: usize| progress(k * frame.height + done, total);
        let (rendered, placed) =
            render_sky(&backend, sky, method, frame, &offset, &never_cancelled)?;
        if let Some(bad) = rendered
            .image
            .luminance_cd_m2
            .iter()
            .find(|v| !v.is_finite() || **v < 0.0)
        {
            bail!("the render produced an invalid pixel value ({bad}); no file written");
        }
        placement.get_or_insert(placed);
        Ok(rendered)
    })?;
    let Some(placement) = placement else {
        bail!("no sky was rendered");
    };
    Ok(ColourRender { colour, placement })
}

/// The EXR channels of a colour render beside `Y` (photopic) and `A`.
pub fn channels(c: &ColourImage) -> Vec<(&'static str, Vec<f32>)> {
    let srgb: Vec<[f64; 3]> = c.bands.iter().map(BandValues::linear_srgb).collect();
    let channel = |f: &dyn Fn(&BandValues) -> f64| c.bands.iter().map(|b| f(b) as f32).collect();
    vec![
        ("R", srgb.iter().map(|v| v[0] as f32).collect()),
        ("G", srgb.iter().map(|v| v[1] as f32).collect()),
        ("B", srgb.iter().map(|v| v[2] as f32).collect()),
        ("scotopic.Y", channel(&|b| b.scotopic_cd_m2())),
        (
            "johnson.B",
            channel(&|b| b.get(skyglow_core::products::colour::Band::JohnsonB)),
        ),
        (
            "johnson.V",
            channel(&|b| b.get(skyglow_core::products::colour::Band::JohnsonV)),
        ),
        (
            "johnson.R",
            channel(&|b| b.get(skyglow_core::products::colour::Band::JohnsonR)),
        ),
    ]
}

/// What the colour channels hold, for the EXR's `units` attribute.
pub const UNITS: &str = "colour render: Y = photopic luminance from the lamp spectra and the spectral atmosphere, cd/m2; R, G, B: linear sRGB (D65) in the cd/m2 scale of Y, out-of-gamut parts clipped at 0; scotopic.Y: scotopic luminance, scotopic cd/m2; johnson.B/V/R: mean spectral radiance over Bessell's passbands, W m-2 sr-1 nm-1 (mag/arcsec2 = -2.5 log10(value * 100 / 4.2545e10 / f0), f0 = 6.32e-9, 3.631e-9, 2.177e-9 erg s-1 cm-2 A-1)";

/// The bands in `dir` with `method`.
pub fn eval(scene: &Scene, dir: Direction, method: &Method) -> BandValues {
    let plan = ColourPlan::new(scene, Nodes::default());
    let method = node_method(method, scene.render.tolerance);
    let values = node_values(scene, &plan, &Views::Directions(vec![dir]), &[dir], &method);
    plan.combine(&values[0])
}

/// The lamps of `scene` and how many cities have each, for reports.
pub fn lamps(scene: &Scene) -> Vec<(String, usize)> {
    ColourPlan::new(scene, Nodes::default())
        .groups
        .iter()
        .map(|g| (g.lamp.name.clone(), g.cities.len()))
        .collect()
}

/// The bands as JSON: photopic, scotopic, their ratio, Johnson B, V, R and linear sRGB.
pub fn json(b: &BandValues) -> Value {
    let [mb, mv, mr] = b.johnson_mag_arcsec2();
    json!({
        "photopic_cd_m2": b.photopic_cd_m2(),
        "scotopic_cd_m2": b.scotopic_cd_m2(),
        "scotopic_photopic_ratio": b.scotopic_photopic_ratio(),
        "B_mag_arcsec2": mb,
        "V_mag_arcsec2": mv,
        "R_mag_arcsec2": mr,
        "linear_srgb": b.linear_srgb(),
    })
}

/// The bands as one line of text.
pub fn line(b: &BandValues) -> String {
    let [mb, mv, mr] = b.johnson_mag_arcsec2();
    let mag = |m: Option<f64>| m.map_or("-".to_string(), |m| format!("{m:.3}"));
    format!(
        "photopic {:.4e} cd/m2, scotopic {:.4e} cd/m2 (S/P {:.3}); B {} V {} R {} mag/arcsec2",
        b.photopic_cd_m2(),
        b.scotopic_cd_m2(),
        b.scotopic_photopic_ratio(),
        mag(mb),
        mag(mv),
        mag(mr)
    )
}

/// Zenith distance of the report's horizon direction, degrees.
pub const HORIZON_ZENITH_DEG: f64 = 80.0;

/// The azimuth (degrees, every 10°) where the sky 10° above the horizon is brightest.
fn brightest_horizon_azimuth(scene: &Scene, method: &Method) -> f64 {
    let dirs: Vec<Direction> = (0..36)
        .map(|k| Direction::from_degrees(HORIZON_ZENITH_DEG, 10.0 * k as f64))
        .collect();
    let sky = Sky::prepare(
        scene,
        &RenderPlan::for_method(scene, &Views::Directions(dirs.clone()), method),
    );
    let mut best = (0.0, f64::NEG_INFINITY);
    for (k, d) in dirs.iter().enumerate() {
        let l = sky.eval(*d, method).luminance_cd_m2;
        if l > best.1 {
            best = (10.0 * k as f64, l);
        }
    }
    best.0
}

/// The report's colour section: the bands at the zenith and at 10° above the horizon where
/// the horizon is brightest, the lamps and the nodes.
pub fn report(scene: &Scene, method: &Method) -> Value {
    let azimuth = brightest_horizon_azimuth(scene, method);
    let zenith = eval(scene, Direction::from_degrees(0.0, 0.0), method);
    let horizon = eval(
        scene,
        Direction::from_degrees(HORIZON_ZENITH_DEG, azimuth),
        method,
    );
    let mut h = json(&horizon);
    h["zenith_deg"] = json!(HORIZON_ZENITH_DEG);
    h["azimuth_deg"] = json!(azimuth);
    json!({
        "zenith": json(&zenith),
        "horizon": h,
        "lamps": lamps(scene),
        "wavelength_nodes_nm": skyglow_core::products::colour::DEFAULT_NODES_NM,
        "node_error_bound": skyglow_core::products::colour::NODE_ERROR_BOUND,
        "zero_points": "Johnson B, V, R: Bessell 1990 passbands, Bessell, Castelli & Plez 1998 zero points (Vega-based), energy integration",
    })
}

/// The colour section as lines of the report's table.
pub fn report_lines(c: &Value) -> String {
    let row = |label: &str, b: &Value| {
        let f = |k: &str| b[k].as_f64().map_or("-".to_string(), |v| format!("{v:.3}"));
        format!(
            "{label:28} B {:>7}  V {:>7}  R {:>7} mag/arcsec2   scotopic/photopic {}\n",
            f("B_mag_arcsec2"),
            f("V_mag_arcsec2"),
            f("R_mag_arcsec2"),
            f("scotopic_photopic_ratio")
        )
    };
    let lamps: Vec<String> = c["lamps"]
        .as_array()
        .map(|a| {
            a.iter()
                .map(|l| format!("{} ({})", l[0].as_str().unwrap_or("?"), l[1]))
                .collect()
        })
        .unwrap_or_default();
    format!(
        "\ncolour (lamps: {}; artificial light only)\n{}{}",
        lamps.join(", "),
        row("zenith", &c["zenith"]),
        row(
            &format!(
                "horizon (z 80°, az {}°)",
                c["horizon"]["azimuth_deg"].as_f64().unwrap_or(0.0)
            ),
            &c["horizon"]
        )
    )
}
