//! Debug: one curved column, core against twin.
use skyglow_core::extinction::{ColumnRule, curved_column_km};
fn main() {
    let a: Vec<f64> = std::env::args()
        .skip(1)
        .filter_map(|a| a.parse().ok())
        .collect();
    let (k, h0, l, mu) = (a[0], a[1], a[2], a[3]);
    let r = ColumnRule::REFERENCE;
    let c = curved_column_km(k, 6371.0, h0, l, mu, r);
    let c48 = curved_column_km(
        k,
        6371.0,
        h0,
        l,
        mu,
        ColumnRule {
            nodes: 48,
            max_efolds: 60.0,
        },
    );
    let t = skyglow_gpu::twin::curved_column_km(
        k as f32, 6371.0, h0 as f32, l as f32, mu as f32, 12, 40.0,
    );
    println!(
        "core {c:.9e} core48 {c48:.9e} twin {t:.9e} rel {:.2e} core-vs-48 {:.2e}",
        (t as f64 - c) / c,
        (c - c48) / c48
    );
}
