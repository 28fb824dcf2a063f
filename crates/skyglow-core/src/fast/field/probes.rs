//! The plan's probes: every city's integral at the plan's probe directions, the groups of towns
//! from one coarse kernel each (looked up, or convolved for their sums), and the light of the
//! grouped towns along a view's lowest row.

use super::convolve::{azimuth_samples, convolve_rings, periodic, ring_sources};
use super::kernel::Kernel;
use super::kinds::{kernel_groups, unit_city, unit_emission};
use super::tuning::{FIELD_FLOOR_CD_KM2, PROBE_CONVOLUTION_MIN_TOWNS, PROBE_RESOLUTION};
use crate::fast::kernel::probes_by_angle;
use crate::sky::{Direction, PreparedCity};
use rayon::prelude::*;
use skyglow_model::methods::Method;
use std::f64::consts::FRAC_PI_2;
use std::sync::atomic::AtomicU64;

/// Each city's line (or disk) integral at each probe, cd km⁻² (`[probe][city]`): for groups of at
/// least [`AGGREGATE_MIN_CITIES`](super::AGGREGATE_MIN_CITIES) point cities that share a kernel,
/// from one coarse kernel per group (so that the plan's cost does not grow with the towns'
/// integrals), the others directly.
pub fn probe_values(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
) -> Vec<Vec<f64>> {
    let groups = kernel_groups(cities, |_| true);
    map_probes(cities, &groups, probes, method, |values| values)
}

/// The sum over the cities of [`probe_values`] at each probe, cd km⁻², without a value per city
/// and probe: where a group has [`PROBE_CONVOLUTION_MIN_TOWNS`] or more, the groups' towns (see
/// [`probe_values`]) summed as a field's rows are, by one
/// convolution per ring and probe elevation on that elevation's azimuth grid (their lookups,
/// 96 probes × 1,000,000 towns a variant, were most of a million-town plan), the other cities
/// directly.
pub fn probe_sums(cities: &[PreparedCity], probes: &[Direction], method: &Method) -> Vec<f64> {
    let groups = kernel_groups(cities, |_| true);
    if sums_are_lookups(&groups) {
        map_probes(cities, &groups, probes, method, |values| {
            values.iter().sum()
        })
    } else {
        convolved_probe_sums(cities, &groups, probes, method)
    }
}

/// Whether [`probe_sums`] looks each town of `groups` up (no group has
/// [`PROBE_CONVOLUTION_MIN_TOWNS`]) rather than convolving them.
fn sums_are_lookups(groups: &[Vec<usize>]) -> bool {
    groups.iter().all(|g| g.len() < PROBE_CONVOLUTION_MIN_TOWNS)
}

/// [`probe_values`] and [`probe_sums`] together: where the sums would look each town up anyway,
/// they are the values' sums (each city's integral at each probe computed once, not twice; the
/// plan's full probe of a scene with a disk around the observer is the most of its cost).
pub fn probe_values_and_sums(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
) -> (Vec<Vec<f64>>, Vec<f64>) {
    let groups = kernel_groups(cities, |_| true);
    let values = map_probes(cities, &groups, probes, method, |values| values);
    let sums = if sums_are_lookups(&groups) {
        values.iter().map(|v| v.iter().sum()).collect()
    } else {
        convolved_probe_sums(cities, &groups, probes, method)
    };
    (values, sums)
}

/// [`probe_sums`] with the towns of `groups` (see [`kernel_groups`]) convolved, whatever their
/// number.
pub fn convolved_probe_sums(
    cities: &[PreparedCity],
    groups: &[Vec<usize>],
    probes: &[Direction],
    method: &Method,
) -> Vec<f64> {
    let mut in_kernel = vec![false; cities.len()];
    groups.iter().flatten().for_each(|&i| in_kernel[i] = true);
    let disks = disk_probe_values(cities, probes, method);
    let mut sums: Vec<f64> = (probes.par_iter().enumerate())
        .map(|(p, &dir)| {
            (cities.iter().zip(&in_kernel).zip(&disks))
                .filter(|((_, k), _)| !**k)
                .map(|((c, _), disk)| direct_probe_value(c, disk, p, dir, method))
                .sum()
        })
        .collect();
    // The probes above the horizon by elevation: one row a group's ring and elevation.
    let by_elevation = probes_by_angle(probes, |dir| {
        dir.is_above_horizon().then_some(FRAC_PI_2 - dir.zenith_rad)
    });
    let evaluations = AtomicU64::new(0);
    for group in groups {
        let (kernel, sources) = probe_kernel(cities, group, method, &evaluations);
        let per_ring = ring_sources(&kernel, &sources);
        let rows: Vec<(Vec<f64>, &Vec<usize>)> = (by_elevation.par_iter())
            .map(|&(elevation, ref at)| {
                let rows = kernel.rows_for_many(elevation);
                let row_ln = |ring: usize, column: usize| kernel.ring_ln(ring, column, &rows);
                let n = azimuth_samples(elevation, 1);
                (convolve_rings(&kernel, &per_ring, row_ln, n, None), at)
            })
            .collect();
        for (row, at) in rows {
            for &p in at {
                sums[p] += periodic(&row, probes[p].azimuth_rad).max(0.0);
            }
        }
    }
    sums
}

