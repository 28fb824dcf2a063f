//! The planner: how a render plan ([`crate::plan`]) is made, so that a render simulates only
//! what the scene calls for, each decision with its reason and an estimated error.
//!
//! The plan probes the sky at a set of directions (a grid over the views being rendered, plus each
//! city's own direction near the horizon, where its light peaks) with a cheap rule, once with
//! everything on and once with each simplification: the estimated error of a simplification is the
//! largest change it makes to the total luminance over the probes, relative to that total. The
//! plan may use at most [`PLAN_SHARE`] of the tolerance, shared out equally between double
//! scattering, Earth curvature, disks simulated as points, and cities culled; an effect left at
//! "auto" is dropped only when its estimate fits its share. The method is then held to what the
//! plan's decisions leave of the tolerance (see [`RenderPlan::method_tolerance`]), so that plan and
//! method together keep the one knob. Aerosols are off exactly when K = 0 (the aerosol terms are
//! then zero).

use crate::plan::{
    CityDecision, CityModel, EffectDecision, PLAN_SHARE, PlanEffects, RenderPlan, Views,
};
use crate::render::{Progress, no_progress};
use crate::scene::{EffectSetting, Scene};
use crate::sky::prepared::{Effects, PreparedCity};
use rayon::prelude::*;
use skyglow_model::Direction;
use skyglow_model::methods::{FastParams, Method};
use std::f64::consts::FRAC_PI_2;
use std::sync::Mutex;

impl Views {
    /// The directions of a camera image, sampled on a grid of at most 48 × 48 with the image's
    /// rim and each column's lowest pixel, with the largest zenith angle among all its pixel
    /// centres.
    pub fn of_camera(camera: &crate::render::camera::Camera, width: usize, height: usize) -> Self {
        // Each column's lowest pixel: where the horizon crosses the image (a perspective camera
        // pitched up by less than half its field of view), that edge is the view's nearest to the
        // horizon, not the rim.
        let lowest: Vec<Direction> = (0..width)
            .filter_map(|x| {
                (0..height)
                    .filter_map(|y| camera.direction(x, y, width, height))
                    .max_by(|a, b| a.zenith_rad.total_cmp(&b.zenith_rad))
            })
            .collect();
        if let crate::render::camera::Camera::AllSky
        | crate::render::camera::Camera::Panorama { .. } = camera
        {
            let max_zenith = lowest.iter().map(|d| d.zenith_rad).fold(0.0, f64::max);
            return Views::Hemisphere {
                max_zenith_rad: max_zenith.min(FRAC_PI_2),
            };
        }
        let step_x = width.div_ceil(48).max(1);
        let step_y = height.div_ceil(48).max(1);
        let mut directions = Vec::new();
        for y in (0..height).step_by(step_y) {
            for x in (0..width).step_by(step_x) {
                if let Some(d) = camera.direction(x, y, width, height) {
                    directions.push(d);
                }
            }
        }
        // The row and column nearest the horizon matter most: add every pixel of the image's rim.
        for x in 0..width {
            for y in [0, height.saturating_sub(1)] {
                if let Some(d) = camera.direction(x, y, width, height) {
                    directions.push(d);
                }
            }
        }
        directions.extend(lowest);
        Views::Directions(on_zenith_rows(directions))
    }

    /// The elevation of the views' lowest row, radians, where they are the whole sky down to it
    /// (the directions of a perspective camera have no one lowest row: their probes take every
    /// pixel of its rim and each column's lowest).
    fn lowest_elevation(&self) -> Option<f64> {
        match self {
            Views::Hemisphere { max_zenith_rad } => Some(FRAC_PI_2 - max_zenith_rad),
            Views::Directions(_) => None,
        }
    }

    /// The probe directions for a scene: a grid over the views, and each city's direction at the
    /// lowest elevations rendered (where a city's own light peaks).
    fn probes(&self, scene: &Scene) -> Vec<Direction> {
        match self {
            Views::Directions(d) => d.clone(),
            Views::Hemisphere { max_zenith_rad } => {
                let z_max = max_zenith_rad.to_degrees();
                let mut zeniths: Vec<f64> = [0.0, 40.0, 65.0, 78.0, 85.0, 88.0, 89.5]
                    .into_iter()
                    .filter(|&z| z < z_max)
                    .collect();
                zeniths.push(z_max);
                let mut probes = Vec::new();
                for &z in &zeniths {
                    for k in 0..12 {
                        probes.push(Direction::from_degrees(z, 15.0 + 30.0 * k as f64));
                    }
                }
                if scene.cities.len() <= 200 {
                    for city in &scene.cities {
                        let az = scene.bearing(city).azimuth_rad.to_degrees();
                        for z in [z_max, 0.5 * (z_max + 85.0), 75.0] {
                            probes.push(Direction::from_degrees(z.min(z_max), az));
                        }
                    }
                }
                probes
            }
        }
    }
}

