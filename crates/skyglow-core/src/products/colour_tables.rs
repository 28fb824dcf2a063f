//! The fast method at a colour render's wavelength nodes together: one sky per node (the same
//! cities in each node's atmosphere, prepared under one plan), every point city tabulated for
//! all nodes on one grid and every direct evaluation one walk along the line of sight for all
//! nodes ([`CityTable::build_lanes`], [`PreparedCity::integral_lanes`]).
//!
//! Why: only the scattering and extinction coefficients depend on the wavelength; the geometry,
//! the emission, the scale heights, the phase functions and so the optical columns of both legs
//! (most of an integrand evaluation: the curved-Earth columns are quadratures) are the same at
//! every node. Rendered node by node, a colour render paid for all of them five times; here it
//! pays once and a few products per node. Each node's values are those its own sky would give
//! with the same grid and rule (`tests/colour.rs` checks them against the node skies evaluated
//! one by one); the grid is refined until every node's check passes, so each node keeps the
//! tolerance. Fields of many towns and disks are built node by node (they share no walk).

use crate::fast::field::TownField;
use crate::fast::sky::build_fields;
use crate::fast::tables::{CityTable, TableSettings};
use crate::sky::{Direction, PreparedCity, Sky};
use skyglow_model::atmosphere::Coefficients;
use skyglow_model::methods::{FastParams, Method};
use skyglow_model::units::CD_M2_PER_CD_KM2;
use std::sync::atomic::AtomicU64;

/// How one simulated city is evaluated at the nodes.
struct CityLanes {
    /// Its tables at each node, on one grid (empty: evaluated directly everywhere, an image too
    /// small to tabulate).
    tables: Vec<CityTable>,
    /// Whether a field of many towns holds it at each node (the node's own, see
    /// `ColourFastSky::fields`); then its table there is not used.
    in_field: Vec<bool>,
}

/// A scene at several wavelength nodes prepared for the fast method together.
pub struct ColourFastSky {
    /// The sky at each node, all under one plan (index-aligned cities).
    skies: Vec<Sky>,
    /// Each city's coefficients at each node, `[city][node]`.
    coefficients: Vec<Vec<Coefficients>>,
    /// Each city's evaluation at the nodes (`None` when culled).
    lanes: Vec<Option<CityLanes>>,
    /// Each node's fields of many towns.
    fields: Vec<Vec<TownField>>,
    direct: Method,
    tolerance: f64,
    faint_share: f64,
    build_evaluations: u64,
}

impl ColourFastSky {
    /// Prepare `skies` (one scene's cities at each node, prepared under one plan) for the fast
    /// method at `params`' tolerance, less what their plan used of it (as [`crate::fast::sky::FastSky::build`]);
    /// tabulated when `tabulate`, else every city evaluated directly (a small image).
    pub fn build(skies: &[Sky], params: &FastParams, tabulate: bool) -> Self {
        let tolerance = skies
            .iter()
            .map(|s| s.plan.method_tolerance())
            .fold(params.tolerance, f64::min);
        let settings = TableSettings::for_tolerance(tolerance);
        let direct = Method::Fast(FastParams { tolerance });
        let evaluations = AtomicU64::new(0);
        let cities = skies.first().map_or(0, |s| s.cities.len());
        let (mut fields, mut in_field) = (Vec::new(), Vec::new());
        let mut field_evaluations = 0;
        for sky in skies {
            let (f, members, n) = if tabulate {
                build_fields(sky, tolerance, &direct)
            } else {
                (Vec::new(), vec![false; cities], 0)
            };
            fields.push(f);
            in_field.push(members);
            field_evaluations += n;
        }
        let lanes = (0..cities)
            .map(|i| {
                if !skies[0].simulated[i] {
                    return None;
                }
                let in_field: Vec<bool> = in_field.iter().map(|f| f[i]).collect();
                let tables = if tabulate && !in_field.iter().all(|&f| f) {
                    let city: Vec<PreparedCity> =
                        skies.iter().map(|s| s.cities[i].clone()).collect();
                    CityTable::build_lanes(&city, &settings, &direct, &evaluations)
                } else {
                    Vec::new()
                };
                Some(CityLanes { tables, in_field })
            })
            .collect();
        let coefficients = (0..cities)
            .map(|i| {
                skies
                    .iter()
                    .map(|s| s.cities[i].optics.coefficients)
                    .collect()
            })
            .collect();
        let faint_share = crate::fast::tables::FAINT_SHARE;
        ColourFastSky {
            skies: skies.to_vec(),
            coefficients,
            lanes,
            fields,
            direct,
            tolerance,
            faint_share,
            build_evaluations: evaluations.into_inner() + field_evaluations,
        }
    }

