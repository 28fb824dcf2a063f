//! `skyglow plan`: the render plan of a scene for the whole sky, as text or JSON.

use crate::args::PlanArgs;
use crate::scene_arg;
use anyhow::Result;
use skyglow_core::RenderPlan;
use skyglow_core::plan::Views;

pub fn run(args: PlanArgs) -> Result<()> {
    let named = scene_arg::resolve_with_site(args.scene.as_deref(), &args.site)?;
    let plan = RenderPlan::new(&named.scene, &Views::hemisphere());
    let text = if args.json {
        serde_json::to_string_pretty(&plan)? + "\n"
    } else {
        describe(&named.name, &plan)
    };
    crate::out::stdout(&text)?;
    Ok(())
}

/// The plan as a short report: one line per effect and per city.
fn describe(scene_name: &str, plan: &RenderPlan) -> String {
    let mut out = format!(
        "render plan for {scene_name} (tolerance {}, estimated error {:.2e})\n",
        plan.tolerance,
        plan.estimated_error()
    );
    let e = &plan.effects;
    for (name, d) in [
        ("aerosol scattering", &e.aerosol_scattering),
        ("double scattering", &e.double_scattering),
        ("earth curvature", &e.earth_curvature),
        ("extended cities", &e.extended_cities),
    ] {
        out.push_str(&format!(
            "  {name:<19} {:<3} {:<6} error {:.1e}  {}\n",
            if d.enabled { "on" } else { "off" },
            if d.forced { "forced" } else { "auto" },
            d.estimated_error,
            d.reason
        ));
    }
    for c in &plan.cities {
        let model = serde_json::to_value(c.model)
            .ok()
            .and_then(|v| v.as_str().map(str::to_string))
            .unwrap_or_default();
        out.push_str(&format!(
            "  city {} {model:<6} error {:.1e}  {}\n",
            crate::table::left(&c.name, 14),
            c.estimated_error,
            c.reason
        ));
    }
    out
}