/// How many zenith angles a camera view's probes are moved onto (see [`on_zenith_rows`]).
const CAMERA_PROBE_ROWS: usize = 24;

/// The elevation scale of [`on_zenith_rows`]' warp: rows are even in asinh(e / this), about
/// logarithmic below it, so that they crowd towards the horizon, where the sky changes fastest.
const CAMERA_PROBE_ROW_SCALE_RAD: f64 = 0.017_453_292_5; // 1°

/// `directions` (above the horizon) with each zenith angle moved to the nearest of
/// [`CAMERA_PROBE_ROWS`] rows between their smallest and largest zenith angles, both kept exactly
/// (the largest is the view's lowest pixel), each azimuth kept. A perspective camera's pixels
/// have nearly all distinct zenith angles, and the plan's disks are probed from one element kernel
/// per zenith angle ([`crate::fast::kernel::disk_probe_values`]): on rows, the probes of `hard`'s
/// 192x128 perspective view share 24 kernels a disk instead of a disk integral each. The probes
/// still sample the view (moved by at most half a row), and its horizon edge exactly.
fn on_zenith_rows(directions: Vec<Direction>) -> Vec<Direction> {
    let warp = |zenith: f64| ((FRAC_PI_2 - zenith).max(0.0) / CAMERA_PROBE_ROW_SCALE_RAD).asinh();
    let unwarp = |w: f64| FRAC_PI_2 - CAMERA_PROBE_ROW_SCALE_RAD * w.sinh();
    let (least_zenith, greatest_zenith) = (directions.iter())
        .fold((f64::INFINITY, 0.0f64), |(lo, hi), d| {
            (lo.min(d.zenith_rad), hi.max(d.zenith_rad))
        });
    let (w_low, w_high) = (warp(greatest_zenith), warp(least_zenith));
    let last = (CAMERA_PROBE_ROWS - 1) as f64;
    if directions.is_empty() || w_high <= w_low {
        return directions;
    }
    (directions.into_iter())
        .map(|d| {
            let row = ((warp(d.zenith_rad) - w_low) / (w_high - w_low) * last).round();
            let zenith_rad = if row <= 0.0 {
                greatest_zenith
            } else if row >= last {
                least_zenith
            } else {
                unwarp(w_low + row / last * (w_high - w_low))
            };
            Direction { zenith_rad, ..d }
        })
        .collect()
}

/// The cheap rule the plan probes with: the fast method's direct rule at the tolerance, at most 1 %
/// (its own error, 1.6e-4 at 1 %, is far below the shares it decides).
fn probe_method(tolerance: f64) -> Method {
    Method::Fast(FastParams {
        tolerance: tolerance.min(0.01),
    })
}

/// How a plan probes its cities: in [`parts`] of at most `part_city_probes` city probes each, and
/// how far it has come, for a [`Progress`] callback: cities probed of the cities it will probe, a
/// city counted once for each pass over the cities (everything on, each effect's variant, its
/// sample of the probes first where it has one, the disks as points). A pass that is not needed
/// after all counts as done at once. The total is reported once, at the end of the plan
/// ([`Probing::finish`]); before it, the count only grows.
struct Probing<'a> {
    progress: Progress<'a>,
    done: usize,
    total: usize,
    part_city_probes: usize,
}

impl Probing<'_> {
    /// `cities` more probed.
    fn advance(&mut self, cities: usize) {
        self.done = (self.done + cities).min(self.total);
        if self.done < self.total {
            (self.progress)(self.done, self.total);
        }
    }

    fn finish(self) {
        (self.progress)(self.total, self.total);
    }
}

/// The city probes a part of the cities that the plan probes at once holds at most (outside the
/// groups of towns that share a kernel): about a second of the direct rule on one core, so that a
/// plan of many cities says how far it is every few seconds.
const PART_CITY_PROBES: usize = 16_384;

/// The cities (indices into `cities`) in the parts the plan probes one at a time and in parallel:
/// each group of towns that share a probe kernel ([`crate::fast::field::kernel_groups`]) on its
/// own, and the other cities in runs of at most `city_probes` city probes at `probes` probes. A
/// city's values do not depend on the others of its part: a group's kernel is made from its own
/// towns, and cities that share no kernel among all of them share none among some.
fn parts(cities: &[PreparedCity], probes: usize, city_probes: usize) -> Vec<Vec<usize>> {
    let mut parts = crate::fast::field::kernel_groups(cities, |_| true);
    let mut grouped = vec![false; cities.len()];
    parts.iter().flatten().for_each(|&i| grouped[i] = true);
    let others: Vec<usize> = (0..cities.len()).filter(|&i| !grouped[i]).collect();
    let run = (city_probes / probes.max(1)).max(1);
    parts.extend(others.chunks(run).map(<[usize]>::to_vec));
    parts
}

