//! The fast method's sky: every simulated city as a table or a member of a town field, looked up
//! per direction with the error bound the tables were built to.

use crate::fast::field::{TownField, height_fields, kernel_groups, town_fields};
use crate::fast::tables::*;
use crate::sky::{Direction, Sky};
use skyglow_model::methods::{FastParams, Method};
use skyglow_model::units::CD_M2_PER_CD_KM2;
use std::sync::atomic::AtomicU64;

/// The fields of `sky`'s many point cities that share a kernel, at `tolerance` with the direct
/// rule `direct`: one that cannot keep the tolerance gives its cities back to their own tables.
/// Also which cities are in a field, and the evaluations spent (the missed fields' included).
pub(crate) fn build_fields(
    sky: &Sky,
    tolerance: f64,
    direct: &Method,
) -> (Vec<TownField>, Vec<bool>, u64) {
    let (mut fields, mut missed): (Vec<TownField>, Vec<TownField>) =
        kernel_groups(&sky.cities, |i| sky.simulated[i])
            .into_iter()
            .flat_map(|members| town_fields(&sky.cities, members, tolerance, direct))
            .partition(|f| f.estimated_error <= tolerance);
    let mut in_field = vec![false; sky.cities.len()];
    let mark = |fields: &[TownField], in_field: &mut Vec<bool>| {
        (fields.iter().flat_map(|f| &f.members)).for_each(|&i| in_field[i] = true)
    };
    mark(&fields, &mut in_field);
    // The towns left, of one kind but for their ground's altitude (a real site's), over heights.
    let (over_heights, missed_over_heights): (Vec<TownField>, Vec<TownField>) = height_fields(
        &sky.cities,
        |i| sky.simulated[i] && !in_field[i],
        tolerance,
        direct,
    )
    .into_iter()
    .partition(|f| f.estimated_error <= tolerance);
    mark(&over_heights, &mut in_field);
    fields.extend(over_heights);
    missed.extend(missed_over_heights);
    let evaluations: u64 = fields
        .iter()
        .chain(&missed)
        .map(|f| f.build_evaluations)
        .sum();
    (fields, in_field, evaluations)
}

/// A scene prepared for the fast method: one table per simulated city.
pub struct FastSky {
    sky: Sky,
    direct: Method,
    tolerance: f64,
    tables: Vec<Option<CityTable>>,
    /// The indices of the cities with a table (a pixel visits these, not every city: 10,000 towns
    /// in a field were 10,000 empty checks a pixel, most of an open-sky lookup's time).
    tabulated: Vec<usize>,
    /// Point cities that share a kernel, many of a kind, as fields (their `tables` entries None).
    fields: Vec<TownField>,
    build_evaluations: u64,
}

impl FastSky {
    /// Tabulate every simulated city of `sky` for the tolerance of `params`, less what the sky's
    /// render plan used of it (the tables and the plan keep the one tolerance together when the
    /// plan was made at it, as every front end does).
    pub fn build(sky: &Sky, params: &FastParams) -> Self {
        Self::build_with(sky, params, true)
    }

    /// [`FastSky::build`] with a table for every simulated city and no fields, so that
    /// [`FastSky::luminance_per_city`] knows each city's share (a report's).
    pub(crate) fn build_per_city(sky: &Sky, params: &FastParams) -> Self {
        Self::build_with(sky, params, false)
    }

    fn build_with(sky: &Sky, params: &FastParams, with_fields: bool) -> Self {
        let tolerance = params.tolerance.min(sky.plan.method_tolerance());
        let settings = TableSettings::for_tolerance(tolerance);
        let direct = Method::Fast(FastParams { tolerance });
        let evaluations = AtomicU64::new(0);
        let (fields, in_field, field_evaluations) = if with_fields {
            build_fields(sky, tolerance, &direct)
        } else {
            (Vec::new(), vec![false; sky.cities.len()], 0)
        };
        let tables = sky
            .cities
            .iter()
            .zip(&sky.simulated)
            .zip(&in_field)
            .map(|((city, &on), &field)| {
                (on && !field).then(|| CityTable::build(city, &settings, &direct, &evaluations))
            })
            .collect::<Vec<_>>();
        FastSky {
            sky: sky.clone(),
            direct,
            tolerance,
            tabulated: (0..tables.len()).filter(|&i| tables[i].is_some()).collect(),
            tables,
            fields,
            build_evaluations: evaluations.into_inner() + field_evaluations,
        }
    }

