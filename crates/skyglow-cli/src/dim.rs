//! `skyglow dim`: the least light the cities must give up to meet a target. The sky is linear in
//! each city's light, so every indicator is Σ fᵢ aᵢ with aᵢ the city's own indicator and fᵢ ∈ [0, 1]
//! the share of its light it keeps; maximising the light kept, Σ fᵢ Φᵢ (Φᵢ its upward flux), under
//! the targets is a linear programme, solved with good_lp's pure-Rust microlp. The solution is then
//! re-rendered to check it.

use crate::args::DimArgs;
use crate::report::{Measurement, measure};
use crate::scene_arg;
use anyhow::{Context, Result, bail};
use good_lp::{
    Expression, ProblemVariables, ResolutionError, Solution, SolverModel, microlp, variable,
};
use serde_json::{Value, json};
use skyglow_core::products::indicators::{GridSpec, Linear};
use skyglow_core::scene::CityOutput;
use skyglow_core::{Method, Scene};
use skyglow_model::units::mag_arcsec2_to_cd_m2;
use std::fmt::Write as _;

/// Which indicator a target bounds.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Indicator {
    /// Zenith luminance.
    Zenith,
    /// Mean at 60° zenith distance.
    Zenith60,
    /// All-sky mean.
    AllSky,
    /// Mean of the 10° above the horizon.
    Horizon10,
    /// Horizontal illuminance.
    Horizontal,
    /// Vertical illuminance, every facing.
    Vertical,
    /// SQM-L reading at the zenith.
    Sqm,
}

/// How a target's value is expressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Unit {
    /// Artificial / natural, at most.
    Ratio,
    /// Artificial luminance, cd/m², at most.
    CdM2,
    /// Artificial illuminance, lux, at most.
    Lux,
    /// Total sky (natural included), mag/arcsec², at least.
    Mag,
}

/// One target, e.g. `zenith_ratio<=0.1`.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    /// The text it was given as.
    pub text: String,
    /// The indicator.
    pub indicator: Indicator,
    /// Its unit.
    pub unit: Unit,
    /// The bound.
    pub value: f64,
}

/// The names a target may use.
pub const TARGET_NAMES: &str = "zenith, zenith_60, allsky, horizon_10deg with _ratio (<=), _cd_m2 (<=) or _mag (>=); horizontal_lux, horizontal_ratio, vertical_lux, vertical_ratio (<=); sqm_mag (>=)";

/// Parse `NAME<=VALUE` or `NAME>=VALUE`.
pub fn parse_target(text: &str) -> Result<Target> {
    let (name, op, value) = if let Some((n, v)) = text.split_once("<=") {
        (n, "<=", v)
    } else if let Some((n, v)) = text.split_once(">=") {
        (n, ">=", v)
    } else {
        bail!("target `{text}`: expected NAME<=VALUE or NAME>=VALUE (names: {TARGET_NAMES})");
    };
    let value: f64 = value
        .trim()
        .parse()
        .ok()
        .filter(|v: &f64| v.is_finite())
        .with_context(|| format!("target `{text}`: `{}` is not a number", value.trim()))?;
    let name = name.trim();
    let (stem, unit) = match name.rsplit_once('_') {
        Some((s, "ratio")) => (s, Unit::Ratio),
        Some((s, "mag")) => (s, Unit::Mag),
        Some((s, "lux")) => (s, Unit::Lux),
        _ => match name.strip_suffix("_cd_m2") {
            Some(s) => (s, Unit::CdM2),
            None => bail!("target `{text}`: unknown indicator `{name}` (names: {TARGET_NAMES})"),
        },
    };
    let indicator = match stem {
        "zenith" => Indicator::Zenith,
        "zenith_60" => Indicator::Zenith60,
        "allsky" | "all_sky" | "all_sky_mean" => Indicator::AllSky,
        "horizon_10deg" | "horizon_10deg_mean" => Indicator::Horizon10,
        "horizontal" | "horizontal_illuminance" => Indicator::Horizontal,
        "vertical" | "max_vertical_illuminance" => Indicator::Vertical,
        "sqm" | "sqm_zenith" => Indicator::Sqm,
        _ => bail!("target `{text}`: unknown indicator `{name}` (names: {TARGET_NAMES})"),
    };
    let illuminance = matches!(indicator, Indicator::Horizontal | Indicator::Vertical);
    let fits = match unit {
        Unit::Ratio => indicator != Indicator::Sqm,
        Unit::CdM2 => !illuminance && indicator != Indicator::Sqm,
        Unit::Lux => illuminance,
        Unit::Mag => !illuminance,
    };
    if !fits {
        bail!("target `{text}`: `{name}` is not one of: {TARGET_NAMES}");
    }
    let wanted = if unit == Unit::Mag { ">=" } else { "<=" };
    if op != wanted {
        bail!(
            "target `{text}`: a target limits the light, so it is `{name}{wanted}VALUE` (a magnitude at least, a luminance or ratio at most)"
        );
    }
    if unit != Unit::Mag && value < 0.0 {
        bail!("target `{text}`: the bound must be at least 0");
    }
    Ok(Target {
        text: text.to_string(),
        indicator,
        unit,
        value,
    })
}