    /// The number of nodes.
    pub fn nodes(&self) -> usize {
        self.skies.len()
    }

    /// Integrand evaluations spent building the tables and fields (a walk for all nodes
    /// counted once).
    pub fn build_evaluations(&self) -> u64 {
        self.build_evaluations
    }

    /// The tolerance the tables were built for.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// City `i`'s value (cd km⁻²) in `dir` at every node, directly: one walk for all nodes.
    fn direct(&self, i: usize, dir: Direction, out: &mut [f64]) -> u64 {
        self.skies[0].cities[i].integral_lanes(dir, &self.direct, &self.coefficients[i], out)
    }

    /// The luminance (cd/m²) in `dir` at every node into `out`, as
    /// [`crate::fast::sky::FastSky::luminance`] gives it at each node: the fields, the tables, the
    /// cities evaluated directly where a table is not to be trusted at any node, and the faint
    /// band's bounds kept within their share at every node. Returns the integrand evaluations.
    pub fn luminance(&self, dir: Direction, out: &mut [f64]) -> u64 {
        out.fill(0.0);
        if !dir.is_above_horizon() {
            return 0;
        }
        let nodes = self.nodes();
        let share = self.faint_share * self.tolerance;
        let mut evaluations = 0;
        for (total, fields) in out.iter_mut().zip(&self.fields) {
            for field in fields {
                let (value, n) = field.luminance_integral(dir, &self.direct);
                *total += value;
                evaluations += n;
            }
        }
        let mut direct = vec![0.0; nodes];
        let mut looked = vec![None; nodes];
        // Cities with a node in its faint band: (city, values, each node's bound, 0 where not faint).
        let mut faint: Vec<(usize, Vec<f64>, Vec<f64>)> = Vec::new();
        for (i, city) in self.lanes.iter().enumerate() {
            let Some(city) = city else { continue };
            if city.in_field.iter().all(|&f| f) {
                continue;
            }
            // Directly at every node where a table is not to be trusted at any node.
            let trusted = !city.tables.is_empty() && {
                CityTable::values_on_one_grid(&city.tables, dir, &mut looked);
                looked
                    .iter()
                    .zip(&city.in_field)
                    .all(|(v, &field)| field || v.is_some())
            };
            if !trusted {
                evaluations += self.direct(i, dir, &mut direct);
                add_unless_field(out, &city.in_field, &direct);
                continue;
            }
            let values: Vec<f64> = looked.iter().map(|v| v.unwrap_or(0.0)).collect();
            add_unless_field(out, &city.in_field, &values);
            let bounds: Vec<f64> = city
                .tables
                .iter()
                .zip(&values)
                .zip(&city.in_field)
                .map(|((t, &v), &field)| {
                    if !field && t.is_faint(v) {
                        t.faint_bound()
                    } else {
                        0.0
                    }
                })
                .collect();
            if bounds.iter().any(|&b| b > 0.0) {
                faint.push((i, values, bounds));
            }
        }
        // The faint cities with the largest bounds (relative to each node's sky) are evaluated
        // directly until the rest fit every node's share (see FastSky::luminance).
        let weight = |bounds: &[f64]| -> f64 {
            bounds
                .iter()
                .zip(out.iter())
                .map(|(b, t)| b / t.max(f64::MIN_POSITIVE))
                .fold(0.0, f64::max)
        };
        faint.sort_by(|a, b| weight(&b.2).total_cmp(&weight(&a.2)));
        let mut remaining = vec![0.0; nodes];
        for (_, _, bounds) in &faint {
            for (r, b) in remaining.iter_mut().zip(bounds) {
                *r += b;
            }
        }
        for (i, values, bounds) in &faint {
            let fits = remaining
                .iter()
                .zip(out.iter())
                .all(|(&r, &t)| r <= share * (t - r).max(0.0));
            if fits {
                break;
            }
            evaluations += self.direct(*i, dir, &mut direct);
            let in_field = self.lanes[*i].as_ref().map_or(&[][..], |c| &c.in_field);
            for (((t, d), v), &field) in out.iter_mut().zip(&direct).zip(values).zip(in_field) {
                if !field {
                    *t += d - v;
                }
            }
            for (r, b) in remaining.iter_mut().zip(bounds) {
                *r -= b;
            }
        }
        for t in out.iter_mut() {
            *t = t.max(0.0) * CD_M2_PER_CD_KM2;
        }
        evaluations
    }
}

/// Add a city's `values` at each node to `totals`, but where a field holds it at that node.
fn add_unless_field(totals: &mut [f64], in_field: &[bool], values: &[f64]) {
    for ((t, v), &field) in totals.iter_mut().zip(values).zip(in_field) {
        if !field {
            *t += v;
        }
    }
}
