//! docs/model.md section 11.2: every tabulated number reproduced by the reference method.

mod common;
use common::*;

/// Agreement required with the independent high-precision computation (the issue asks 0.5 %).
const TABLE_TOLERANCE: f64 = 0.005;

fn check_rows(filter: impl Fn(&ReferenceRow) -> bool) {
    let mut worst: f64 = 0.0;
    let mut failures = Vec::new();
    for row in reference_rows().iter().filter(|r| filter(r)) {
        let scene = scene_for(row);
        let got = nanolamberts(&scene, row.zenith_deg, row.beta_deg, &reference());
        let rel = (got - row.nanolamberts).abs() / row.nanolamberts;
        worst = worst.max(rel);
        println!(
            "{} {:6} D={:5} z={:4} beta={:5} {:40} want {:12.6} got {:12.6} rel {:.2e}",
            row.table,
            row.geometry,
            row.distance_km,
            row.zenith_deg,
            row.beta_deg,
            row.variant,
            row.nanolamberts,
            got,
            rel
        );
        if rel.is_nan() || rel > TABLE_TOLERANCE {
            failures.push(format!("{row:?}: got {got}, rel {rel:.3e}"));
        }
    }
    println!("worst relative difference {worst:.3e}");
    assert!(
        failures.is_empty(),
        "{} rows off by more than {TABLE_TOLERANCE}:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn t1_zenith_brightness_against_distance_all_six_columns() {
    check_rows(|r| r.table == "T1");
}

#[test]
fn t2_brightness_against_zenith_angle_towards_away_and_side() {
    check_rows(|r| r.table == "T2");
}

#[test]
fn t4_disk_against_point_and_the_observer_inside_the_disk() {
    check_rows(|r| r.table == "T4");
}