/// The values of `indicator` in `l` (one, or one per facing for vertical illuminance).
fn values(l: &Linear, indicator: Indicator) -> Vec<f64> {
    match indicator {
        Indicator::Zenith => vec![l.zenith_cd_m2],
        Indicator::Zenith60 => vec![l.zenith_60_cd_m2],
        Indicator::AllSky => vec![l.all_sky_mean_cd_m2],
        Indicator::Horizon10 => vec![l.horizon_10deg_mean_cd_m2],
        Indicator::Horizontal => vec![l.horizontal_illuminance_lux],
        Indicator::Vertical => l.vertical_illuminance_lux.clone(),
        Indicator::Sqm => vec![l.sqm_weighted_cd_m2],
    }
}

/// The largest artificial value allowed for each component of `t`, given the natural sky's.
fn limits(t: &Target, natural: &Linear) -> Vec<f64> {
    values(natural, t.indicator)
        .into_iter()
        .map(|n| match t.unit {
            Unit::Ratio => t.value * n,
            Unit::CdM2 | Unit::Lux => t.value,
            Unit::Mag => mag_arcsec2_to_cd_m2(t.value) - n,
        })
        .collect()
}

/// How a target fares in a sky: the worst component's artificial value against its limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// Artificial value (of the worst component, the one nearest or furthest past its limit).
    pub value: f64,
    /// Its limit.
    pub limit: f64,
}

impl Check {
    fn of(t: &Target, art: &Linear, natural: &Linear) -> Check {
        values(art, t.indicator)
            .into_iter()
            .zip(limits(t, natural))
            .map(|(value, limit)| Check { value, limit })
            .max_by(|a, b| (a.value - a.limit).total_cmp(&(b.value - b.limit)))
            .unwrap_or(Check {
                value: 0.0,
                limit: 0.0,
            })
    }
}

/// A solved dimming.
#[derive(Debug, Clone, PartialEq)]
pub struct Dimming {
    /// The share of its light each city keeps, in the scene's order.
    pub factors: Vec<f64>,
    /// Each city's upward flux before, lm.
    pub upward_flux_lm: Vec<f64>,
}

/// Why no dimming meets the targets.
#[derive(Debug, Clone, PartialEq)]
pub struct NoSolution {
    /// The target that cannot be met, with what remains when every dimmable city is dark.
    pub reason: String,
}

/// One observing site of a joint dimming: its measurement, and for each of its cities the index of
/// that city among all the sites' cities (sites that share a city share its factor).
pub struct Site<'a> {
    /// The site's name (its scene's).
    pub name: String,
    /// Its sky measured.
    pub m: &'a Measurement,
    /// Its cities' indices among all cities.
    pub global: Vec<usize>,
}

impl Site<'_> {
    /// This site's share of the factors of all cities.
    fn local(&self, global_factors: &[f64]) -> Vec<f64> {
        self.global
            .iter()
            .map(|&g| global_factors.get(g).copied().unwrap_or(1.0))
            .collect()
    }
}

/// Solve for the least light removed from the cities marked in `dimmable` that meets `targets`
/// at one site (the command always goes through [`solve_sites`]).
#[cfg(test)]
pub fn solve(
    m: &Measurement,
    targets: &[Target],
    dimmable: &[bool],
) -> Result<std::result::Result<Dimming, NoSolution>> {
    let site = Site {
        name: String::new(),
        m,
        global: (0..m.sky.cities.len()).collect(),
    };
    solve_sites(&[site], targets, dimmable)
}