/// `probe` of each of the [`parts`] of `cities`, in parallel, with the part (indices into
/// `cities`), in the parts' order; `probing` advanced as each part is done. One part of every
/// city is `cities` itself.
fn in_parts<T: Send>(
    cities: &[PreparedCity],
    probes: usize,
    probing: &Mutex<Probing>,
    probe: impl Fn(&[PreparedCity]) -> T + Sync,
) -> Vec<(Vec<usize>, T)> {
    let city_probes = probing
        .lock()
        .map_or(PART_CITY_PROBES, |p| p.part_city_probes);
    let parts = parts(cities, probes, city_probes);
    (parts.into_par_iter())
        .map(|part| {
            let value = if part.len() == cities.len() {
                probe(cities)
            } else {
                probe(&part.iter().map(|&i| cities[i].clone()).collect::<Vec<_>>())
            };
            if let Ok(mut probing) = probing.lock() {
                probing.advance(part.len());
            }
            (part, value)
        })
        .collect()
}

/// Each city's line (or disk) integral at each probe, in cd km⁻²: `[probe][city]` (many point
/// towns of a kind from one shared kernel: [`crate::fast::field::probe_values`]), and the sum over
/// the cities at each probe as [`probe_sums`] sums them.
fn probe_values_and_sums(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
    probing: &Mutex<Probing>,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let parts = in_parts(cities, probes.len(), probing, |part| {
        crate::fast::field::probe_values_and_sums(part, probes, method)
    });
    let mut sums = vec![0.0; probes.len()];
    let parts = (parts.into_iter())
        .map(|(part, (values, part_sums))| {
            sums.iter_mut().zip(part_sums).for_each(|(s, v)| *s += v);
            (part, values)
        })
        .collect();
    (merged(cities.len(), probes.len(), parts), sums)
}

/// The values of [`probe_values_and_sums`] alone.
fn probe(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
    probing: &Mutex<Probing>,
) -> Vec<Vec<f64>> {
    let parts = in_parts(cities, probes.len(), probing, |part| {
        crate::fast::field::probe_values(part, probes, method)
    });
    merged(cities.len(), probes.len(), parts)
}

/// The `[probe][city]` values of `n` cities at `probes` probes from each part's `[probe][city of
/// the part]` (one part of every city is already them).
fn merged(n: usize, probes: usize, mut parts: Vec<(Vec<usize>, Vec<Vec<f64>>)>) -> Vec<Vec<f64>> {
    if parts.len() == 1 && parts[0].0.len() == n {
        return parts.pop().map(|(_, values)| values).unwrap_or_default();
    }
    let mut values = vec![vec![0.0; n]; probes];
    for (part, part_values) in parts {
        for (row, part_row) in values.iter_mut().zip(part_values) {
            part.iter().zip(part_row).for_each(|(&i, v)| row[i] = v);
        }
    }
    values
}

/// The sum over the cities at each probe of [`probe`], without a value per city and probe: a
/// part's sums by [`crate::fast::field::probe_sums`] (a large group's towns by convolution).
fn probe_sums(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
    probing: &Mutex<Probing>,
) -> Vec<f64> {
    let mut sums = vec![0.0; probes.len()];
    let parts = in_parts(cities, probes.len(), probing, |part| {
        crate::fast::field::probe_sums(part, probes, method)
    });
    for (_, part_sums) in parts {
        sums.iter_mut().zip(part_sums).for_each(|(s, v)| *s += v);
    }
    sums
}

/// The largest, over the probes, of |variant − full| / full, of sums over every city.
fn relative_change_of_sums(full: &[f64], variant: &[f64]) -> f64 {
    full.iter()
        .zip(variant)
        .filter(|(f, _)| **f > 0.0)
        .map(|(f, v)| (v - f).abs() / f)
        .fold(0.0, f64::max)
}

/// The largest, over the probes, of |Σ over `cities` of (variant − full)| / total.
fn relative_change(full: &[Vec<f64>], variant: &[Vec<f64>], cities: &[usize]) -> f64 {
    full.iter()
        .zip(variant)
        .map(|(f, v)| {
            let total: f64 = f.iter().sum();
            if total <= 0.0 {
                return 0.0;
            }
            let change: f64 = cities.iter().map(|&i| v[i] - f[i]).sum();
            change.abs() / total
        })
        .fold(0.0, f64::max)
}

