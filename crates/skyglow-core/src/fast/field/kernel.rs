//! The response kernel: the sky of a unit town on rings of distance, each ring a grid in warped
//! elevation and relative azimuth, and its interpolation (row and column stencils, cubic
//! Lagrange weights in ln d between rings).

use super::kinds::kernel_key;
use super::tuning::{FLOOR_OF_PEAK, KERNEL_HORIZON_FINE_RAD, Resolution};
use crate::fast::cache::{self, CacheUse, RingValues};
use crate::fast::interp::{Warp, catmull_rom};
use crate::sky::{Direction, PreparedCity, wrap_angle};
use rayon::prelude::*;
use skyglow_model::integrand::ObserverLeg;
use skyglow_model::methods::Method;
use std::f64::consts::{FRAC_PI_2, PI};
use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

/// The sky of a unit city on rings of distance: T(d_k, e, β) on a grid in warped (e, β).
#[derive(Clone)]
pub(super) struct Kernel {
    /// ln d of ring 0 (a ghost below the nearest city); rings are `ring_step` apart.
    pub(super) ln_distance0: f64,
    pub(super) ring_step: f64,
    pub(super) rings: Vec<KernelRing>,
    pub(super) elevation_warp: Warp,
    pub(super) azimuth_warp: Warp,
    /// Elevation rows: row 0 is a ghost below the horizon, row 1 the horizon, the one before the
    /// last the zenith, the last a ghost past it (the other side of the sky).
    pub(super) rows: usize,
    pub(super) step_elevation: f64,
    /// β columns from 0 to π.
    pub(super) columns: usize,
    pub(super) step_azimuth: f64,
    /// The sphere's radius on a curved Earth (where the towns have horizon edges), km.
    sphere_radius_km: Option<f64>,
    /// The observer's height above the towns' ground, km.
    observer_height_km: f64,
}

/// The rows around an elevation on a kernel's grid and their Catmull-Rom weights, with the
/// elevation (a ring's column whose rows start at a horizon edge has a stencil of its own, see
/// [`KernelRing::edges`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct RowStencil {
    elevation: f64,
    pub(super) rows: [usize; 4],
    pub(super) weights: [f64; 4],
}

/// Columns around a relative azimuth on a kernel's grid and their Catmull-Rom weights.
pub(super) type ColumnStencil = ([usize; 4], [f64; 4]);

/// The rows of one elevation on a kernel's grid: the stencil of the columns from the horizon, and
/// for many lookups at this elevation (every town of a field) each ring's columns' own, made once
/// (each is an asinh: 16 a lookup where made anew).
pub(super) struct Rows {
    pub(super) shared: RowStencil,
    /// Ring by ring, column by column (rings × columns), or made on demand where `None`.
    own: Option<Vec<RowStencil>>,
}

impl RowStencil {
    /// The stencil of `elevation` at fractional row `position` on a grid of `rows` rows (ghosts
    /// included: the stencil stays within them).
    pub(super) fn at(elevation: f64, position: f64, rows: usize) -> RowStencil {
        let i = (position.floor() as isize).clamp(1, rows as isize - 3) as usize;
        RowStencil {
            elevation,
            rows: [i - 1, i, i + 1, i + 2],
            weights: catmull_rom((position - i as f64).clamp(0.0, 1.0)),
        }
    }
}

impl Rows {
    /// The rows for a few lookups (each column's own made on demand).
    pub(super) fn few(shared: RowStencil) -> Rows {
        Rows { shared, own: None }
    }
}

/// A town's rings and weights (T d² interpolated in ln d): the four of the cubic and the two of the
/// linear interpolation (for the spread). They depend on its distance only.
#[derive(Debug, Clone, Copy)]
pub(super) struct TownRings {
    cubic: [(usize, f64); 4],
    linear: ((usize, f64), (usize, f64)),
}

/// One ring of the kernel: its distance and its grid (shared with the cache).
#[derive(Clone)]
pub(super) struct KernelRing {
    pub(super) distance_km: f64,
    pub(super) values: Arc<RingValues>,
    /// Each column's rows start this far above the horizon, rad: at the ring's horizon edge
    /// ([`crate::fast::horizon::table_edge`], 0 where there is none), as a city table's do. Away from its
    /// towns, low in the sky, a town's light rises from nothing at that edge by decades within a
    /// tenth of a degree; rows from the horizon put the edge between rows that are 0.1° apart
    /// there, where no interpolation can follow it (a lone cluster 40 km away missed by 17 %).
    pub(super) edges: Vec<f64>,
}

