//! `--timings` and the JSON's `timings`: where a command's time went, phase by phase. The values
//! are wall times, so only their form is checked: every phase there, finite and not negative,
//! and the phases within the total.

mod common;

use common::{skyglow, stderr};
use serde_json::Value;

/// The JSON's `timings` of `args`: each `<phase>_s` listed there, `total_s` at least their sum,
/// and the counts given; returns the object.
fn timings_of(args: &[&str], phases: &[&str], counts: &[&str]) -> Value {
    let o = skyglow(args);
    assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    let v: Value = serde_json::from_slice(&o.stdout).expect("one JSON object");
    let t = v["timings"].clone();
    let seconds = |key: &str| {
        let s = t[key].as_f64().unwrap_or(f64::NAN);
        assert!(s.is_finite() && s >= 0.0, "{args:?}: {key} = {}", t[key]);
        s
    };
    let parts: f64 = phases.iter().map(|p| seconds(&format!("{p}_s"))).sum();
    let total = seconds("total_s");
    assert!(total >= parts - 1e-6, "{args:?}: total {total} < {parts}");
    // Every key but the total and the counts is a phase named here.
    let keys: Vec<&String> = t.as_object().expect("an object").keys().collect();
    assert_eq!(keys.len(), phases.len() + 2, "{args:?}: {keys:?}");
    for count in counts {
        assert!(
            t["counts"][count].as_u64().is_some(),
            "{args:?}: no count {count}"
        );
    }
    t
}

#[test]
fn eval_json_has_its_timings() {
    let t = timings_of(
        &[
            "eval",
            "hard",
            "--zenith",
            "30",
            "--azimuth",
            "40",
            "--json",
            "--timings",
        ],
        &["scene", "plan", "prepare", "evaluation"],
        &["cities", "points", "disks", "culled", "evaluations"],
    );
    assert_eq!(t["counts"]["cities"], 5);
}

#[test]
fn report_json_has_its_timings() {
    let t = timings_of(
        &["report", "--json"],
        &["scene", "plan", "prepare", "tables", "evaluation"],
        &["cities", "points", "disks", "culled", "directions"],
    );
    assert_eq!(t["counts"]["cities"], 3);
}

/// `render --timings` prints each phase on stderr, and with stderr not a terminal no bar.
#[test]
fn render_timings_name_every_phase() {
    let dir = tempfile::tempdir().expect("temp dir");
    let exr = dir.path().join("sky.exr");
    let exr = exr.to_str().expect("utf8");
    let o = skyglow(&[
        "render",
        "--size",
        "24x24",
        "--backend",
        "cpu",
        "--timings",
        "-o",
        exr,
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stderr(&o);
    let table = text
        .split_once("timings:\n")
        .map(|(_, t)| t)
        .unwrap_or_else(|| panic!("no timings in {text}"));
    let names: Vec<&str> = (table.lines())
        .filter_map(|l| l.split_whitespace().next())
        .collect();
    assert_eq!(
        names,
        [
            "scene", "plan", "prepare", "tables", "pixels", "output", "total"
        ],
        "{text}"
    );
    assert!(
        !text.contains("planning") && !text.contains("rendering ["),
        "{text}"
    );
}