/// [`relative_change`] of a growing set of cities, kept per probe so that trying one more city
/// costs one pass over the probes (the plan's greedy loops were quadratic in the cities).
struct JointChange<'a> {
    full: &'a [Vec<f64>],
    /// The variant's values; None: every city's is zero (culled).
    variant: Option<&'a [Vec<f64>]>,
    totals: Vec<f64>,
    /// Σ (variant − full) over the set, per probe.
    sums: Vec<f64>,
    count: usize,
}

impl<'a> JointChange<'a> {
    fn new(full: &'a [Vec<f64>], variant: Option<&'a [Vec<f64>]>) -> Self {
        JointChange {
            full,
            variant,
            totals: full.iter().map(|f| f.iter().sum()).collect(),
            sums: vec![0.0; full.len()],
            count: 0,
        }
    }

    /// City `i`'s change at probe `p`.
    fn change(&self, p: usize, i: usize) -> f64 {
        self.variant.map_or(0.0, |v| v[p][i]) - self.full[p][i]
    }

    /// The set's relative change with city `i` added.
    fn with(&self, i: usize) -> f64 {
        (0..self.full.len())
            .filter(|&p| self.totals[p] > 0.0)
            .map(|p| (self.sums[p] + self.change(p, i)).abs() / self.totals[p])
            .fold(0.0, f64::max)
    }

    fn add(&mut self, i: usize) {
        for p in 0..self.full.len() {
            self.sums[p] += self.change(p, i);
        }
        self.count += 1;
    }
}

/// How many of the cities culled in `order` (city, own share, joint share on the probes) of the
/// scene's `n` stay culled, and their joint share along `row`: the first ones whose joint share
/// there fits `share` (where culled towns crowd in azimuth, as a far cluster's do, their peaks
/// add up between the probes; the towns culled last, the brightest, are kept).
fn culled_along_row(
    row: &crate::fast::field::LowestRow,
    order: &[(usize, f64, f64)],
    n: usize,
    share: f64,
) -> (usize, f64) {
    let joint_of_first = |count: usize| {
        let mut culled = vec![false; n];
        order[..count]
            .iter()
            .for_each(|&(i, _, _)| culled[i] = true);
        row.share_of(|i| culled[i])
    };
    let all = joint_of_first(order.len());
    if all <= share {
        return (order.len(), all);
    }
    // The joint share grows with the count: the largest count that fits, by bisection.
    let (mut fits, mut misses, mut joint) = (0, order.len(), 0.0);
    while misses - fits > 1 {
        let mid = (fits + misses) / 2;
        match joint_of_first(mid) {
            j if j <= share => (fits, joint) = (mid, j),
            _ => misses = mid,
        }
    }
    (fits, joint)
}

fn forced(setting: EffectSetting, estimated_error: f64) -> Option<EffectDecision> {
    match setting {
        EffectSetting::On => Some(EffectDecision {
            enabled: true,
            forced: true,
            reason: "forced on by the scene".into(),
            estimated_error: 0.0,
        }),
        EffectSetting::Off => Some(EffectDecision {
            enabled: false,
            forced: true,
            reason: format!(
                "forced off by the scene (leaving it out changes the sky by up to {:.2} %)",
                100.0 * estimated_error
            ),
            estimated_error,
        }),
        EffectSetting::Auto => None,
    }
}

/// An effect's estimated change of the sky: the largest over the probes, or, where a sample of
/// them already shows that the effect is needed, the largest over the sample (a lower bound).
#[derive(Debug, Clone, Copy)]
struct Change {
    relative: f64,
    /// Whether `relative` is over a sample of the probes only.
    sampled: bool,
}

/// The probes an effect is first tried at: every this-many-th of a plan's probes beyond this
/// count (a real site's hemisphere has 3 per city besides its 96 grid probes).
const EFFECT_SAMPLE_PROBES: usize = 96;

fn decide(setting: EffectSetting, change: Change, share: f64, what: &str) -> EffectDecision {
    let estimated_error = change.relative;
    if let Some(d) = forced(setting, estimated_error) {
        return d;
    }
    if estimated_error <= share {
        EffectDecision {
            enabled: false,
            forced: false,
            reason: format!(
                "auto: off, {what} changes the sky by at most {:.3} % here, within its share {:.3} % of the tolerance",
                100.0 * estimated_error,
                100.0 * share
            ),
            estimated_error,
        }
    } else {
        let by = if change.sampled {
            format!("{:.2} % or more", 100.0 * estimated_error)
        } else {
            format!("up to {:.2} %", 100.0 * estimated_error)
        };
        EffectDecision {
            enabled: true,
            forced: false,
            reason: format!("auto: on, {what} changes the sky by {by} here"),
            estimated_error: 0.0,
        }
    }
}

