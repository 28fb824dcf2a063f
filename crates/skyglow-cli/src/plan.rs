//! `skyglow plan`: the render plan of a scene for the whole sky, as text or JSON; and what the
//! commands that plan share: the planner's bar on stderr and `--timings`, where a command's time
//! went.

use crate::args::PlanArgs;
use crate::out::say;
use crate::scene_arg;
use anyhow::Result;
use indicatif::ProgressBar;
use serde_json::{Value, json};
use skyglow_core::plan::{CityModel, Views};
use skyglow_core::{RenderPlan, Scene};
use skyglow_model::methods::{FastParams, Method};
use std::time::Instant;

pub fn run(args: PlanArgs) -> Result<()> {
    let named = scene_arg::resolve_with_site(args.scene.as_deref(), &args.site)?;
    // The plan every method but the reference renders the whole sky under.
    let fast = Method::Fast(FastParams {
        tolerance: named.scene.render.tolerance,
    });
    let (plan, _) = planned(&named.scene, &Views::hemisphere(), &fast);
    let text = if args.json {
        serde_json::to_string_pretty(&plan)? + "\n"
    } else {
        describe(&named.name, &plan)
    };
    crate::out::stdout(&text)?;
    Ok(())
}

/// A bar on stderr while the planner probes the cities (hidden where stderr is not a terminal):
/// [`PlanBar::progress`] is the planner's progress callback, and the bar goes once the plan is
/// made.
pub struct PlanBar(ProgressBar);

impl PlanBar {
    /// The bar, shown from its first step.
    pub fn start() -> PlanBar {
        PlanBar(crate::out::progress_bar("planning", 0, "city probes"))
    }

    /// `done` of `total` city probes (each pass of the plan over the cities counts them again).
    pub fn progress(&self, done: usize, total: usize) {
        self.0.set_length(total as u64);
        self.0.set_position(done as u64);
        if done == total {
            self.0.finish_and_clear();
        }
    }
}

/// The plan for `views` of `scene` under `method` ([`RenderPlan::for_method_with_progress`]),
/// with the planner's bar on stderr, and the seconds it took.
pub fn planned(scene: &Scene, views: &Views, method: &Method) -> (RenderPlan, f64) {
    let bar = PlanBar::start();
    let start = Instant::now();
    let plan =
        RenderPlan::for_method_with_progress(scene, views, method, &|d, t| bar.progress(d, t));
    bar.0.finish_and_clear();
    (plan, start.elapsed().as_secs_f64())
}

/// Where a command's time went (`--timings`): its phases in order, each with its wall time and
/// the counts that explain it, and the time since the command started.
pub struct Timings {
    start: Instant,
    phases: Vec<(&'static str, f64, String)>,
    counts: Vec<(&'static str, u64)>,
}

impl Timings {
    /// Timings from now.
    pub fn start() -> Timings {
        Timings {
            start: Instant::now(),
            phases: Vec::new(),
            counts: Vec::new(),
        }
    }

    /// Seconds since the start.
    pub fn elapsed(&self) -> f64 {
        self.start.elapsed().as_secs_f64()
    }

    /// Phase `name` took `seconds`; `note` says what it did (counts, for people).
    pub fn phase(&mut self, name: &'static str, seconds: f64, note: impl Into<String>) {
        self.phases.push((name, seconds, note.into()));
    }

    /// `f` timed as phase `name`, noted `note`.
    pub fn time<T>(&mut self, name: &'static str, note: &str, f: impl FnOnce() -> T) -> T {
        let start = Instant::now();
        let value = f();
        self.phase(name, start.elapsed().as_secs_f64(), note);
        value
    }

    /// A count the timings' JSON gives (`counts.<name>`).
    pub fn count(&mut self, name: &'static str, value: u64) {
        self.counts.push((name, value));
    }

    /// The scene's cities and the plan's decisions for them, as counts and as `plan`'s note.
    pub fn plan(&mut self, plan: &RenderPlan, seconds: f64) {
        let of = |model: CityModel| plan.cities.iter().filter(|c| c.model == model).count();
        let (points, disks, culled) = (
            of(CityModel::Point),
            of(CityModel::Disk),
            of(CityModel::Culled),
        );
        self.phase(
            "plan",
            seconds,
            format!("{points} points, {disks} disks, {culled} culled"),
        );
        for (name, value) in [
            ("cities", plan.cities.len()),
            ("points", points),
            ("disks", disks),
            ("culled", culled),
        ] {
            self.count(name, value as u64);
        }
    }

    /// `{"<phase>_s": seconds, ..., "total_s": seconds since the start, "counts": {...}}`: the
    /// total is taken now, so that a command's JSON holds all but its own writing.
    pub fn json(&self) -> Value {
        let mut out = json!({});
        for (name, seconds, _) in &self.phases {
            out[format!("{name}_s")] = json!(seconds);
        }
        out["total_s"] = json!(self.elapsed());
        out["counts"] = self
            .counts
            .iter()
            .map(|(k, v)| (k.to_string(), json!(v)))
            .collect();
        out
    }

    /// The phases and the total as a short aligned table on stderr.
    pub fn print(&self) {
        let row = |name: &str, seconds: f64, note: &str| {
            format!("  {name:<10} {seconds:>9.3} s  {note}")
                .trim_end()
                .to_string()
        };
        let total = self.elapsed();
        say!("timings:");
        for (name, seconds, note) in &self.phases {
            say!("{}", row(name, *seconds, note));
        }
        let parts: f64 = self.phases.iter().map(|p| p.1).sum();
        say!(
            "{}",
            row(
                "total",
                total,
                &format!("{:.3} s outside the phases", (total - parts).max(0.0))
            )
        );
    }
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