/// The light of a scene's grouped towns (see [`kernel_groups`]) along the lowest row of a view,
/// from each group's probe kernel by one convolution per ring. A point town's own light peaks
/// there, towards its azimuth, within a degree or less for a far town: between the plan's probes
/// of a scene of many towns, which are 30° apart. The plan bounds the light of the towns it culls
/// on it as well as on its probes.
pub struct LowestRow {
    elevation: f64,
    groups: Vec<RowGroup>,
    /// Every grouped town's light along the row, cd km⁻², at least the comparisons' floor. The
    /// other cities are left out: a share of it is at least that share of the whole sky.
    totals: Vec<f64>,
}

/// A group's probe kernel, its members (scene indices) and their sources (output scale, azimuth,
/// distance).
type RowGroup = (Kernel, Vec<usize>, Vec<(f64, f64, f64)>);

impl LowestRow {
    /// The row at `elevation` (radians) of the towns among `cities`.
    pub fn new(cities: &[PreparedCity], elevation: f64, method: &Method) -> LowestRow {
        let evaluations = AtomicU64::new(0);
        let groups: Vec<_> = (kernel_groups(cities, |_| true).into_iter())
            .map(|group| {
                let (kernel, sources) = probe_kernel(cities, &group, method, &evaluations);
                (kernel, group, sources)
            })
            .collect();
        let mut row = LowestRow {
            elevation,
            groups,
            totals: Vec::new(),
        };
        row.totals = (row.light_of(|_| true).into_iter())
            .map(|t| t.max(FIELD_FLOOR_CD_KM2))
            .collect();
        row
    }

    /// Along the row, the light of the grouped towns for which `include` (of a scene index) holds,
    /// cd km⁻².
    fn light_of(&self, include: impl Fn(usize) -> bool + Sync) -> Vec<f64> {
        let n = azimuth_samples(self.elevation, 1);
        let per_group: Vec<Vec<f64>> = (self.groups.par_iter())
            .map(|(kernel, members, sources)| {
                let chosen: Vec<(f64, f64, f64)> = (members.iter().zip(sources))
                    .filter(|(i, _)| include(**i))
                    .map(|(_, &s)| s)
                    .collect();
                let rows = kernel.rows_for_many(self.elevation);
                let row_ln = |ring: usize, column: usize| kernel.ring_ln(ring, column, &rows);
                convolve_rings(kernel, &ring_sources(kernel, &chosen), row_ln, n, None)
            })
            .collect();
        (0..n)
            .map(|m| per_group.iter().map(|row| row[m]).sum::<f64>().max(0.0))
            .collect()
    }

    /// Each of the `count` cities' own light at its own azimuth on the row, as a share of the
    /// row's there; 0 for a city in no group (the probes alone bound it).
    pub(crate) fn own_shares(&self, count: usize) -> Vec<f64> {
        let mut shares = vec![0.0; count];
        for (kernel, members, sources) in &self.groups {
            let rows = kernel.rows_for_many(self.elevation);
            let column = kernel.column_stencil(0.0);
            for (&i, &(scale, azimuth, distance)) in members.iter().zip(sources) {
                let own = scale * kernel.value_on(&rows, &column, &kernel.ring_weights(distance));
                let total = periodic(&self.totals, azimuth);
                shares[i] = (own.max(0.0) / total.max(own).max(FIELD_FLOOR_CD_KM2)).min(1.0);
            }
        }
        shares
    }

    /// The largest share of the row, anywhere along it, of the grouped towns for which `culled`
    /// (of a scene index) holds.
    pub(crate) fn share_of(&self, culled: impl Fn(usize) -> bool + Sync) -> f64 {
        (self.light_of(culled).iter().zip(&self.totals))
            .map(|(c, t)| c / t)
            .fold(0.0, f64::max)
    }
}