impl Kernel {
    /// The elevation of row `row` (row 1 is the horizon).
    fn row_elevation(&self, row: usize) -> f64 {
        self.elevation_warp
            .inverse((row as f64 - 1.0) * self.step_elevation)
    }

    pub(super) fn build(
        template: &PreparedCity,
        distance_range_km: (f64, f64),
        resolution: &Resolution,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> (Kernel, CacheUse) {
        let elevation_warp = Warp {
            fine_rad: KERNEL_HORIZON_FINE_RAD,
            coarse_rad: 30f64.to_radians(),
        };
        let azimuth_warp = Warp {
            fine_rad: 0.1f64.to_radians(),
            coarse_rad: 30f64.to_radians(),
        };
        let span_elevation = elevation_warp.forward(FRAC_PI_2);
        let span_azimuth = azimuth_warp.forward(PI);
        let real_rows = (span_elevation / resolution.grid_step).ceil() as usize + 1;
        let columns = (span_azimuth / resolution.grid_step).ceil() as usize + 1;
        let (near, far) = distance_range_km;
        // Rings sit at whole multiples of the ring step in ln d, whatever the towns' range, so that
        // kernels of other ranges share them (the cache): one ghost ring below the nearest city
        // and two past the farthest, so that every city has two rings on each side.
        let step = resolution.ring_step;
        let first = (near.max(1e-3).ln() / step).floor() as i64 - 1;
        let last = (far.max(near).max(1e-3).ln() / step).floor() as i64 + 2;
        let mut kernel = Kernel {
            ln_distance0: first as f64 * step,
            ring_step: step,
            rings: Vec::new(),
            elevation_warp,
            azimuth_warp,
            rows: real_rows + 2,
            step_elevation: span_elevation / (real_rows - 1) as f64,
            columns,
            step_azimuth: span_azimuth / (columns - 1) as f64,
            sphere_radius_km: match template.optics.earth {
                skyglow_model::geometry::Earth::Curved { sphere_radius_km } => {
                    Some(sphere_radius_km)
                }
                skyglow_model::geometry::Earth::Flat => None,
            },
            observer_height_km: template.observer_height_km,
        };
        let description = format!(
            "town kernel|rows from the edge|{}|ring step {:?}|grid {}x{} step {:?}|warps {:?}|{method:?}",
            kernel_key(template).unwrap_or_default(),
            step.to_bits(),
            kernel.rows,
            kernel.columns,
            resolution.grid_step.to_bits(),
            (elevation_warp, azimuth_warp),
        );
        // Each row's observer leg serves every ring built (made only if a ring is to be built).
        let legs = std::sync::OnceLock::new();
        let (rings, usage) = cache::rings(&description, first..=last, |j| {
            let legs = legs.get_or_init(|| kernel.row_legs(template));
            kernel.build_ring(template, (j as f64 * step).exp(), method, legs, evaluations)
        });
        kernel.rings = rings
            .into_iter()
            .enumerate()
            .map(|(k, values)| {
                let distance_km = (kernel.ln_distance0 + k as f64 * step).exp();
                KernelRing {
                    distance_km,
                    values,
                    edges: kernel.column_edges(distance_km),
                }
            })
            .collect();
        (kernel, usage)
    }

    /// The unit city `unit` (see [`unit_city`](super::kinds::unit_city)) moved to `distance_km`,
    /// in the direction of relative azimuth β and elevation e: its line integral by the direct
    /// rule, cd km⁻².
    pub(super) fn direct(
        unit: &PreparedCity,
        distance_km: f64,
        elevation: f64,
        beta: f64,
        method: &Method,
        evaluations: &AtomicU64,
    ) -> f64 {
        Self::direct_along(
            unit,
            distance_km,
            elevation,
            beta,
            method,
            None,
            evaluations,
        )
    }

    /// [`Kernel::direct`] with the observer's columns from `leg` (the unit city's at this
    /// elevation's zenith angle, see [`kernel_direction`]).
    fn direct_along(
        unit: &PreparedCity,
        distance_km: f64,
        elevation: f64,
        beta: f64,
        method: &Method,
        leg: Option<&ObserverLeg>,
        evaluations: &AtomicU64,
    ) -> f64 {
        let dir = kernel_direction(elevation, beta);
        // A point city's integral is its centre element's (PreparedCity::integral), here at the
        // ring's distance rather than the unit city's own.
        let r = unit.element_integral_along(
            dir.zenith_rad,
            wrap_angle(dir.azimuth_rad),
            distance_km,
            method,
            leg,
        );
        evaluations.fetch_add(r.evaluations, Ordering::Relaxed);
        r.value.max(0.0)
    }

    /// tan χ of the horizon edge of a town `distance_km` away, if it has one.
    fn edge_tan_chi(&self, distance_km: f64) -> Option<f64> {
        (self.sphere_radius_km).and_then(|r| {
            crate::fast::horizon::horizon_edge_tan_chi(r, distance_km, self.observer_height_km)
        })
    }

    /// Where each column's rows start on the ring at `distance_km` (see [`KernelRing::edges`]).
    fn column_edges(&self, distance_km: f64) -> Vec<f64> {
        let tan_chi = self.edge_tan_chi(distance_km);
        (0..self.columns)
            .map(|column| {
                let beta = self.azimuth_warp.inverse(column as f64 * self.step_azimuth);
                crate::fast::horizon::table_edge(tan_chi, beta)
            })
            .collect()
    }

    /// The unit city's observer leg at each row's zenith angle (`None` on a flat Earth).
    fn row_legs(&self, template: &PreparedCity) -> Vec<Option<ObserverLeg>> {
        (0..self.rows)
            .into_par_iter()
            .map(|row| {
                let zenith = kernel_direction(self.row_elevation(row), 0.0).zenith_rad;
                template.observer_leg(zenith)
            })
            .collect()
    }

    fn build_ring(
        &self,
        template: &PreparedCity,
        distance_km: f64,
        method: &Method,
        legs: &[Option<ObserverLeg>],
        evaluations: &AtomicU64,
    ) -> RingValues {
        let (rows, columns) = (self.rows, self.columns);
        let edges = self.column_edges(distance_km);
        let raw: Vec<f64> = (columns..rows * columns)
            .into_par_iter()
            .map(|k| {
                let (row, column) = (k / columns, k % columns);
                let elevation = self.row_elevation(row) + edges[column];
                let beta = self.azimuth_warp.inverse(column as f64 * self.step_azimuth);
                // A row's leg is made for its elevation from the horizon.
                let leg = legs[row].as_ref().filter(|_| edges[column] == 0.0);
                Self::direct_along(
                    template,
                    distance_km,
                    elevation,
                    beta,
                    method,
                    leg,
                    evaluations,
                )
            })
            .collect();
        let open_row = (1..rows)
            .find(|&r| self.row_elevation(r) >= 5f64.to_radians())
            .unwrap_or(rows - 1);
        let open_peak = raw[(open_row - 1) * columns..]
            .iter()
            .copied()
            .fold(0.0f64, f64::max);
        let floor = (open_peak * FLOOR_OF_PEAK).max(1e-300);
        let mut values = vec![0.0; columns];
        values.extend(raw.iter().map(|&t| (t + floor).ln()));
        for column in 0..columns {
            // Linear extrapolation below the horizon (only the stencil of the first rows uses it).
            values[column] = 2.0 * values[columns + column] - values[2 * columns + column];
        }
        RingValues { floor, values }
    }

    /// The fractional row of elevation `e` (clamped to the sky).
    pub(super) fn row_position(&self, elevation: f64) -> f64 {
        self.elevation_warp.forward(elevation.clamp(0.0, FRAC_PI_2)) / self.step_elevation + 1.0
    }

    /// The four columns around relative azimuth β and their Catmull-Rom weights (T is even in
    /// β with period 2π: the stencil is mirrored at 0 and at π).
    pub(super) fn column_stencil(&self, beta: f64) -> ([usize; 4], [f64; 4]) {
        let b = wrap_angle(beta).abs();
        let f = self.azimuth_warp.forward(b) / self.step_azimuth;
        let i = (f.floor() as isize).clamp(0, self.columns as isize - 2);
        let w = catmull_rom((f - i as f64).clamp(0.0, 1.0));
        let last = self.columns as isize - 1;
        let columns = [0, 1, 2, 3].map(|a| {
            let j = (i - 1 + a as isize).abs();
            (if j > last { 2 * last - j } else { j }) as usize
        });
        (columns, w)
    }

    /// The four rows around elevation e and their Catmull-Rom weights.
    pub(super) fn row_stencil(&self, elevation: f64) -> RowStencil {
        RowStencil::at(elevation, self.row_position(elevation), self.rows)
    }

    /// The stencil of kernel row `row` itself (for a column from the horizon: its own value).
    pub(super) fn exact_row(&self, row: usize) -> RowStencil {
        let last = self.rows - 1;
        RowStencil {
            elevation: self.row_elevation(row),
            rows: [
                row.saturating_sub(1),
                row,
                (row + 1).min(last),
                (row + 2).min(last),
            ],
            weights: [0.0, 1.0, 0.0, 0.0],
        }
    }

    /// The rows of one elevation for many lookups there (see [`Rows`]).
    pub(super) fn rows_for_many(&self, elevation: f64) -> Rows {
        let shared = self.row_stencil(elevation);
        let own = (self.rings.iter())
            .flat_map(|ring| {
                ring.edges.iter().map(move |&edge| match edge {
                    0.0 => shared,
                    edge => self.row_stencil(elevation - edge),
                })
            })
            .collect();
        Rows {
            shared,
            own: Some(own),
        }
    }

    /// The rows of `rows`' elevation in column `column` of ring `k`: its own where the column's
    /// rows start at an edge.
    fn column_rows(&self, k: usize, column: usize, rows: &Rows) -> RowStencil {
        match (self.rings[k].edges[column], &rows.own) {
            (0.0, _) => rows.shared,
            (_, Some(own)) => own[k * self.columns + column],
            (edge, None) => self.row_stencil(rows.shared.elevation - edge),
        }
    }

    /// ln(T + floor) of ring `k` in column `column` at the elevation of `rows`. Every lookup
    /// interpolates the rings at one elevation, as the field's rows sum them.
    pub(super) fn ring_ln(&self, k: usize, column: usize, rows: &Rows) -> f64 {
        let own = self.column_rows(k, column, rows);
        let values = &self.rings[k].values.values;
        (0..4)
            .map(|r| own.weights[r] * values[own.rows[r] * self.columns + column])
            .sum()
    }

    /// T of ring `k` at the elevation of `rows` and on the column stencil of a β, cd km⁻².
    fn ring_at(&self, k: usize, rows: &Rows, (columns, column_w): &ColumnStencil) -> f64 {
        let ln: f64 = (0..4)
            .map(|c| column_w[c] * self.ring_ln(k, columns[c], rows))
            .sum();
        (ln.exp() - self.rings[k].values.floor).max(0.0)
    }

    /// The rings around `distance_km` and the weights that turn their T d² into this distance's.
    pub(super) fn ring_weights(&self, distance_km: f64) -> [(usize, f64); 4] {
        let x = (distance_km.ln() - self.ln_distance0) / self.ring_step;
        let k = (x.floor() as isize).clamp(1, self.rings.len() as isize - 3) as usize;
        let l = lagrange_cubic(x - k as f64);
        let mut out = [(0, 0.0); 4];
        for (a, la) in l.iter().enumerate() {
            let ring = k - 1 + a;
            let d = self.rings[ring].distance_km;
            out[a] = (ring, la * (d / distance_km).powi(2));
        }
        out
    }

    /// T of ring `k` by bilinear interpolation on the inner two rows (each column's own) and the
    /// inner two columns of the stencils, cd km⁻².
    fn ring_at_linear(&self, k: usize, rows: &Rows, (columns, column_w): &ColumnStencil) -> f64 {
        let ring = &self.rings[k];
        // Catmull-Rom reproduces linear functions: the weights' first moment is the fraction t.
        let fraction = |w: &[f64; 4]| -w[0] + w[2] + 2.0 * w[3];
        let along_rows = |c: usize| {
            let own = self.column_rows(k, columns[c], rows);
            let ty = fraction(&own.weights);
            let ln = |r: usize| ring.values.values[own.rows[r] * self.columns + columns[c]];
            (1.0 - ty) * ln(1) + ty * ln(2)
        };
        let tx = fraction(column_w);
        let ln = (1.0 - tx) * along_rows(1) + tx * along_rows(2);
        (ln.exp() - ring.values.floor).max(0.0)
    }

    /// T and its *spread*, an estimate of its interpolation error, cd km⁻²: the difference from
    /// the linear interpolation on the same cells in d, e and β (which is first-order where the
    /// cubic is third: where the kernel is resolved the spread is the larger, where it is not the
    /// two are alike; the band's bound is a measured multiple of it).
    pub(super) fn value_and_spread(
        &self,
        distance_km: f64,
        elevation: f64,
        beta: f64,
    ) -> (f64, f64) {
        let rings = self.town_rings(distance_km);
        self.value_and_spread_on(&Rows::few(self.row_stencil(elevation)), beta, &rings)
    }

    /// [`Kernel::value_and_spread`] at the elevation of `rows`, from a town's rings.
    pub(super) fn value_and_spread_on(
        &self,
        rows: &Rows,
        beta: f64,
        rings: &TownRings,
    ) -> (f64, f64) {
        let columns = self.column_stencil(beta);
        let cubic = self.value_on(rows, &columns, &rings.cubic);
        let ((k, wk), (j, wj)) = rings.linear;
        let linear = wk * self.ring_at_linear(k, rows, &columns)
            + wj * self.ring_at_linear(j, rows, &columns);
        (cubic, (cubic - linear).abs())
    }

    /// The rings of a town at `distance_km` with their weights: cubic and linear.
    pub(super) fn town_rings(&self, distance_km: f64) -> TownRings {
        let cubic = self.ring_weights(distance_km);
        let x = (distance_km.ln() - self.ln_distance0) / self.ring_step;
        let k = cubic[1].0;
        let t = (x - k as f64).clamp(0.0, 1.0);
        let d2 = |j: usize| (self.rings[j].distance_km / distance_km).powi(2);
        TownRings {
            cubic,
            linear: ((k, (1.0 - t) * d2(k)), (k + 1, t * d2(k + 1))),
        }
    }

    /// T of a unit city at `distance_km`, (e, β), from the four rings around it at elevation e.
    pub(super) fn value(&self, distance_km: f64, elevation: f64, beta: f64) -> f64 {
        self.value_at(&Rows::few(self.row_stencil(elevation)), distance_km, beta)
    }

    /// [`Kernel::value`] at the elevation of `rows`.
    pub(super) fn value_at(&self, rows: &Rows, distance_km: f64, beta: f64) -> f64 {
        let columns = self.column_stencil(beta);
        self.value_on(rows, &columns, &self.ring_weights(distance_km))
    }

    /// Whether `distance_km` lies between the kernel's first and last real rings.
    pub(super) fn covers(&self, distance_km: f64) -> bool {
        let n = self.rings.len();
        n >= 4 && (self.rings[1].distance_km..=self.rings[n - 2].distance_km).contains(&distance_km)
    }

    /// T on an (e, β) stencil from rings with their weights.
    pub(super) fn value_on(
        &self,
        rows: &Rows,
        columns: &ColumnStencil,
        weights: &[(usize, f64); 4],
    ) -> f64 {
        weights
            .iter()
            .map(|&(k, w)| w * self.ring_at(k, rows, columns))
            .sum::<f64>()
            .max(0.0)
    }
}

/// Cubic Lagrange weights on nodes −1, 0, 1, 2 at `t` (between nodes 0 and 1 in use).
pub(super) fn lagrange_cubic(t: f64) -> [f64; 4] {
    [
        -t * (t - 1.0) * (t - 2.0) / 6.0,
        (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
        -(t + 1.0) * t * (t - 2.0) / 2.0,
        (t + 1.0) * t * (t - 1.0) / 6.0,
    ]
}

/// The direction of a kernel node at elevation `elevation` (past π/2 for the ghost row above the
/// zenith, which is the other side of the sky) and relative azimuth `beta`.
fn kernel_direction(elevation: f64, beta: f64) -> Direction {
    if elevation > FRAC_PI_2 {
        Direction {
            zenith_rad: (elevation - FRAC_PI_2).min(FRAC_PI_2),
            azimuth_rad: beta + PI,
        }
    } else {
        Direction {
            zenith_rad: (FRAC_PI_2 - elevation).max(0.0),
            azimuth_rad: beta,
        }
    }
}
