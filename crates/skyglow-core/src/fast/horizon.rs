//! A point city's horizon edge: on a curved Earth, below an elevation that depends on the relative
//! azimuth β no line of sight reaches the city's light (docs/model.md §4). The tables' and the
//! kernels' elevation axes start from it.

use std::f64::consts::FRAC_PI_2;

/// The elevation of a city's horizon edge at relative azimuth β (0 where there is none): below
/// it there is no light at all.
#[inline]
pub(crate) fn edge_elevation(edge_tan_chi: Option<f64>, beta: f64) -> f64 {
    match edge_tan_chi {
        Some(t) => (-beta.cos() * t).max(0.0).atan(),
        None => 0.0,
    }
}

/// Half the width (in −cos β) over which [`table_edge`] rounds the edge's corner at β = 90°.
pub const EDGE_ROUNDING: f64 = 0.15;

/// The edge the table's elevation axis starts from: [`edge_elevation`] with its corner at β = 90°
/// (where the edge leaves the horizon with slope tan χ) rounded into a parabola, so that the table's
/// coordinates are smooth. The edge's kink made ln b kinked along β = 90° in those coordinates,
/// which Catmull-Rom follows only to first order: a city 300 km away missed 1 % there at every
/// step and its table was bypassed. Never above the true edge, so every lit direction is in the
/// table; between the two the table holds the zeros of the unlit sky.
#[inline]
pub(crate) fn table_edge(edge_tan_chi: Option<f64>, beta: f64) -> f64 {
    let Some(t) = edge_tan_chi else {
        return 0.0;
    };
    let x = -beta.cos();
    let ramp = if x <= 0.0 {
        0.0
    } else if x < 2.0 * EDGE_ROUNDING {
        x * x / (4.0 * EDGE_ROUNDING)
    } else {
        x - EDGE_ROUNDING
    };
    (ramp * t).atan()
}

/// tan χ of a point city's horizon edge (see `CityTable::edge_tan_chi`) on a sphere of radius
/// `sphere_radius_km`, the city `distance_km` away (χ = d / R) with the observer
/// `observer_height_km` above its ground: `None` where the observer is above the city's horizon
/// plane (docs/model.md §4: u0's numerator ≤ 0), so that no line of sight has an edge.
pub(crate) fn horizon_edge_tan_chi(
    sphere_radius_km: f64,
    distance_km: f64,
    observer_height_km: f64,
) -> Option<f64> {
    let (r, chi) = (sphere_radius_km, distance_km / sphere_radius_km);
    let plane_height = observer_height_km * chi.cos() - 2.0 * r * (0.5 * chi).sin().powi(2);
    (plane_height < 0.0 && chi < FRAC_PI_2).then(|| chi.tan())
}