impl RenderPlan {
    /// The plan for `scene` over the whole sky, at the scene's tolerance.
    pub fn for_scene(scene: &Scene) -> Self {
        RenderPlan::new(scene, &Views::hemisphere())
    }

    /// The plan for `scene` over `views`, at the scene's tolerance.
    pub fn new(scene: &Scene, views: &Views) -> Self {
        RenderPlan::probed(scene, views, &no_progress)
    }

    /// [`RenderPlan::new`], `progress` called with (cities probed, cities to probe) as the plan
    /// probes, a city counted once a pass over the cities (see [`Probing`]): from 0, the count
    /// only grows, and reaches the total once, when the plan is made.
    fn probed(scene: &Scene, views: &Views, progress: Progress) -> Self {
        let tolerance = scene.render.tolerance;
        let share = 0.25 * PLAN_SHARE * tolerance;
        let fx = scene.effects;
        let n = scene.cities.len();
        let aerosol_scattering = forced(fx.aerosol_scattering, 0.0).unwrap_or_else(|| {
            if scene.atmosphere.k > 0.0 {
                EffectDecision {
                    enabled: true,
                    forced: false,
                    reason: format!("auto: on, K = {} > 0", scene.atmosphere.k),
                    estimated_error: 0.0,
                }
            } else {
                EffectDecision {
                    enabled: false,
                    forced: false,
                    reason: "auto: off, K = 0: the aerosol terms are exactly zero".into(),
                    estimated_error: 0.0,
                }
            }
        });
        if n == 0 {
            progress(0, 0);
            let none = |what: &str| EffectDecision {
                enabled: false,
                forced: false,
                reason: format!("no cities: {what} has nothing to act on"),
                estimated_error: 0.0,
            };
            return RenderPlan {
                tolerance,
                effects: PlanEffects {
                    aerosol_scattering,
                    double_scattering: none("double scattering"),
                    earth_curvature: none("curvature"),
                    extended_cities: none("disk integration"),
                },
                cities: Vec::new(),
                cities_error: 0.0,
            };
        }
        // Probe: everything on (with the aerosol decision), then one simplification at a time.
        let probes = views.probes(scene);
        let method = probe_method(tolerance);
        let effects = |ds: bool, curved: bool| Effects {
            aerosol_scattering: aerosol_scattering.enabled,
            double_scattering: ds,
            earth_curvature: curved,
        };
        let variant = |ds: bool, curved: bool, disks: bool| -> Vec<PreparedCity> {
            (scene.cities.par_iter())
                .map(|c| {
                    PreparedCity::new(scene, c, effects(ds, curved), disks && c.radius_km > 0.0)
                })
                .collect()
        };
        // An effect left to the plan is tried at a sample of the probes first (see `change`).
        let stride = probes.len().div_ceil(EFFECT_SAMPLE_PROBES);
        let passes = |setting: EffectSetting| match setting {
            EffectSetting::On => 0,
            EffectSetting::Auto if stride > 1 => 2,
            _ => 1,
        };
        let disk_count = (scene.cities.iter()).filter(|c| c.radius_km > 0.0).count();
        let total = n * (1 + passes(fx.double_scattering) + passes(fx.earth_curvature))
            + if fx.extended_cities == EffectSetting::On {
                0
            } else {
                disk_count
            };
        // The total from the start (a bar shows it while the first part is probed).
        progress(0, total);
        let probing = Mutex::new(Probing {
            progress,
            done: 0,
            total,
            part_city_probes: PART_CITY_PROBES,
        });
        let skip = |cities: usize| {
            if let Ok(mut probing) = probing.lock() {
                probing.advance(cities);
            }
        };
        let full_cities = variant(true, true, true);
        // Summed as the variants are (a group's towns by convolution), so that the change of a
        // variant is not that of the summation.
        let (full, full_sums) = probe_values_and_sums(&full_cities, &probes, &method, &probing);
        // A simplification the scene forces on is not probed (its estimate would go unused).
        let change = |setting: EffectSetting, ds: bool, curved: bool| {
            if setting == EffectSetting::On {
                return Change {
                    relative: 0.0,
                    sampled: false,
                };
            }
            let cities = variant(ds, curved, true);
            // An effect left to the plan is tried at a sample of the probes first: the largest
            // change there is at most the largest over them all, so where it exceeds the share
            // the effect is on whatever the other probes say (each variant integrates every city
            // again: with 3 probes a city, most of a real site's plan).
            if setting == EffectSetting::Auto && stride > 1 {
                let sample: Vec<usize> = (0..probes.len()).step_by(stride).collect();
                let directions: Vec<Direction> = sample.iter().map(|&p| probes[p]).collect();
                let full_at: Vec<f64> = sample.iter().map(|&p| full_sums[p]).collect();
                let sums = probe_sums(&cities, &directions, &method, &probing);
                let relative = relative_change_of_sums(&full_at, &sums);
                if relative > share {
                    skip(n);
                    return Change {
                        relative,
                        sampled: true,
                    };
                }
            }
            Change {
                relative: relative_change_of_sums(
                    &full_sums,
                    &probe_sums(&cities, &probes, &method, &probing),
                ),
                sampled: false,
            }
        };
        let ds_change = change(fx.double_scattering, false, true);
        let double_scattering = decide(fx.double_scattering, ds_change, share, "double scattering");
        let flat_change = change(fx.earth_curvature, true, false);
        let earth_curvature = decide(
            fx.earth_curvature,
            flat_change,
            share,
            "the curvature of the Earth",
        );

        // Disks as points, city by city, while the summed change fits the share.
        let disks: Vec<usize> = (0..n)
            .filter(|&i| scene.cities[i].radius_km > 0.0)
            .collect();
        let disks_as_points;
        let points = if disks.is_empty() || fx.extended_cities == EffectSetting::On {
            &full
        } else {
            // Only the disks change: their points' integrals replace theirs in the full probe.
            let as_points: Vec<PreparedCity> = (disks.iter())
                .map(|&i| PreparedCity::new(scene, &scene.cities[i], effects(true, true), false))
                .collect();
            let mut spliced = full.clone();
            let values = probe(&as_points, &probes, &method, &probing);
            for (row, values) in spliced.iter_mut().zip(values) {
                for (&i, value) in disks.iter().zip(values) {
                    row[i] = value;
                }
            }
            disks_as_points = spliced;
            &disks_as_points
        };
        let mut models: Vec<CityModel> = (0..n)
            .map(|i| {
                if scene.cities[i].radius_km > 0.0 && fx.extended_cities != EffectSetting::Off {
                    CityModel::Disk
                } else {
                    CityModel::Point
                }
            })
            .collect();
        let mut errors = vec![0.0; n];
        let mut reasons: Vec<String> = (0..n)
            .map(|i| {
                if scene.cities[i].radius_km == 0.0 {
                    "a point city (radius 0)".to_string()
                } else if fx.extended_cities == EffectSetting::Off {
                    "extended cities forced off: a point at its centre".to_string()
                } else if fx.extended_cities == EffectSetting::On {
                    "extended cities forced on: integrated as a disk".to_string()
                } else {
                    String::new()
                }
            })
            .collect();
        let mut as_points: Vec<usize> = Vec::new();
        let mut point_budget_used = 0.0;
        if fx.extended_cities == EffectSetting::Auto {
            let mut joint_change = JointChange::new(&full, Some(points));
            // Each disk's own change: the empty set's change with it (the totals summed once).
            let mut candidates: Vec<(f64, usize)> =
                disks.iter().map(|&i| (joint_change.with(i), i)).collect();
            candidates.sort_by(|a, b| a.0.total_cmp(&b.0));
            for (own, i) in candidates {
                let joint = joint_change.with(i);
                if joint <= share {
                    joint_change.add(i);
                    as_points.push(i);
                    point_budget_used = joint;
                    models[i] = CityModel::Point;
                    errors[i] = own;
                    reasons[i] = format!(
                        "auto: a point, the disk changes the sky by at most {:.3} % (radius {} km at {:.1} km)",
                        100.0 * own,
                        scene.cities[i].radius_km,
                        scene.bearing(&scene.cities[i]).distance_km
                    );
                } else {
                    reasons[i] = format!(
                        "auto: a disk, as a point it would change the sky by up to {:.2} %",
                        100.0 * own
                    );
                }
            }
        }
        let extended_cities =
            match forced(fx.extended_cities, relative_change(&full, points, &disks)) {
                Some(decision) => decision,
                None => EffectDecision {
                    enabled: models.contains(&CityModel::Disk),
                    forced: false,
                    reason: if disks.is_empty() {
                        "auto: no city has a radius".into()
                    } else {
                        format!(
                            "auto: {} of {} extended cities integrated as disks",
                            disks.len() - as_points.len(),
                            disks.len()
                        )
                    },
                    estimated_error: point_budget_used,
                },
            };

        // Cull the faintest cities while their summed share of the total fits the share, on the
        // probes and along the view's lowest row.
        let lowest_row = views
            .lowest_elevation()
            .map(|elevation| crate::fast::field::LowestRow::new(&full_cities, elevation, &method));
        let row_shares = match &lowest_row {
            Some(row) => row.own_shares(n),
            None => vec![0.0; n],
        };
        let mut culled = JointChange::new(&full, None);
        let mut by_share: Vec<(f64, usize)> = (0..n)
            .map(|i| (culled.with(i).max(row_shares[i]), i))
            .collect();
        by_share.sort_by(|a, b| a.0.total_cmp(&b.0));
        // The cities culled in order: (city, own share, the probes' joint share with it).
        let mut order: Vec<(usize, f64, f64)> = Vec::new();
        for (own, i) in by_share {
            let joint = culled.with(i);
            if joint.max(own) <= share && culled.count + 1 < n {
                culled.add(i);
                order.push((i, own, joint));
            } else {
                break;
            }
        }
        let (count, row_joint) = match &lowest_row {
            Some(row) => culled_along_row(row, &order, n, share),
            None => (order.len(), 0.0),
        };
        for &(i, own, _) in &order[..count] {
            models[i] = CityModel::Culled;
            errors[i] = own;
            reasons[i] = format!(
                "culled: at most {:.4} % of the sky's light anywhere probed",
                100.0 * own
            );
        }
        let culled_joint = match count {
            0 => 0.0,
            _ => order[count - 1].2.max(row_joint),
        };
        for reason in reasons.iter_mut().filter(|r| r.is_empty()) {
            *reason = "integrated as a disk".into();
        }
        if let Ok(probing) = probing.into_inner() {
            probing.finish();
        }
        let cities = scene
            .cities
            .iter()
            .enumerate()
            .map(|(i, c)| CityDecision {
                name: c.name.clone(),
                model: models[i],
                reason: reasons[i].clone(),
                estimated_error: errors[i],
            })
            .collect();
        RenderPlan {
            tolerance,
            effects: PlanEffects {
                aerosol_scattering,
                double_scattering,
                earth_curvature,
                extended_cities,
            },
            cities,
            cities_error: point_budget_used + culled_joint,
        }
    }

