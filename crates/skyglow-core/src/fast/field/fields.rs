//! A scene's fields of a kind: a kernel group split by distance (the far towns' horizon band from
//! rows, the near ones' town by town), its nearest towns left out of a field that misses, and the
//! fields over heights.

use super::kinds::height_kind_key;
use super::lookup::{BandRule, TownField};
use super::tuning::{
    AGGREGATE_MIN_CITIES, BAND_ROWS_FROM_KM, BAND_ROWS_MIN_TOWNS, HEIGHT_AXIS_FROM_KM,
    HEIGHT_AXIS_MIN_KM, HEIGHT_AXIS_UP_TO_KM, NEAREST_LEFT_OUT_FROM_KM, NEAREST_LEFT_OUT_UP_TO_KM,
    Resolution,
};
use crate::sky::PreparedCity;
use skyglow_model::methods::Method;

/// The fields of one kernel group (`members`, scene indices into `cities`, all with one
/// [`kernel_key`](super::kernel_key)) at `tolerance` with the direct rule `method`: the towns from
/// [`BAND_ROWS_FROM_KM`] on as a [`BandRule::Rows`] field, the nearer ones as a
/// [`BandRule::PerTown`] field. Where the far field misses its tolerance the split moves out;
/// where fewer towns than the near ones, or fewer than [`BAND_ROWS_MIN_TOWNS`], are left beyond
/// it, the whole group is one per-town field. Where a per-town field misses its tolerance its
/// nearest towns are left to tables of their own ([`per_town_field`]).
pub fn town_fields(
    cities: &[PreparedCity],
    mut members: Vec<usize>,
    tolerance: f64,
    method: &Method,
) -> Vec<TownField> {
    let distance = |i: usize| cities[i].distance_km;
    members.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)));
    let mut split_km = BAND_ROWS_FROM_KM;
    let mut tried = None;
    loop {
        let near = members.partition_point(|&i| distance(i) < split_km);
        let far = members.len() - near;
        if far < BAND_ROWS_MIN_TOWNS || far < near {
            return vec![per_town_field(cities, members, tolerance, method)];
        }
        if tried == Some(near) {
            // The same towns as the split before, which missed (a field is built deterministically).
            split_km *= 2.0;
            continue;
        }
        tried = Some(near);
        let beyond = members[near..].to_vec();
        let rows = TownField::build_with_band(cities, beyond, tolerance, method, BandRule::Rows);
        if rows.estimated_error <= tolerance {
            let mut fields = vec![rows];
            if near > 0 {
                members.truncate(near);
                fields.push(per_town_field(cities, members, tolerance, method));
            }
            return fields;
        }
        split_km *= 2.0;
    }
}

/// The fields over heights ([`TownField::build_over_heights`]) of the point towns `include`
/// takes, grouped by [`height_kind_key`], at `tolerance` with the direct rule `method`: of each
/// group, the towns from [`HEIGHT_AXIS_FROM_KM`] on with the observer at least
/// [`HEIGHT_AXIS_MIN_KM`] (and two height steps) above their ground. Where a field misses its
/// tolerance it is built again from twice as far, up to [`HEIGHT_AXIS_UP_TO_KM`]; the last is
/// returned if none keeps it (then its towns get tables: the caller checks).
pub fn height_fields(
    cities: &[PreparedCity],
    include: impl Fn(usize) -> bool,
    tolerance: f64,
    method: &Method,
) -> Vec<TownField> {
    let lowest_km =
        HEIGHT_AXIS_MIN_KM.max(2.0 * Resolution::over_heights(tolerance).height_step_km);
    let mut groups: std::collections::BTreeMap<String, Vec<usize>> = Default::default();
    for (i, city) in cities.iter().enumerate() {
        if !include(i)
            || city.distance_km < HEIGHT_AXIS_FROM_KM
            || city.observer_height_km < lowest_km
        {
            continue;
        }
        if let Some(key) = height_kind_key(city) {
            groups.entry(key).or_default().push(i);
        }
    }
    let distance = |i: usize| cities[i].distance_km;
    let mut fields = Vec::new();
    for mut members in groups.into_values() {
        members.sort_by(|&a, &b| distance(a).total_cmp(&distance(b)));
        let mut split_km = HEIGHT_AXIS_FROM_KM;
        let mut missed: Option<(usize, TownField)> = None;
        loop {
            let first = members.partition_point(|&i| distance(i) < split_km);
            if members.len() - first < AGGREGATE_MIN_CITIES {
                break;
            }
            split_km *= 2.0;
            let field = match missed.take() {
                // The same towns as the split before: the same field (built deterministically).
                Some((tried, field)) if tried == first => field,
                _ => TownField::build_over_heights(
                    cities,
                    members[first..].to_vec(),
                    tolerance,
                    method,
                ),
            };
            if field.estimated_error <= tolerance || split_km > HEIGHT_AXIS_UP_TO_KM {
                fields.push(field);
                break;
            }
            missed = Some((first, field));
        }
    }
    fields
}

/// A [`BandRule::PerTown`] field of `members` (sorted by distance); where it misses its tolerance,
/// again without the towns nearer than [`NEAREST_LEFT_OUT_FROM_KM`], then twice that, up to
/// [`NEAREST_LEFT_OUT_UP_TO_KM`], until it keeps it (the towns left out are not members: they get
/// tables). The last field is returned if none keeps it (then every member gets a table).
fn per_town_field(
    cities: &[PreparedCity],
    members: Vec<usize>,
    tolerance: f64,
    method: &Method,
) -> TownField {
    let mut field = TownField::build(cities, members.clone(), tolerance, method);
    let mut cut_km = NEAREST_LEFT_OUT_FROM_KM;
    let mut left_out = 0;
    while field.estimated_error > tolerance && cut_km <= NEAREST_LEFT_OUT_UP_TO_KM {
        let first = members.partition_point(|&i| cities[i].distance_km < cut_km);
        if members.len() - first < AGGREGATE_MIN_CITIES {
            break;
        }
        if first > left_out {
            field = TownField::build(cities, members[first..].to_vec(), tolerance, method);
            left_out = first;
        }
        cut_km *= 2.0;
    }
    field
}