/// [`solve`] with the targets met at every site at once; `dimmable` is over all cities.
pub fn solve_sites(
    sites: &[Site],
    targets: &[Target],
    dimmable: &[bool],
) -> Result<std::result::Result<Dimming, NoSolution>> {
    // Each city's upward flux, from the first site that has it.
    let mut flux = vec![f64::NAN; dimmable.len()];
    for site in sites {
        for (c, &g) in site.m.sky.cities.iter().zip(&site.global) {
            if let Some(slot) = flux.get_mut(g).filter(|v| v.is_nan()) {
                *slot = c.optics.emission.upward_flux_lm();
            }
        }
    }
    let flux: Vec<f64> = flux
        .iter()
        .map(|v| if v.is_nan() { 0.0 } else { *v })
        .collect();
    // What the fixed cities give on their own: if it breaks a target, nothing can meet it.
    let fixed: Vec<f64> = dimmable
        .iter()
        .map(|&d| if d { 0.0 } else { 1.0 })
        .collect();
    for site in sites {
        let floor = site.m.fine.artificial(Some(&site.local(&fixed)));
        for t in targets {
            let c = Check::of(t, &floor, &site.m.fine.natural);
            if c.value > c.limit {
                return Ok(Err(NoSolution {
                    reason: format!(
                        "`{}` cannot be met{}: with every dimmable city dark the rest still give {:.4e} against a limit of {:.4e}{}",
                        t.text,
                        if site.name.is_empty() {
                            String::new()
                        } else {
                            format!(" at {}", site.name)
                        },
                        c.value,
                        c.limit,
                        if c.limit < 0.0 {
                            " (the target asks for a sky darker than the natural sky alone)"
                        } else {
                            ""
                        }
                    ),
                }));
            }
        }
    }
    let scale = flux
        .iter()
        .copied()
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let mut vars = ProblemVariables::new();
    let f: Vec<_> = dimmable
        .iter()
        .map(|&d| {
            vars.add(if d {
                variable().min(0.0).max(1.0)
            } else {
                variable().min(1.0).max(1.0)
            })
        })
        .collect();
    let kept: Expression = f.iter().zip(&flux).map(|(&v, &p)| (p / scale) * v).sum();
    let mut problem = vars.maximise(kept).using(microlp);
    for site in sites {
        for t in targets {
            let rows: Vec<Vec<f64>> = site
                .m
                .fine
                .per_source
                .iter()
                .map(|l| values(l, t.indicator))
                .collect();
            for (k, limit) in limits(t, &site.m.fine.natural).into_iter().enumerate() {
                let coeffs: Vec<f64> = rows
                    .iter()
                    .map(|r| r.get(k).copied().unwrap_or(0.0))
                    .collect();
                // Each row scaled to order 1: the luminances are ~1e-6 cd/m², below the solver's
                // epsilons.
                let norm = coeffs.iter().fold(limit.abs(), |a, &b| a.max(b.abs()));
                if norm <= 0.0 {
                    continue;
                }
                let lhs: Expression = site
                    .global
                    .iter()
                    .zip(&coeffs)
                    .filter_map(|(&g, &a)| f.get(g).map(|&v| (a / norm) * v))
                    .sum();
                problem = problem.with(lhs.leq(limit / norm));
            }
        }
    }
    match problem.solve() {
        Ok(solution) => Ok(Ok(Dimming {
            factors: f
                .iter()
                .map(|&v| solution.value(v).clamp(0.0, 1.0))
                .collect(),
            upward_flux_lm: flux,
        })),
        Err(ResolutionError::Infeasible) => Ok(Err(NoSolution {
            reason: "the targets cannot all be met together".to_string(),
        })),
        Err(e) => bail!("the linear programme failed: {e}"),
    }
}

/// `scene` with each city's light scaled by its factor (cities at 0 left out).
pub fn dimmed_scene(scene: &Scene, factors: &[f64]) -> Scene {
    let mut out = scene.clone();
    out.cities = scene
        .cities
        .iter()
        .zip(factors)
        .filter(|&(_, &f)| f > 0.0)
        .map(|(c, &f)| {
            let mut c = c.clone();
            match &mut c.output {
                CityOutput::Population { .. } => {
                    let lm = c
                        .lumens_per_person
                        .unwrap_or(scene.emission.lumens_per_person);
                    c.lumens_per_person = Some(lm * f);
                }
                CityOutput::UpwardFlux { upward_flux_lm } => *upward_flux_lm *= f,
            }
            c
        })
        .collect();
    out
}

