//! A field's build and refinement: its rows assembled from the kernel, rounds of self-checks and
//! refinements of the kernel, the azimuth samples, the rows and the band window, and the record
//! of the last round kept in the cache.

use super::band::BandWindow;
use super::check::FieldCheck;
use super::convolve::{FieldRow, RingSources, azimuth_samples, periodic, ring_sources, row_sum};
use super::heights::HeightAxis;
use super::kernel::Kernel;
use super::kinds::{unit_city, unit_emission};
use super::lookup::{BandRule, TownField};
use super::tuning::{
    BAND_SHARE, BAND_WINDOW_MIN_TOWNS, BAND_WINDOW_RAD, BAND_WINDOW_SHARE, FLOOR_OF_PEAK,
    HORIZON_BAND_RAD, KERNEL_SHARE_OF_TABLES, MAX_AZIMUTH_SAMPLES, MAX_CHECK_ROUNDS,
    MAX_REFINEMENTS, MAX_ROW_FACTOR, MIN_AZIMUTH_SAMPLES, MISSING_KERNEL_SHARE_OF_TABLES,
    REFINE_ABOVE, REFINE_FACTOR, Resolution, TABLE_LINE_INTEGRALS,
};
use crate::fast::cache::{self, CacheUse};
use crate::sky::PreparedCity;
use rayon::prelude::*;
use skyglow_model::methods::Method;
use std::f64::consts::{FRAC_PI_2, TAU};
use std::sync::atomic::AtomicU64;

impl TownField {
    /// The field of `members` (scene indices into `cities`, all with one
    /// [`kernel_key`](super::kernel_key)) for `tolerance`, with the direct rule `method`, its
    /// horizon band summed per town.
    pub fn build(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
    ) -> TownField {
        Self::build_with_band(cities, members, tolerance, method, BandRule::PerTown)
    }

    /// [`TownField::build`] with the horizon band summed by `band`.
    pub(crate) fn build_with_band(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
        band: BandRule,
    ) -> TownField {
        Self::build_over(cities, members, tolerance, method, band, false)
    }

    /// The field of `members` (scene indices into `cities`, all with one
    /// [`height_kind_key`](super::height_kind_key), the
    /// observer at least two height steps above each one's ground) over their heights
    /// ([`HeightAxis`]), its horizon band from its rows.
    pub(crate) fn build_over_heights(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
    ) -> TownField {
        Self::build_over(cities, members, tolerance, method, BandRule::Rows, true)
    }