/// The coarse probe kernel of a group of towns (scene indices into `cities`) and their sources
/// (output scale, azimuth, distance).
fn probe_kernel(
    cities: &[PreparedCity],
    group: &[usize],
    method: &Method,
    evaluations: &AtomicU64,
) -> (Kernel, Vec<(f64, f64, f64)>) {
    let sources: Vec<(f64, f64, f64)> = (group.iter())
        .map(|&i| {
            let c = &cities[i];
            let scale = unit_emission(c).map_or(0.0, |(s, _)| s);
            (scale, c.azimuth_rad, c.distance_km.max(1e-3))
        })
        .collect();
    let range = (sources.iter()).fold((f64::INFINITY, 0.0f64), |(lo, hi), s| {
        (lo.min(s.2), hi.max(s.2))
    });
    let template = unit_city(&cities[group[0]]);
    let (kernel, _) = Kernel::build(&template, range, &PROBE_RESOLUTION, method, evaluations);
    (kernel, sources)
}

/// `reduce` of each probe's [`probe_values`] row, in the probes' order, each row made and reduced
/// on its own; `groups` are the cities' [`kernel_groups`].
fn map_probes<T: Send>(
    cities: &[PreparedCity],
    groups: &[Vec<usize>],
    probes: &[Direction],
    method: &Method,
    reduce: impl Fn(Vec<f64>) -> T + Sync,
) -> Vec<T> {
    let mut in_kernel = vec![false; cities.len()];
    let evaluations = AtomicU64::new(0);
    // Each group's kernel and its towns: (scene index, output scale, azimuth, rings).
    type Town = (usize, f64, f64, [(usize, f64); 4]);
    let kernels: Vec<(Vec<Town>, Kernel)> = (groups.iter())
        .map(|g| {
            g.iter().for_each(|&i| in_kernel[i] = true);
            let (kernel, sources) = probe_kernel(cities, g, method, &evaluations);
            // A town's rings depend on its distance only: found once, not once a probe.
            let towns = (g.iter().zip(&sources))
                .map(|(&i, &(scale, azimuth, distance))| {
                    (i, scale, azimuth, kernel.ring_weights(distance))
                })
                .collect();
            (towns, kernel)
        })
        .collect();
    // Probes of one azimuth share each town's column stencil (the hemisphere's 96 probes have 12
    // azimuths): made once an azimuth, not once a probe.
    let azimuths: Vec<Vec<usize>> = (probes_by_angle(probes, |dir| Some(dir.azimuth_rad)))
        .into_iter()
        .map(|(_, at)| at)
        .collect();
    let disks = &disk_probe_values(cities, probes, method);
    let (kernels, in_kernel, reduce) = (&kernels, &in_kernel, &reduce);
    let mut reduced: Vec<(usize, T)> = azimuths
        .par_iter()
        .flat_map(|group| {
            let azimuth = probes[group[0]].azimuth_rad;
            let columns: Vec<Vec<([usize; 4], [f64; 4])>> = (kernels.iter())
                .map(|(towns, kernel)| {
                    (towns.iter())
                        .map(|town| kernel.column_stencil(azimuth - town.2))
                        .collect()
                })
                .collect();
            let columns = &columns;
            group
                .par_iter()
                .map(move |&p| {
                    let dir = probes[p];
                    let mut values: Vec<f64> = (cities.iter().zip(in_kernel).zip(disks))
                        .map(|((c, &k), disk)| {
                            if k {
                                0.0
                            } else {
                                direct_probe_value(c, disk, p, dir, method)
                            }
                        })
                        .collect();
                    if dir.is_above_horizon() {
                        let elevation = FRAC_PI_2 - dir.zenith_rad;
                        for ((towns, kernel), columns) in kernels.iter().zip(columns) {
                            // One elevation a probe: its rows are every town's.
                            let rows = kernel.rows_for_many(elevation);
                            for (&(i, scale, _, rings), column) in towns.iter().zip(columns) {
                                values[i] = scale * kernel.value_on(&rows, column, &rings);
                            }
                        }
                    }
                    (p, reduce(values))
                })
                .collect::<Vec<_>>()
        })
        .collect();
    reduced.sort_by_key(|r| r.0);
    reduced.into_iter().map(|r| r.1).collect()
}

/// Each disk city's integral at every probe ([`crate::fast::kernel::disk_probe_values`]: from one element
/// kernel per zenith angle), `None` for a point city.
fn disk_probe_values(
    cities: &[PreparedCity],
    probes: &[Direction],
    method: &Method,
) -> Vec<Option<Vec<f64>>> {
    (cities.iter())
        .map(|c| {
            (c.disk_radius_km.is_some())
                .then(|| crate::fast::kernel::disk_probe_values(c, probes, method))
        })
        .collect()
}

/// A city's integral at probe `p` (direction `dir`) where no shared kernel holds it: a disk's from
/// its [`disk_probe_values`], a point's directly.
fn direct_probe_value(
    city: &PreparedCity,
    disk: &Option<Vec<f64>>,
    p: usize,
    dir: Direction,
    method: &Method,
) -> f64 {
    match disk {
        Some(values) => values[p],
        None => city.integral(dir, method).value.max(0.0),
    }
}