/// Each target in the predicted (linear) and the re-rendered sky: (target, predicted, measured).
pub fn verify(
    scene: &Scene,
    method: &Method,
    spec: GridSpec,
    m: &Measurement,
    targets: &[Target],
    d: &Dimming,
) -> Result<Vec<(Target, Check, Check)>> {
    let predicted = m.fine.artificial(Some(&d.factors));
    let again = measure(&dimmed_scene(scene, &d.factors), method, spec)?;
    let measured = again.fine.artificial(None);
    Ok(targets
        .iter()
        .map(|t| {
            (
                t.clone(),
                Check::of(t, &predicted, &m.fine.natural),
                Check::of(t, &measured, &again.fine.natural),
            )
        })
        .collect())
}

pub fn run(args: DimArgs) -> Result<()> {
    let targets: Vec<Target> = args
        .target
        .iter()
        .map(|t| parse_target(t))
        .collect::<Result<_>>()?;
    let mut scenes = vec![scene_arg::resolve_with_site(
        args.scene.as_deref(),
        &args.site,
    )?];
    for extra in &args.site_scene {
        scenes.push(scene_arg::resolve(Some(extra))?);
    }
    let mut methods = Vec::new();
    for named in &mut scenes {
        methods.push(scene_arg::method(&args.method, &mut named.scene)?);
    }
    // All sites' cities, matched by name.
    let mut names: Vec<String> = Vec::new();
    let mut globals = Vec::new();
    for named in &scenes {
        let mut global = Vec::new();
        for c in &named.scene.cities {
            let g = names.iter().position(|n| *n == c.name).unwrap_or_else(|| {
                names.push(c.name.clone());
                names.len() - 1
            });
            global.push(g);
        }
        globals.push(global);
    }
    if let Some(unknown) = args.only.iter().find(|n| !names.contains(n)) {
        bail!(
            "--only: no city named `{unknown}` (cities: {})",
            names.join(", ")
        );
    }
    let dimmable: Vec<bool> = names
        .iter()
        .map(|n| args.only.is_empty() || args.only.contains(n))
        .collect();
    let spec = GridSpec::REPORT;
    let mut measured = Vec::new();
    for (named, method) in scenes.iter().zip(&methods) {
        measured.push(measure(&named.scene, method, spec)?);
    }
    let sites: Vec<Site> = scenes
        .iter()
        .zip(&measured)
        .zip(globals)
        .map(|((named, m), global)| Site {
            name: named.name.clone(),
            m,
            global,
        })
        .collect();
    let tolerance = scenes[0].scene.render.tolerance;
    let site_names: Vec<&str> = scenes.iter().map(|n| n.name.as_str()).collect();
    let out = match solve_sites(&sites, &targets, &dimmable)? {
        Err(none) => {
            json!({"sites": site_names, "solution": Value::Null, "no_solution": none.reason})
        }
        Ok(d) => {
            let mut checks = Vec::new();
            for ((site, named), method) in sites.iter().zip(&scenes).zip(&methods) {
                let local = Dimming {
                    factors: site.local(&d.factors),
                    upward_flux_lm: Vec::new(),
                };
                for (t, p, r) in verify(&named.scene, method, spec, site.m, &targets, &local)? {
                    checks.push((site.name.clone(), t, p, r));
                }
            }
            to_json(&site_names, &names, &d, &checks, tolerance)
        }
    };
    let text = if args.json {
        serde_json::to_string_pretty(&out)? + "\n"
    } else {
        describe(&out)
    };
    crate::out::stdout(&text)?;
    if out["no_solution"].is_string() {
        bail!("no dimming of the cities meets the target");
    }
    Ok(())
}

/// Whether a re-rendered check meets its limit within the render's relative tolerance.
fn met(c: &Check, tolerance: f64) -> bool {
    c.value <= c.limit + tolerance * c.value.abs().max(c.limit.abs())
}