    fn build_over(
        cities: &[PreparedCity],
        members: Vec<usize>,
        tolerance: f64,
        method: &Method,
        band: BandRule,
        over_heights: bool,
    ) -> TownField {
        let evaluations = AtomicU64::new(0);
        let template = &unit_city(&cities[members[0]]);
        let sources: Vec<(f64, f64, f64)> = members
            .iter()
            .map(|&i| {
                let c = &cities[i];
                let scale = unit_emission(c).map_or(0.0, |(s, _)| s);
                (scale, c.azimuth_rad, c.distance_km.max(1e-3))
            })
            .collect();
        let near = sources.iter().map(|s| s.2).fold(f64::INFINITY, f64::min);
        let far = sources.iter().map(|s| s.2).fold(0.0, f64::max);
        let share = 0.5 * tolerance;
        let mut resolution = match over_heights {
            true => Resolution::over_heights(tolerance),
            false => Resolution::for_tolerance(tolerance),
        };
        let heights: Vec<f64> = (members.iter())
            .map(|&i| cities[i].observer_height_km)
            .collect();
        let kernels = |resolution: &Resolution| -> (Kernel, Option<HeightAxis>, CacheUse) {
            let range = (near, far);
            if over_heights {
                let (axis, usage) = HeightAxis::build(
                    template,
                    heights.clone(),
                    range,
                    resolution,
                    method,
                    &evaluations,
                );
                (axis.kernels[0].clone(), Some(axis), usage)
            } else {
                let (kernel, usage) =
                    Kernel::build(template, range, resolution, method, &evaluations);
                (kernel, None, usage)
            }
        };
        let record_key = Self::record_key(template, &sources, &heights, tolerance, method, band);
        let finished = cache::field_record(&record_key).and_then(|r| FinishedRound::decode(&r));
        if let Some(finished) = finished {
            resolution = finished.resolution;
        }
        let (kernel, heights, mut kernel_rings) = kernels(&resolution);
        let mut field = TownField {
            members,
            band,
            kernel,
            heights,
            sources,
            town_rings: Vec::new(),
            template: template.clone(),
            band_noise: 1.0,
            band_share: BAND_SHARE * tolerance,
            rows: Vec::new(),
            row_factor: 1,
            window: None,
            floor: 0.0,
            estimated_error: 0.0,
            build_evaluations: 0,
            kernel_rings: CacheUse::default(),
        };
        if let Some(finished) = finished {
            // The same field was built before: its last round again, with that round's check.
            field.row_factor = finished.row_factor;
            field.finish_round(&finished, resolution.azimuth_factor);
            field.kernel_rings = kernel_rings;
            return field;
        }
        let mut window_width = (band == BandRule::PerTown
            && field.sources.len() >= BAND_WINDOW_MIN_TOWNS)
            .then_some(BAND_WINDOW_RAD);
        // Each half of the tolerance refined on its own: the kernel (finer rings and grid) where
        // its sampled error misses, the azimuth grids where the aggregation misses; the band's
        // window widens where its rows' error takes too much of the band's allowance.
        let tables_cost = TABLE_LINE_INTEGRALS * field.sources.len() as f64;
        let mut kernel_refinements = 0;
        // The aggregation's error before its last refinement, and the axis refined: its error is
        // in azimuth (the bins and samples) or in elevation (the rows, where a lone cluster's light
        // rises from its towns' horizon edges); each is refined while it helps, then the other.
        let mut aggregation_before = f64::INFINITY;
        let mut refine_rows = false;
        let mut axes_tried = 1;
        // The rows depend on the kernel and the azimuth samples only: a round that refined just
        // the band's window keeps them.
        let mut rows_current = false;
        for round in 1..=MAX_CHECK_ROUNDS {
            if !rows_current {
                field.assemble(resolution.azimuth_factor);
                rows_current = true;
            }
            field.window = window_width.map(|w| {
                BandWindow::build(
                    &field.kernel,
                    &field.sources,
                    field.floor,
                    w,
                    resolution.azimuth_factor,
                )
            });
            let check = field.self_check(method, &evaluations);
            let window_fails = field.take_check(&check);
            let this_round = FinishedRound {
                resolution,
                row_factor: field.row_factor,
                window_width,
                window_dropped: window_fails,
                check,
            };
            if window_fails {
                window_width = window_width.map(|w| 2.0 * w).filter(|&w| w < FRAC_PI_2);
            }
            let kernel_budget = match field.estimated_error > tolerance {
                true => MISSING_KERNEL_SHARE_OF_TABLES,
                false => KERNEL_SHARE_OF_TABLES,
            };
            let refine_kernel = check.kernel > REFINE_ABOVE * share
                && (kernel_refinements < MAX_REFINEMENTS
                    || field.refined_kernel_cost() <= kernel_budget * tables_cost);
            let aggregation_misses = check.aggregation > REFINE_ABOVE * share;
            if aggregation_misses && check.aggregation >= 0.9 * aggregation_before {
                refine_rows = !refine_rows;
                axes_tried += 1;
            }
            let room = match refine_rows {
                true => field.row_factor < MAX_ROW_FACTOR,
                false => resolution.azimuth_factor * MIN_AZIMUTH_SAMPLES < MAX_AZIMUTH_SAMPLES,
            };
            let aggregation_fails = aggregation_misses && axes_tried <= 2 && room;
            // The kernel's error alone misses and is refined no more: no other refinement helps.
            let hopeless = !refine_kernel && check.kernel.max(check.faint_band) > tolerance;
            if round == MAX_CHECK_ROUNDS
                || hopeless
                || !(refine_kernel || aggregation_fails || window_fails)
            {
                if window_fails {
                    // Its rows still miss: the band town by town, which holds to its share.
                    field.window = None;
                }
                cache::remember_field(&record_key, &this_round.encode());
                break;
            }
            if refine_kernel {
                kernel_refinements += 1;
                resolution.ring_step /= REFINE_FACTOR;
                resolution.grid_step /= REFINE_FACTOR;
                resolution.height_step_km /= REFINE_FACTOR;
                let (kernel, heights, usage) = kernels(&resolution);
                field.kernel = kernel;
                field.heights = heights;
                kernel_rings += usage;
                rows_current = false;
            }
            if aggregation_fails {
                aggregation_before = check.aggregation;
                match refine_rows {
                    true => field.row_factor *= 2,
                    false => resolution.azimuth_factor *= 2,
                }
                rows_current = false;
            }
        }
        field.build_evaluations = evaluations.into_inner();
        field.kernel_rings = kernel_rings;
        field
    }

    /// Take `check`'s results into the field: its estimated error, the band's noise and the
    /// window's error; whether the window misses its share of the band's allowance.
    fn take_check(&mut self, check: &FieldCheck) -> bool {
        self.estimated_error = check.kernel.max(check.faint_band) + check.aggregation;
        // Twice the worst seen (the check samples the band), and at least the kernel's error
        // above the band: where every band check is darker than the floor (a lone cluster away
        // from its azimuth) none measures it.
        self.band_noise = (2.0 * check.band_noise).max(check.kernel).min(1.0);
        let band_share = self.band_share;
        self.window.as_mut().is_some_and(|w| {
            // Twice the worst seen, as for the band noise.
            w.error = (2.0 * check.window).max(check.kernel).min(1.0);
            w.error > BAND_WINDOW_SHARE * band_share
        })
    }