    /// The plan a render with `method` runs under: the reference, the ground truth, simulates every
    /// effect and city the scene does not force off ([`RenderPlan::fixed`]); every other method
    /// runs under the plan for `views` at the scene's tolerance.
    pub fn for_method(scene: &Scene, views: &Views, method: &Method) -> Self {
        RenderPlan::for_method_with_progress(scene, views, method, &no_progress)
    }

    /// [`RenderPlan::for_method`], `progress` called with (cities probed, cities to probe) as the
    /// plan probes them (a city counts once for each pass of the plan over the cities): from 0,
    /// the count only grows, and reaches the total once, when the plan is made. The reference's
    /// plan probes nothing and never calls it.
    pub fn for_method_with_progress(
        scene: &Scene,
        views: &Views,
        method: &Method,
        progress: Progress,
    ) -> Self {
        match method {
            Method::Reference(_) => RenderPlan::fixed(scene),
            _ => RenderPlan::probed(scene, views, progress),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::render::camera::Camera;
    use crate::scene::City;
    use std::f64::consts::PI;

    /// A perspective view's probes lie on at most [`CAMERA_PROBE_ROWS`] zenith angles, the view's
    /// lowest pixel exactly among them; moved onto rows, every direction keeps its azimuth and moves
    /// in zenith by at most half a row.
    #[test]
    fn a_perspective_views_probes_lie_on_shared_zenith_rows() {
        let camera = Camera::Perspective {
            yaw_deg: 30.0,
            pitch_deg: 20.0,
            fov_deg: 60.0,
        };
        let (width, height) = (192, 128);
        let Views::Directions(probes) = Views::of_camera(&camera, width, height) else {
            panic!("a perspective view is its directions");
        };
        let pixels: Vec<Direction> = (0..height)
            .flat_map(|y| (0..width).map(move |x| (x, y)))
            .filter_map(|(x, y)| camera.direction(x, y, width, height))
            .collect();
        let lowest_pixel = pixels.iter().map(|d| d.zenith_rad).fold(0.0, f64::max);
        let mut zeniths: Vec<f64> = probes.iter().map(|d| d.zenith_rad).collect();
        zeniths.sort_by(f64::total_cmp);
        zeniths.dedup();
        assert!(
            (2..=CAMERA_PROBE_ROWS).contains(&zeniths.len()),
            "{} zenith angles",
            zeniths.len()
        );
        assert_eq!(zeniths.last(), Some(&lowest_pixel));

        let on_rows = on_zenith_rows(pixels.clone());
        let highest_pixel = pixels.iter().map(|d| d.zenith_rad).fold(PI, f64::min);
        let warp = |z: f64| ((FRAC_PI_2 - z) / CAMERA_PROBE_ROW_SCALE_RAD).asinh();
        let row = (warp(highest_pixel) - warp(lowest_pixel)) / (CAMERA_PROBE_ROWS - 1) as f64;
        for (pixel, probe) in pixels.iter().zip(&on_rows) {
            assert_eq!(pixel.azimuth_rad, probe.azimuth_rad);
            let moved = (warp(probe.zenith_rad) - warp(pixel.zenith_rad)).abs();
            assert!(moved <= 0.5 * row + 1e-9, "moved {moved} > half of {row}");
            assert!((highest_pixel..=lowest_pixel).contains(&probe.zenith_rad));
        }
    }

    /// Towns of one kind (a group that shares a probe kernel) and `own` cities each at its own
    /// altitude (no two of a kind).
    fn mixed_scene(own: usize) -> Scene {
        let mut scene = Scene::towns(30);
        scene.cities.extend((0..own).map(|i| {
            let (sin, cos) = (0.7 * i as f64).sin_cos();
            let distance = 20.0 + 3.0 * i as f64;
            City::point(
                &format!("own {i}"),
                distance * sin,
                distance * cos,
                20_000.0,
            )
            .with_altitude(0.01 * (i + 1) as f64)
        }));
        scene
    }

    /// Probed in parts (each group of towns, and runs of the other cities), every city's value at
    /// every probe is the one probed with all the cities at once, and each probe's sum is theirs
    /// up to the order of the additions; the progress counts each city once.
    #[test]
    fn probing_in_parts_gives_the_values_of_probing_all_at_once() {
        let scene = mixed_scene(40);
        let full = Effects {
            aerosol_scattering: true,
            double_scattering: true,
            earth_curvature: true,
        };
        let cities: Vec<PreparedCity> = (scene.cities.iter())
            .map(|c| PreparedCity::new(&scene, c, full, c.radius_km > 0.0))
            .collect();
        let probes: Vec<Direction> = (0..48)
            .map(|k| Direction::from_degrees(89.0 * (k % 30) as f64 / 29.0, 7.0 * k as f64))
            .collect();
        let part_city_probes = 10 * probes.len();
        let part_count = parts(&cities, probes.len(), part_city_probes).len();
        assert_eq!(part_count, 5);
        let method = probe_method(0.01);
        let calls = Mutex::new(Vec::new());
        let record =
            |done: usize, total: usize| calls.lock().expect("not poisoned").push((done, total));
        let probing = Mutex::new(Probing {
            progress: &record,
            done: 0,
            total: 2 * cities.len(),
            part_city_probes,
        });
        let (values, sums) = probe_values_and_sums(&cities, &probes, &method, &probing);
        let (all_values, all_sums) =
            crate::fast::field::probe_values_and_sums(&cities, &probes, &method);
        assert_eq!(values, all_values);
        for (sum, all) in sums.iter().zip(&all_sums) {
            assert!(
                (sum - all).abs() <= 1e-12 * all.abs(),
                "{sum} against {all}"
            );
        }
        let calls = calls.into_inner().expect("not poisoned");
        assert_eq!(calls.len(), part_count);
        assert_eq!(calls.last(), Some(&(cities.len(), 2 * cities.len())));
    }

    /// The plan's progress only grows, and reaches its total exactly once, at its last call; the
    /// total counts every city once for each pass over them.
    #[test]
    fn the_plans_progress_grows_and_reaches_its_total_once_at_the_end() {
        let mut scene = mixed_scene(10);
        (scene.cities).push(City::point("disk", 30.0, -20.0, 200_000.0).with_radius(4.0));
        let views = Views::Directions(
            (0..120)
                .map(|k| Direction::from_degrees(88.0 * (k % 4) as f64 / 3.0, 11.0 * k as f64))
                .collect(),
        );
        let calls = Mutex::new(Vec::new());
        let record =
            |done: usize, total: usize| calls.lock().expect("not poisoned").push((done, total));
        let fast = probe_method(0.01);
        RenderPlan::for_method_with_progress(&scene, &views, &fast, &record);
        let calls = calls.into_inner().expect("not poisoned");
        let total = calls[0].1;
        assert_eq!(calls[0].0, 0);
        // Everything on; each effect sampled, then (unless the sample decides) every probe; the
        // one disk as a point.
        assert_eq!(total, 5 * scene.cities.len() + 1);
        assert!(calls.len() > 5, "{calls:?}");
        assert!(calls.iter().all(|&(_, t)| t == total));
        assert!(calls.windows(2).all(|w| w[0].0 <= w[1].0), "{calls:?}");
        assert_eq!(calls.iter().filter(|c| c.0 == total).count(), 1);
        assert_eq!(calls.last(), Some(&(total, total)));
    }
}