fn to_json(
    sites: &[&str],
    names: &[String],
    d: &Dimming,
    checks: &[(String, Target, Check, Check)],
    tolerance: f64,
) -> Value {
    let cities: Vec<Value> = names
        .iter()
        .zip(d.factors.iter().zip(&d.upward_flux_lm))
        .map(|(name, (&f, &p))| {
            json!({"name": name, "factor": f, "reduction": 1.0 - f,
                   "upward_flux_lm": p, "upward_flux_removed_lm": (1.0 - f) * p})
        })
        .collect();
    let removed: f64 = d
        .factors
        .iter()
        .zip(&d.upward_flux_lm)
        .map(|(f, p)| (1.0 - f) * p)
        .sum::<f64>()
        .max(0.0);
    let total: f64 = d.upward_flux_lm.iter().sum();
    let targets: Vec<Value> = checks
        .iter()
        .map(|(site, t, p, r)| {
            json!({"site": site, "target": t.text, "limit_artificial": p.limit, "predicted_artificial": p.value,
                   "rerendered_artificial": r.value, "rerendered_limit": r.limit,
                   "linear_prediction_error": if r.value != 0.0 { p.value / r.value - 1.0 } else { 0.0 },
                   "met": met(r, tolerance)})
        })
        .collect();
    json!({
        "sites": sites,
        "cities": cities,
        "upward_flux_removed_lm": removed,
        "upward_flux_removed_fraction": if total > 0.0 { removed / total } else { 0.0 },
        "targets": targets,
        "tolerance": tolerance,
        "all_met": checks.iter().all(|(_, _, _, r)| met(r, tolerance)),
    })
}