    /// The field as a build's last round left it (`finished`), its kernel already that round's:
    /// its rows, its band's window and that round's check, with no integrand evaluated.
    fn finish_round(&mut self, finished: &FinishedRound, azimuth_factor: usize) {
        self.assemble(azimuth_factor);
        self.window = (finished.window_width)
            .map(|w| BandWindow::build(&self.kernel, &self.sources, self.floor, w, azimuth_factor));
        self.take_check(&finished.check);
        if finished.window_dropped {
            self.window = None;
        }
    }

    /// What a field's build depends on, for its [`FinishedRound`] in the cache: its towns' kind
    /// (the unit city, but its name), each town's output, azimuth, distance and height (hashed),
    /// the tolerance, the direct rule and the band's rule.
    fn record_key(
        template: &PreparedCity,
        sources: &[(f64, f64, f64)],
        heights: &[f64],
        tolerance: f64,
        method: &Method,
        band: BandRule,
    ) -> String {
        let unit = PreparedCity {
            name: String::new(),
            ..template.clone()
        };
        let towns: Vec<u8> = (sources.iter())
            .flat_map(|&(scale, azimuth, distance)| [scale, azimuth, distance])
            .chain(heights.iter().copied())
            .flat_map(f64::to_le_bytes)
            .collect();
        format!(
            "town field|{unit:?}|{band:?}|tolerance {:?}|{method:?}|{} towns {:016x}",
            tolerance.to_bits(),
            sources.len(),
            cache::hash(&towns)
        )
    }

    /// Every real row of the field: the sum over rings of (bins ⊛ kernel row); and each town's rings.
    fn assemble(&mut self, factor: usize) {
        self.town_rings = (self.sources.iter())
            .map(|s| self.kernel.town_rings(s.2))
            .collect();
        let per_node = self.node_sources();
        // Rows below the horizon band's stencil are never looked up (the band takes each town
        // from the kernel) and are left empty: they are the finest in azimuth, most of the FFTs.
        // One row of margin for the GPU's f32 row position at the band's edge.
        let m = self.row_factor;
        let first_used = match self.band {
            BandRule::PerTown => self.field_row_stencil(HORIZON_BAND_RAD).rows[0]
                .saturating_sub(1)
                .max(1),
            BandRule::Rows => 1,
        };
        let field_rows = self.field_row_count();
        let rows: Vec<Vec<f64>> = (1..field_rows)
            .into_par_iter()
            .map(|row| {
                if row < first_used {
                    return Vec::new();
                }
                let n = azimuth_samples(self.field_row_elevation(row), factor);
                let mut sum = vec![0.0; n];
                for (node, per_ring) in &per_node {
                    let stencil = match (row - 1) % m {
                        0 => node.exact_row(1 + (row - 1) / m),
                        _ => node.row_stencil(self.field_row_elevation(row)),
                    };
                    let node_sum = row_sum(node, per_ring, &stencil, n, None);
                    sum.iter_mut().zip(node_sum).for_each(|(s, v)| *s += v);
                }
                sum
            })
            .collect();
        let open_row = (1..field_rows)
            .find(|&r| self.field_row_elevation(r) >= 5f64.to_radians())
            .unwrap_or(field_rows - 1);
        let open_peak = rows[open_row - 1..]
            .iter()
            .flatten()
            .copied()
            .fold(0.0f64, f64::max);
        self.floor = (open_peak * FLOOR_OF_PEAK).max(1e-300);
        let floor = self.floor;
        let mut field_rows: Vec<FieldRow> = rows
            .into_iter()
            .map(|s| FieldRow {
                samples: s.iter().map(|&v| (v.max(0.0) + floor).ln()).collect(),
            })
            .collect();
        // The ghost row below the horizon (used only if the horizon row is): the first row's
        // samples, extrapolated linearly from the second resampled onto them.
        let first = &field_rows[0];
        let ghost: Vec<f64> = if first_used > 1 {
            Vec::new()
        } else {
            (0..first.samples.len())
                .map(|i| {
                    let phi = TAU * i as f64 / first.samples.len() as f64;
                    2.0 * first.samples[i] - periodic(&field_rows[1].samples, phi)
                })
                .collect()
        };
        field_rows.insert(0, FieldRow { samples: ghost });
        self.rows = field_rows;
    }