    /// The direct rule the tables fall back to (the fast method at the tables' tolerance).
    pub fn direct_method(&self) -> &Method {
        &self.direct
    }

    /// The sky the tables were built for.
    pub fn sky(&self) -> &Sky {
        &self.sky
    }

    /// The tolerance the tables and fields were built for.
    pub fn tolerance(&self) -> f64 {
        self.tolerance
    }

    /// The share of the tolerance given to the faint band's bounds (see [`FastSky::luminance`]).
    pub fn faint_share(&self) -> f64 {
        FAINT_SHARE
    }

    /// The fields of many point cities.
    pub fn fields(&self) -> &[TownField] {
        &self.fields
    }

    /// Integrand evaluations spent building the tables.
    pub fn build_evaluations(&self) -> u64 {
        self.build_evaluations
    }

    /// The worst self-check error over the tables in use (relative, see
    /// [`CityTable::estimated_error`]); a bypassed table's city is evaluated directly.
    pub fn estimated_error(&self) -> f64 {
        self.tables
            .iter()
            .flatten()
            .map(|t| {
                if t.bypass {
                    DIRECT_RULE_SHARE * self.tolerance
                } else {
                    t.estimated_error.max(DIRECT_RULE_SHARE * self.tolerance)
                }
            })
            .chain(self.fields.iter().map(|f| f.estimated_error))
            .fold(0.0, f64::max)
    }

    /// The tables, one per city (None for culled cities).
    pub fn tables(&self) -> &[Option<CityTable>] {
        &self.tables
    }

    /// Luminance (cd/m²) in `dir` and the integrand evaluations it took (0 from the tables).
    pub fn luminance(&self, dir: Direction) -> (f64, u64) {
        self.luminance_into(dir, None)
    }

    /// [`FastSky::luminance`], with each city's luminance (cd/m²) written into `per_city` (one
    /// entry a city of the sky; 0 for a culled city and for the cities of a field, whose light is
    /// only in the sum: see [`FastSky::build_per_city`]). The cities in their faint band are
    /// known to their bound, which the sum's tolerance holds, not to their own.
    pub(crate) fn luminance_per_city(&self, dir: Direction, per_city: &mut [f64]) -> (f64, u64) {
        per_city.fill(0.0);
        self.luminance_into(dir, Some(per_city))
    }

    fn luminance_into(&self, dir: Direction, mut per_city: Option<&mut [f64]>) -> (f64, u64) {
        if !dir.is_above_horizon() {
            return (0.0, 0);
        }
        let mut record = |i: usize, value: f64| {
            if let Some(out) = per_city.as_deref_mut() {
                out[i] = value.max(0.0) * CD_M2_PER_CD_KM2;
            }
        };
        let mut total = 0.0;
        let mut evaluations = 0;
        for field in &self.fields {
            let (value, n) = field.luminance_integral(dir, &self.direct);
            total += value;
            evaluations += n;
        }
        let mut faint: Vec<(usize, f64)> = Vec::new();
        for &i in &self.tabulated {
            let (city, Some(table)) = (&self.sky.cities[i], &self.tables[i]) else {
                continue;
            };
            let value = match table.lookup(dir.zenith_rad, dir.azimuth_rad) {
                Some(v) if !table.is_faint(v) => v,
                Some(v) => {
                    faint.push((i, v));
                    v
                }
                None => {
                    let r = city.integral(dir, &self.direct);
                    evaluations += r.evaluations;
                    r.value
                }
            };
            total += value;
            record(i, value);
        }
        // A city in its faint band is known to its table's faint bound. Their bounds
        // together must fit FAINT_SHARE of this pixel's tolerance: the cities with the largest
        // bounds are evaluated directly until the rest fit (each city alone fitting is not enough:
        // a thousand faint towns could each use the whole tolerance).
        let bound_of = |i: usize| self.tables[i].as_ref().map_or(0.0, CityTable::faint_bound);
        faint.sort_by(|a, b| bound_of(b.0).total_cmp(&bound_of(a.0)));
        let mut remaining: f64 = faint.iter().map(|&(i, _)| bound_of(i)).sum();
        for (i, v) in faint {
            let budget = FAINT_SHARE * self.tolerance * (total - remaining).max(0.0);
            if remaining <= budget {
                break;
            }
            let r = self.sky.cities[i].integral(dir, &self.direct);
            evaluations += r.evaluations;
            total += r.value - v;
            record(i, r.value);
            remaining -= bound_of(i);
        }
        (total.max(0.0) * CD_M2_PER_CD_KM2, evaluations)
    }
}