fn describe(r: &Value) -> String {
    let mut t = String::new();
    if let Some(reason) = r["no_solution"].as_str() {
        let _ = writeln!(t, "no solution: {reason}");
        return t;
    }
    let _ = writeln!(
        t,
        "{:<24} {:>10} {:>16}",
        "city", "reduction", "flux removed"
    );
    for c in r["cities"].as_array().map(Vec::as_slice).unwrap_or(&[]) {
        let _ = writeln!(
            t,
            "{} {:>9.1} % {:>13.3e} lm",
            crate::table::left(c["name"].as_str().unwrap_or("?"), 24),
            100.0 * c["reduction"].as_f64().unwrap_or(0.0),
            c["upward_flux_removed_lm"].as_f64().unwrap_or(0.0)
        );
    }
    let _ = writeln!(
        t,
        "total upward flux removed: {:.3e} lm ({:.1} %)\n",
        r["upward_flux_removed_lm"].as_f64().unwrap_or(0.0),
        100.0 * r["upward_flux_removed_fraction"].as_f64().unwrap_or(0.0)
    );
    let _ = writeln!(
        t,
        "{:<26} {:>12} {:>12} {:>12}  status  site",
        "target", "limit", "predicted", "re-rendered"
    );
    for c in r["targets"].as_array().map(Vec::as_slice).unwrap_or(&[]) {
        let _ = writeln!(
            t,
            "{:<26} {:>12.4e} {:>12.4e} {:>12.4e}  {}  {}",
            c["target"].as_str().unwrap_or("?"),
            c["limit_artificial"].as_f64().unwrap_or(f64::NAN),
            c["predicted_artificial"].as_f64().unwrap_or(f64::NAN),
            c["rerendered_artificial"].as_f64().unwrap_or(f64::NAN),
            if c["met"].as_bool().unwrap_or(false) {
                "met"
            } else {
                "MISSED"
            },
            c["site"].as_str().unwrap_or("")
        );
    }
    let _ = writeln!(
        t,
        "(artificial values, in the target's indicator's unit: cd/m2 or lux; met = within the render's tolerance {})",
        r["tolerance"]
    );
    t
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A coarse grid: these tests check the solver and linearity, not the quadrature.
    const GRID: GridSpec = GridSpec {
        zenith_nodes_per_panel: 4,
        azimuth_steps: 96,
    };

    fn fast() -> Method {
        Method::Fast(Default::default())
    }

    fn targets(texts: &[&str]) -> Vec<Target> {
        texts
            .iter()
            .map(|t| parse_target(t).expect("a valid target"))
            .collect()
    }

    #[test]
    fn the_dimming_solution_meets_the_target_and_the_sky_is_linear_in_it() {
        let scene = Scene::default();
        let m = measure(&scene, &fast(), GRID).expect("measured");
        let t = targets(&["zenith_ratio<=0.05", "allsky_mag>=21.4"]);
        let d = solve(&m, &t, &[true; 3])
            .expect("solved")
            .expect("a solution");
        let checks = verify(&scene, &fast(), GRID, &m, &t, &d).expect("re-rendered");
        for (t, predicted, rerendered) in &checks {
            assert!(predicted.value <= predicted.limit * (1.0 + 1e-6), "{t:?}");
            // Linearity: the sky of the dimmed scene is the factors' sum of the cities' skies.
            assert!(
                (rerendered.value / predicted.value - 1.0).abs() < 1e-6,
                "{t:?}: {predicted:?} against {rerendered:?}"
            );
            assert!(met(rerendered, 0.01));
        }
        // The least light removed: at least one target is active (removing less would break it).
        assert!(
            checks
                .iter()
                .any(|(_, p, _)| (p.value / p.limit - 1.0).abs() < 1e-6)
        );
        assert!(d.factors.iter().any(|&f| f < 1.0));
    }

    #[test]
    fn a_target_the_remaining_cities_break_has_no_solution() {
        let scene = Scene::default();
        let m = measure(&scene, &fast(), GRID).expect("measured");
        // Darker than the natural sky alone.
        let none = solve(&m, &targets(&["sqm_mag>=22.1"]), &[true; 3]).expect("ran");
        assert!(none.is_err());
        // Only B may be dimmed, and A and C alone are above 1 % of natural at the zenith.
        let none =
            solve(&m, &targets(&["zenith_ratio<=0.01"]), &[false, true, false]).expect("ran");
        assert!(none.is_err(), "{none:?}");
        // A target already met asks for nothing.
        let d = solve(&m, &targets(&["zenith_ratio<=10"]), &[true; 3])
            .expect("ran")
            .expect("a solution");
        assert!(d.factors.iter().all(|&f| (f - 1.0).abs() < 1e-9), "{d:?}");
    }

    #[test]
    fn sites_that_share_cities_are_solved_together() {
        // The second site sees the same three cities from 6 km further north.
        let here = Scene::default();
        let mut there = Scene::default();
        for c in &mut there.cities {
            if let skyglow_core::scene::CityPosition::Local { north_km, .. } = &mut c.position {
                *north_km -= 6.0;
            }
        }
        let (a, b) = (
            measure(&here, &fast(), GRID).expect("measured"),
            measure(&there, &fast(), GRID).expect("measured"),
        );
        let t = targets(&["zenith_ratio<=0.05"]);
        let site = |m, name: &str| Site {
            name: name.to_string(),
            m,
            global: vec![0, 1, 2],
        };
        let joint = solve_sites(&[site(&a, "here"), site(&b, "there")], &t, &[true; 3])
            .expect("solved")
            .expect("a solution");
        let removed = |d: &Dimming| -> f64 {
            d.factors
                .iter()
                .zip(&d.upward_flux_lm)
                .map(|(f, p)| (1.0 - f) * p)
                .sum()
        };
        for m in [&a, &b] {
            let alone = solve(m, &t, &[true; 3])
                .expect("solved")
                .expect("a solution");
            assert!(removed(&joint) >= removed(&alone) * (1.0 - 1e-9));
            let c = Check::of(
                &t[0],
                &m.fine.artificial(Some(&joint.factors)),
                &m.fine.natural,
            );
            assert!(c.value <= c.limit * (1.0 + 1e-6), "{c:?}");
        }
    }

    #[test]
    fn targets_parse_and_bad_ones_say_why() {
        let t = parse_target("allsky_mag>=21.5").expect("valid");
        assert_eq!(
            (t.indicator, t.unit, t.value),
            (Indicator::AllSky, Unit::Mag, 21.5)
        );
        let t = parse_target("zenith_60_cd_m2<=1e-5").expect("valid");
        assert_eq!((t.indicator, t.unit), (Indicator::Zenith60, Unit::CdM2));
        for bad in [
            "zenith_ratio>=0.1",
            "zenith<=0.1",
            "allsky_mag<=21",
            "sqm_ratio<=1",
            "horizontal_cd_m2<=1",
            "zenith_ratio<=abc",
            "zenith_ratio<=-1",
            "zenith_ratio=0.1",
            "zenith_ratio<=inf",
        ] {
            assert!(parse_target(bad).is_err(), "{bad}");
        }
    }
}