    /// Each ring's sources: (output × ring weight, azimuth).
    fn ring_sources(&self) -> Vec<Vec<(f64, f64)>> {
        ring_sources(&self.kernel, &self.sources)
    }

    /// Each node's kernel and its rings' sources (one node but over heights), each town's output
    /// weighted by its node weights.
    fn node_sources(&self) -> Vec<(&Kernel, RingSources)> {
        let Some(axis) = &self.heights else {
            return vec![(&self.kernel, self.ring_sources())];
        };
        let mut per_node = vec![Vec::new(); axis.kernels.len()];
        for (c, &(scale, azimuth, distance)) in self.sources.iter().enumerate() {
            for (k, w) in axis.node_weights(axis.member_heights[c]) {
                per_node[k].push((scale * w, azimuth, distance));
            }
        }
        (axis.kernels.iter().zip(per_node))
            .map(|(kernel, sources)| (kernel, ring_sources(kernel, &sources)))
            .collect()
    }

    /// The line integrals of the next refinement's kernel, about (each of its steps divided by
    /// [`REFINE_FACTOR`]).
    fn refined_kernel_cost(&self) -> f64 {
        let k = &self.kernel;
        let axes = if self.heights.is_some() { 4 } else { 3 };
        (self.height_nodes() * k.rings.len() * k.rows * k.columns) as f64 * REFINE_FACTOR.powi(axes)
    }
}

/// A field build's last round: its resolutions, its band's window and its check; kept in the
/// cache ([`cache::field_record`]) so that the next build of the same field is that round
/// alone and gives the same field.
#[derive(Debug, Clone, Copy)]
struct FinishedRound {
    resolution: Resolution,
    row_factor: usize,
    /// The band's window the round was checked with.
    window_width: Option<f64>,
    /// Whether its window missed and was dropped for the band town by town.
    window_dropped: bool,
    check: FieldCheck,
}

impl FinishedRound {
    fn encode(&self) -> Vec<f64> {
        let r = &self.resolution;
        let c = &self.check;
        vec![
            r.ring_step,
            r.grid_step,
            r.azimuth_factor as f64,
            r.height_step_km,
            self.row_factor as f64,
            self.window_width.unwrap_or(f64::NAN),
            f64::from(u8::from(self.window_dropped)),
            c.kernel,
            c.aggregation,
            c.band_noise,
            c.faint_band,
            c.window,
        ]
    }

    /// The round `encode` wrote, if `values` are one (anything else: None, and the build runs).
    fn decode(values: &[f64]) -> Option<FinishedRound> {
        let &[
            ring_step,
            grid_step,
            azimuth_factor,
            height_step_km,
            row_factor,
            window_width,
            window_dropped,
            kernel,
            aggregation,
            band_noise,
            faint_band,
            window,
        ] = values
        else {
            return None;
        };
        let count = |v: f64| ((1.0..=1e6).contains(&v) && v.fract() == 0.0).then_some(v as usize);
        let step = |v: f64| (v > 0.0 && v.is_finite()).then_some(v);
        Some(FinishedRound {
            resolution: Resolution {
                ring_step: step(ring_step)?,
                grid_step: step(grid_step)?,
                azimuth_factor: count(azimuth_factor)?,
                height_step_km: step(height_step_km)?,
            },
            row_factor: count(row_factor)?,
            window_width: step(window_width),
            window_dropped: window_dropped == 1.0,
            check: FieldCheck {
                kernel,
                aggregation,
                band_noise,
                faint_band,
                window,
            },
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_finished_round_round_trips_and_a_damaged_record_is_refused() {
        let round = FinishedRound {
            resolution: Resolution {
                azimuth_factor: 4,
                ..Resolution::for_tolerance(0.003)
            },
            row_factor: 2,
            window_width: Some(BAND_WINDOW_RAD),
            window_dropped: true,
            check: FieldCheck {
                kernel: 1.5e-3,
                aggregation: 2.5e-4,
                band_noise: 3e-4,
                faint_band: 0.0,
                window: 7e-4,
            },
        };
        let again = FinishedRound::decode(&round.encode()).expect("a whole record");
        assert_eq!(format!("{again:?}"), format!("{round:?}"));
        let no_window = FinishedRound {
            window_width: None,
            ..round
        };
        let decoded = FinishedRound::decode(&no_window.encode()).expect("a whole record");
        assert_eq!(decoded.window_width, None);

        let mut record = round.encode();
        assert!(FinishedRound::decode(&record[..record.len() - 1]).is_none());
        record[2] = 2.5; // an azimuth factor that no build wrote
        assert!(FinishedRound::decode(&record).is_none());
        record[2] = 4.0;
        record[0] = f64::NAN; // a ring step
        assert!(FinishedRound::decode(&record).is_none());
    }
}
