//! What observers and planners read: the light-pollution indicators of Falchi et al. 2023 (MNRAS
//! 519, 26: zenith, mean at 60° zenith distance, all-sky mean, mean over the first 10° above the
//! horizon, horizontal irradiance), the largest vertical illuminance, a zenith SQM reading, and each
//! city's share, all integrated over the hemisphere on one quadrature grid.
//!
//! Every indicator but the sky fractions is linear in the sky's luminance, so each city's
//! indicators are computed on their own and add up to the sky's ([`Linear`]); the dimming solver
//! relies on that.

use crate::fast::sky::FastSky;
use crate::products::natural::NaturalSky;
use crate::sky::{Direction, Sky};
use rayon::prelude::*;
use serde::Serialize;
use skyglow_model::methods::Method;
use skyglow_model::quadrature::GaussLegendre;
use std::f64::consts::{PI, TAU};

/// Zenith-angle panels of the grid, degrees: the SQM's cap, the 60° ring, the 10° band above the
/// horizon each start on an edge, so no indicator integrates across the edge of its region.
pub(crate) const ZENITH_PANEL_EDGES_DEG: [f64; 5] = [0.0, 20.0, 60.0, 80.0, 90.0];

/// Falchi et al. 2023's second indicator: the mean over azimuth at this zenith distance, degrees.
pub(crate) const RING_ZENITH_DEG: f64 = 60.0;

/// Falchi et al. 2023's fourth indicator: the mean over the first this-many degrees above the
/// horizon (solid-angle weighted).
pub(crate) const HORIZON_BAND_DEG: f64 = 10.0;

/// Half width at half maximum of the SQM-L's angular response, degrees (Unihedron's SQM-L
/// operator's manual: "HWHM ~10°"); taken as a Gaussian in zenith distance. Through it the
/// natural sky alone (22.0 at the zenith, sea level) reads 21.98: the cone takes in sky brighter
/// than the zenith, so a pristine sky falls just short of [`bortle_class`]'s 21.99 for class 1.
pub(crate) const SQM_L_HWHM_DEG: f64 = 10.0;

/// Facing azimuths at which vertical illuminance is evaluated (every 1°).
pub(crate) const VERTICAL_FACINGS: usize = 360;

/// The resolution of a hemisphere grid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct GridSpec {
    /// Gauss–Legendre nodes in each zenith panel ([`ZENITH_PANEL_EDGES_DEG`]).
    pub zenith_nodes_per_panel: usize,
    /// Midpoints in azimuth over 360° (the rule is spectrally accurate for a periodic function).
    pub azimuth_steps: usize,
}

impl GridSpec {
    /// The report's grid: 64 zenith rows × 720 azimuths (0.5°), resolving a point city's glow,
    /// 1 to 2° wide in azimuth near the horizon.
    pub const REPORT: GridSpec = GridSpec {
        zenith_nodes_per_panel: 16,
        azimuth_steps: 720,
    };

    /// Half the resolution in both directions (the quadrature error is estimated against it).
    pub fn halved(&self) -> GridSpec {
        GridSpec {
            zenith_nodes_per_panel: (self.zenith_nodes_per_panel / 2).max(1),
            azimuth_steps: (self.azimuth_steps / 2).max(4),
        }
    }

    /// Directions the grid evaluates (zenith, the 60° ring and the rows).
    pub fn directions(&self) -> usize {
        1 + self.azimuth_steps * (1 + 4 * self.zenith_nodes_per_panel)
    }
}

/// A quadrature grid over the hemisphere in (zenith angle, azimuth).
#[derive(Debug, Clone)]
pub struct Grid {
    /// The resolution.
    pub spec: GridSpec,
    /// Each row: zenith angle (rad) and its Gauss–Legendre weight (rad).
    pub rows: Vec<(f64, f64)>,
    /// Azimuth midpoints, radians; each weighs 2π / steps.
    pub azimuths: Vec<f64>,
}

impl Grid {
    /// The grid of `spec`.
    pub fn new(spec: GridSpec) -> Grid {
        let rule = GaussLegendre::of_order(spec.zenith_nodes_per_panel);
        let mut rows = Vec::new();
        for pair in ZENITH_PANEL_EDGES_DEG.windows(2) {
            let (a, b) = (pair[0].to_radians(), pair[1].to_radians());
            let (half, mid) = (0.5 * (b - a), 0.5 * (a + b));
            for (x, w) in rule.nodes.iter().zip(&rule.weights) {
                rows.push((mid + half * x, half * w));
            }
        }
        let n = spec.azimuth_steps.max(1);
        let azimuths = (0..n).map(|j| (j as f64 + 0.5) * TAU / n as f64).collect();
        Grid {
            spec,
            rows,
            azimuths,
        }
    }

    /// The weight of one azimuth step, radians.
    pub(crate) fn azimuth_weight(&self) -> f64 {
        TAU / self.azimuths.len().max(1) as f64
    }
}

/// The SQM-L's relative response at zenith angle `z_rad` ([`SQM_L_HWHM_DEG`]).
pub(crate) fn sqm_response(z_rad: f64) -> f64 {
    let u = z_rad.to_degrees() / SQM_L_HWHM_DEG;
    (-std::f64::consts::LN_2 * u * u).exp()
}

/// The indicators that are linear in the sky's luminance, of one field: one city's artificial
/// light, all cities', or the natural sky.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Linear {
    /// Luminance at the zenith, cd/m².
    pub zenith_cd_m2: f64,
    /// Mean over azimuth at 60° zenith distance, cd/m².
    pub zenith_60_cd_m2: f64,
    /// Solid-angle mean over the hemisphere, cd/m².
    pub all_sky_mean_cd_m2: f64,
    /// Solid-angle mean over zenith angles 80° to 90°, cd/m².
    pub horizon_10deg_mean_cd_m2: f64,
    /// Illuminance on a horizontal surface, ∫ L cos z dΩ, lux.
    pub horizontal_illuminance_lux: f64,
    /// Mean weighted by the SQM-L's angular response, cd/m².
    pub sqm_weighted_cd_m2: f64,
    /// Illuminance on a vertical surface facing azimuth k·360°/[`VERTICAL_FACINGS`], lux.
    pub vertical_illuminance_lux: Vec<f64>,
}

impl Linear {
    fn zero() -> Linear {
        Linear {
            zenith_cd_m2: 0.0,
            zenith_60_cd_m2: 0.0,
            all_sky_mean_cd_m2: 0.0,
            horizon_10deg_mean_cd_m2: 0.0,
            horizontal_illuminance_lux: 0.0,
            sqm_weighted_cd_m2: 0.0,
            vertical_illuminance_lux: vec![0.0; VERTICAL_FACINGS],
        }
    }

    /// `self + factor · other`, field by field.
    pub(crate) fn add_scaled(&mut self, other: &Linear, factor: f64) {
        self.zenith_cd_m2 += factor * other.zenith_cd_m2;
        self.zenith_60_cd_m2 += factor * other.zenith_60_cd_m2;
        self.all_sky_mean_cd_m2 += factor * other.all_sky_mean_cd_m2;
        self.horizon_10deg_mean_cd_m2 += factor * other.horizon_10deg_mean_cd_m2;
        self.horizontal_illuminance_lux += factor * other.horizontal_illuminance_lux;
        self.sqm_weighted_cd_m2 += factor * other.sqm_weighted_cd_m2;
        for (a, b) in self
            .vertical_illuminance_lux
            .iter_mut()
            .zip(&other.vertical_illuminance_lux)
        {
            *a += factor * b;
        }
    }

    /// The sum of `parts` each scaled by its factor.
    pub fn combine<'a>(parts: impl IntoIterator<Item = (&'a Linear, f64)>) -> Linear {
        let mut sum = Linear::zero();
        for (part, factor) in parts {
            sum.add_scaled(part, factor);
        }
        sum
    }

    /// The largest vertical illuminance (lux) and the azimuth its surface faces (degrees).
    pub fn max_vertical_illuminance(&self) -> (f64, f64) {
        let step = 360.0 / self.vertical_illuminance_lux.len().max(1) as f64;
        self.vertical_illuminance_lux
            .iter()
            .enumerate()
            .fold((0.0, 0.0), |best, (k, &e)| {
                if e > best.0 {
                    (e, k as f64 * step)
                } else {
                    best
                }
            })
    }

    /// The largest absolute difference of each field from `other`'s (vertical: of the maximum).
    pub(crate) fn abs_difference(&self, other: &Linear) -> Linear {
        let mut d = self.clone();
        d.add_scaled(other, -1.0);
        let (a, b) = (
            self.max_vertical_illuminance().0,
            other.max_vertical_illuminance().0,
        );
        Linear {
            zenith_cd_m2: d.zenith_cd_m2.abs(),
            zenith_60_cd_m2: d.zenith_60_cd_m2.abs(),
            all_sky_mean_cd_m2: d.all_sky_mean_cd_m2.abs(),
            horizon_10deg_mean_cd_m2: d.horizon_10deg_mean_cd_m2.abs(),
            horizontal_illuminance_lux: d.horizontal_illuminance_lux.abs(),
            sqm_weighted_cd_m2: d.sqm_weighted_cd_m2.abs(),
            vertical_illuminance_lux: vec![(a - b).abs(); 1],
        }
    }
}

/// Sums over the grid of one field, before normalisation.
#[derive(Debug, Clone)]
struct Sums {
    zenith: f64,
    ring: f64,
    all_sky: f64,
    band: f64,
    horizontal: f64,
    sqm: f64,
    /// Per azimuth column: Σ over rows of w_z sin² z L (the vertical illuminance's inner sum).
    vertical_columns: Vec<f64>,
}

impl Sums {
    fn new(columns: usize) -> Sums {
        Sums {
            zenith: 0.0,
            ring: 0.0,
            all_sky: 0.0,
            band: 0.0,
            horizontal: 0.0,
            sqm: 0.0,
            vertical_columns: vec![0.0; columns],
        }
    }

    fn add(&mut self, other: &Sums) {
        self.zenith += other.zenith;
        self.ring += other.ring;
        self.all_sky += other.all_sky;
        self.band += other.band;
        self.horizontal += other.horizontal;
        self.sqm += other.sqm;
        for (a, b) in self
            .vertical_columns
            .iter_mut()
            .zip(&other.vertical_columns)
        {
            *a += b;
        }
    }

    fn finish(&self, grid: &Grid, sqm_norm: f64) -> Linear {
        let wa = grid.azimuth_weight();
        let band_solid_angle = TAU * HORIZON_BAND_DEG.to_radians().sin();
        let facings = (0..VERTICAL_FACINGS)
            .map(|k| {
                let facing = k as f64 * TAU / VERTICAL_FACINGS as f64;
                grid.azimuths
                    .iter()
                    .zip(&self.vertical_columns)
                    .map(|(&a, &c)| c * (a - facing).cos().max(0.0))
                    .sum::<f64>()
                    * wa
            })
            .collect();
        Linear {
            zenith_cd_m2: self.zenith,
            zenith_60_cd_m2: self.ring / grid.azimuths.len().max(1) as f64,
            all_sky_mean_cd_m2: self.all_sky * wa / TAU,
            horizon_10deg_mean_cd_m2: self.band * wa / band_solid_angle,
            horizontal_illuminance_lux: self.horizontal * wa,
            sqm_weighted_cd_m2: self.sqm * wa / sqm_norm,
            vertical_illuminance_lux: facings,
        }
    }
}

/// Fractions of the sky's solid angle where the artificial light exceeds the natural sky by a
/// fraction, from the grid's cells (a step function: its error is of the order of a cell).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SkyFractions {
    /// Fraction of the hemisphere where artificial ≥ 10 % of natural.
    pub above_10_percent: f64,
    /// Fraction of the hemisphere where artificial ≥ 100 % of natural.
    pub above_100_percent: f64,
}

/// Every indicator of a sky measured on one grid.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Measured {
    /// The grid's resolution.
    pub grid: GridSpec,
    /// Each source's linear indicators (cities in the scene's order).
    pub per_source: Vec<Linear>,
    /// The natural sky's.
    pub natural: Linear,
    /// Where the artificial light exceeds the natural.
    pub fractions: SkyFractions,
}

impl Measured {
    /// All sources together, each scaled by its factor (1 for the sky as it is).
    pub fn artificial(&self, factors: Option<&[f64]>) -> Linear {
        Linear::combine(
            self.per_source
                .iter()
                .enumerate()
                .map(|(i, l)| (l, factors.and_then(|f| f.get(i)).copied().unwrap_or(1.0))),
        )
    }
}

/// One source's share of the zenith and of the all-sky mean (fractions summing to 1 over the
/// sources; 0 when the sky has no artificial light).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Share {
    /// Share of the zenith luminance.
    pub zenith_share: f64,
    /// Share of the all-sky mean luminance.
    pub all_sky_share: f64,
}

impl Measured {
    /// Each source's share, in the sources' order.
    pub fn shares(&self) -> Vec<Share> {
        let all = self.artificial(None);
        let share = |part: f64, whole: f64| if whole > 0.0 { part / whole } else { 0.0 };
        self.per_source
            .iter()
            .map(|l| Share {
                zenith_share: share(l.zenith_cd_m2, all.zenith_cd_m2),
                all_sky_share: share(l.all_sky_mean_cd_m2, all.all_sky_mean_cd_m2),
            })
            .collect()
    }
}

/// The azimuths of a grid row evaluated together, one task of [`integrate`].
const ROW_PART: usize = 90;

/// Integrate the fields of `sources` sources over `grid`: `eval(dir, out)` writes each source's
/// luminance (cd/m²) in `dir` into `out`; `natural` is the sky the fractions compare with.
pub fn integrate(
    grid: &Grid,
    sources: usize,
    eval: &(dyn Fn(Direction, &mut [f64]) + Sync),
    natural: &NaturalSky,
) -> Measured {
    let m = grid.azimuths.len();
    let wa = grid.azimuth_weight();
    let sqm_norm: f64 = grid
        .rows
        .iter()
        .map(|&(z, w)| w * z.sin() * sqm_response(z))
        .sum::<f64>()
        * TAU;
    // Row −1 is the zenith, row −2 the 60° ring, then the grid's rows, each in parts of
    // ROW_PART azimuths; all in parallel (the rows next to the horizon cost more than all the
    // others together at a real site: whole, the last of them ran alone).
    let parts = m.div_ceil(ROW_PART).max(1);
    let tasks: Vec<(isize, usize)> = [(-2, 0), (-1, 0)]
        .into_iter()
        .chain((0..grid.rows.len() as isize).flat_map(|r| (0..parts).map(move |k| (r, k))))
        .collect();
    let empty = || (vec![Sums::new(m); sources], [0.0f64; 2]);
    let (sums, fractions) = tasks
        .par_iter()
        .fold(empty, |mut acc, &(task, part)| {
            let columns = part * ROW_PART..((part + 1) * ROW_PART).min(m);
            add_row(grid, task, columns, sources, eval, natural, &mut acc);
            acc
        })
        .reduce(empty, |mut a, b| {
            for (x, y) in a.0.iter_mut().zip(&b.0) {
                x.add(y);
            }
            a.1[0] += b.1[0];
            a.1[1] += b.1[1];
            a
        });
    let nat_eval = |d: Direction, out: &mut [f64]| out[0] = natural.luminance_cd_m2(d);
    // The natural sky on the same grid, so that ratios of integrals share the rule's error.
    let mut n = Sums::new(m);
    let mut scratch = (vec![Sums::new(m)], [0.0; 2]);
    for task in -2..grid.rows.len() as isize {
        scratch.0[0] = Sums::new(m);
        add_row(grid, task, 0..m, 1, &nat_eval, natural, &mut scratch);
        n.add(&scratch.0[0]);
    }
    let natural_linear = n.finish(grid, sqm_norm);
    Measured {
        grid: grid.spec,
        per_source: sums.iter().map(|s| s.finish(grid, sqm_norm)).collect(),
        natural: natural_linear,
        fractions: SkyFractions {
            above_10_percent: fractions[0] * wa / TAU,
            above_100_percent: fractions[1] * wa / TAU,
        },
    }
}

/// Add one row of the grid (or the zenith, task −1, or the 60° ring, task −2) to `acc`.
fn add_row(
    grid: &Grid,
    task: isize,
    columns: std::ops::Range<usize>,
    sources: usize,
    eval: &(dyn Fn(Direction, &mut [f64]) + Sync),
    natural: &NaturalSky,
    acc: &mut (Vec<Sums>, [f64; 2]),
) {
    let mut values = vec![0.0; sources];
    if task == -1 {
        eval(Direction::from_degrees(0.0, 0.0), &mut values);
        for (s, v) in acc.0.iter_mut().zip(&values) {
            s.zenith += v;
        }
        return;
    }
    if task == -2 {
        for &a in &grid.azimuths {
            eval(dir(RING_ZENITH_DEG.to_radians(), a), &mut values);
            for (s, v) in acc.0.iter_mut().zip(&values) {
                s.ring += v;
            }
        }
        return;
    }
    let Some(&(z, w)) = grid.rows.get(task.unsigned_abs()) else {
        return;
    };
    let (sin_z, cos_z) = z.sin_cos();
    let in_band = z >= (90.0 - HORIZON_BAND_DEG).to_radians();
    let sqm = sqm_response(z);
    let cell = w * sin_z;
    for j in columns {
        let d = dir(z, grid.azimuths[j]);
        eval(d, &mut values);
        let mut total = 0.0;
        for (s, &v) in acc.0.iter_mut().zip(&values) {
            total += v;
            s.all_sky += cell * v;
            if in_band {
                s.band += cell * v;
            }
            s.horizontal += cell * cos_z * v;
            s.sqm += cell * sqm * v;
            s.vertical_columns[j] += cell * sin_z * v;
        }
        let nat = natural.luminance_cd_m2(d);
        if total >= 0.1 * nat {
            acc.1[0] += cell;
        }
        if total >= nat {
            acc.1[1] += cell;
        }
    }
}

fn dir(zenith_rad: f64, azimuth_rad: f64) -> Direction {
    Direction {
        zenith_rad,
        azimuth_rad,
    }
}

/// Each city's sky on its own, ready to be sampled in any direction. The fast method tabulates
/// each city once ([`FastSky::build_per_city`]: a table a city, no fields, as the report needs
/// each city's share), and a city in its faint band is held to its bound on the sum's tolerance
/// as in a render (each city alone held to its own would integrate most of them directly in most
/// directions: a real site's report took 230 s); the other methods evaluate every direction
/// (`Sky::eval` gives each city's share).
pub struct PerCity<'a> {
    sky: &'a Sky,
    method: &'a Method,
    tables: Option<FastSky>,
}

impl<'a> PerCity<'a> {
    /// The cities of `sky` under `method` (the fast method builds its tables here, once).
    pub fn new(sky: &'a Sky, method: &'a Method) -> Self {
        let tables = match method {
            Method::Fast(params) => Some(FastSky::build_per_city(sky, params)),
            _ => None,
        };
        PerCity {
            sky,
            method,
            tables,
        }
    }

    /// Each city's luminance (cd/m²) in `dir`, into `out`.
    pub fn eval(&self, dir: Direction, out: &mut [f64]) {
        match &self.tables {
            Some(tables) => {
                tables.luminance_per_city(dir, out);
            }
            None => {
                let e = self.sky.eval(dir, self.method);
                for (o, v) in out.iter_mut().zip(&e.per_city_cd_m2) {
                    *o = *v;
                }
            }
        }
    }

    /// Every indicator of each city on `grid`.
    pub fn measure(&self, grid: &Grid, natural: &NaturalSky) -> Measured {
        let eval = |d: Direction, out: &mut [f64]| self.eval(d, out);
        integrate(grid, self.sky.cities.len(), &eval, natural)
    }
}

/// Measure `sky`'s cities with `method` on `grid`, each city on its own ([`PerCity`]).
pub fn measure_sky(sky: &Sky, method: &Method, grid: &Grid, natural: &NaturalSky) -> Measured {
    PerCity::new(sky, method).measure(grid, natural)
}

/// The Bortle class (1 to 9) of a zenith reading in mag/arcsec². Bortle (2001, Sky & Telescope
/// 101(2):126) defines the classes by sights and by naked-eye limiting magnitude (7.6–8.0 for
/// class 1 down to 4.0 at best for 9), not by an SQM reading; every SQM table is a later,
/// secondary mapping, and they disagree by up to 0.3 mag. The bounds here, 21.99, 21.89, 21.69,
/// 20.49, 19.50, 18.94 and 18.38 (lower bounds of classes 1 to 7, class 8 below), are the "Sky
/// Mag." column of a widely copied Bortle chart, as reproduced at rogerivester.com (2023-10-19,
/// "What is the Bortle scale"; its origin, probably a light-pollution map's legend after the
/// first World Atlas's colour levels, was not traced). They are
/// not Wikipedia's: its "Bortle scale" article gives "approx. SQM" ranges of 21.7–22.0, 21.5–21.7,
/// 21.3–21.5 for classes 1–3 (its 2020 revision) or 21.76–22.0, 21.6–21.75, 21.3–21.6 (a later
/// one); by either, Kitt Peak's modelled 21.81 would be class 1, not 3 as here. The chart gives
/// classes 8 and 9 together below 18.38; 9 is given here below 17.80 (an unsourced split).
pub fn bortle_class(sqm_mag_arcsec2: f64) -> u8 {
    const LOWER_BOUNDS: [f64; 8] = [21.99, 21.89, 21.69, 20.49, 19.50, 18.94, 18.38, 17.80];
    LOWER_BOUNDS
        .iter()
        .position(|&b| sqm_mag_arcsec2 >= b)
        .map_or(9, |i| i as u8 + 1)
}

/// Naked-eye limiting magnitude at the zenith for a sky of `sky_mag_arcsec2` (V), K. Fisher's
/// NELM–sky-brightness relation (his "NELM to B calculator", linked from Unihedron's SQM pages;
/// a fit to Schaefer 1990, PASP 102:212): NELM = 7.93 − 5 log10(10^(4.316 − B/5) + 1). It gives
/// 6.62 for 22.0 and 6.39 for 21.5: a typical observer. Bortle's NELM ranges are for experienced
/// ones and run about a magnitude fainter (7.6–8.0 for class 1), so the two columns of a report
/// are not expected to agree by Bortle's own table.
pub(crate) fn naked_eye_limiting_magnitude(sky_mag_arcsec2: f64) -> f64 {
    7.93 - 5.0 * (10f64.powf(4.316 - sky_mag_arcsec2 / 5.0) + 1.0).log10()
}

/// π: a uniform sky of luminance L lights a horizontal surface with E = π L (the cosine law).
pub const UNIFORM_SKY_ILLUMINANCE_PER_LUMINANCE: f64 = PI;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scene::Scene;

    fn uniform(grid: &Grid, l: f64) -> Measured {
        let eval = move |_d: Direction, out: &mut [f64]| out[0] = l;
        integrate(grid, 1, &eval, &NaturalSky::for_scene(&Scene::default()))
    }

    #[test]
    fn a_uniform_sky_gives_horizontal_illuminance_pi_l_and_every_mean_l() {
        let l = 2.5e-4;
        let grid = Grid::new(GridSpec {
            zenith_nodes_per_panel: 6,
            azimuth_steps: 36,
        });
        let m = &uniform(&grid, l).per_source[0];
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        assert!(rel(m.horizontal_illuminance_lux, PI * l) < 1e-12);
        assert!(rel(m.all_sky_mean_cd_m2, l) < 1e-12);
        assert!(rel(m.horizon_10deg_mean_cd_m2, l) < 1e-12);
        assert!(rel(m.zenith_60_cd_m2, l) < 1e-12);
        assert!(rel(m.sqm_weighted_cd_m2, l) < 1e-12);
        assert_eq!(m.zenith_cd_m2, l);
        // A vertical surface sees half the sky, weighted by cos of the angle to its normal: πL/2.
        // The midpoint rule on max(0, cos) with its kink is second order: 36 steps give ~1e-3.
        let (ev, _) = m.max_vertical_illuminance();
        assert!(rel(ev, PI * l / 2.0) < 2e-3, "{ev}");
    }

    #[test]
    fn the_integrator_is_exact_for_a_field_of_cos_z() {
        // L = L0 cos z: E = 2π L0 ∫ cos² z sin z dz = 2π L0 / 3; the all-sky mean is L0 / 2.
        let grid = Grid::new(GridSpec {
            zenith_nodes_per_panel: 10,
            azimuth_steps: 8,
        });
        let eval = |d: Direction, out: &mut [f64]| out[0] = d.zenith_rad.cos();
        let m = integrate(&grid, 1, &eval, &NaturalSky::for_scene(&Scene::default()));
        let s = &m.per_source[0];
        let (e, mean) = (s.horizontal_illuminance_lux, s.all_sky_mean_cd_m2);
        assert!((e - TAU / 3.0).abs() < 1e-12, "{e}");
        assert!((mean - 0.5).abs() < 1e-12, "{mean}");
    }

    #[test]
    fn the_fractions_count_where_artificial_light_passes_the_natural() {
        let scene = Scene::default();
        let natural = NaturalSky::for_scene(&scene);
        let grid = Grid::new(GridSpec {
            zenith_nodes_per_panel: 8,
            azimuth_steps: 16,
        });
        // Artificial light 50 % of natural over the sky above 60° zenith distance, none elsewhere.
        let eval = |d: Direction, out: &mut [f64]| {
            out[0] = if d.zenith_rad < 60f64.to_radians() {
                0.5 * natural.luminance_cd_m2(d)
            } else {
                0.0
            }
        };
        let m = integrate(&grid, 1, &eval, &natural);
        // The cap z < 60° holds 1 − cos 60° = half the hemisphere's solid angle.
        assert!((m.fractions.above_10_percent - 0.5).abs() < 1e-12);
        assert_eq!(m.fractions.above_100_percent, 0.0);
    }

    fn small_grid() -> Grid {
        Grid::new(GridSpec {
            zenith_nodes_per_panel: 4,
            azimuth_steps: 48,
        })
    }

    fn measure(scene: &Scene) -> Measured {
        let method = Method::from_name("fast").unwrap_or(Method::Fast(Default::default()));
        let plan = crate::RenderPlan::for_method(scene, &crate::plan::Views::hemisphere(), &method);
        let sky = Sky::prepare(scene, &plan);
        measure_sky(&sky, &method, &small_grid(), &NaturalSky::for_scene(scene))
    }

    #[test]
    fn a_single_citys_share_is_the_whole_sky() {
        let scene = Scene {
            cities: vec![crate::City::point("only", 3.0, 8.0, 20000.0)],
            ..Scene::default()
        };
        let m = measure(&scene);
        assert_eq!(m.shares()[0].zenith_share, 1.0);
        assert_eq!(m.shares()[0].all_sky_share, 1.0);
        assert!(m.per_source[0].zenith_cd_m2 > 0.0);
    }

    #[test]
    fn city_shares_sum_to_one_and_the_zenith_matches_a_direct_evaluation() {
        let scene = Scene::default();
        let m = measure(&scene);
        let shares = m.shares();
        let sum: f64 = shares.iter().map(|s| s.all_sky_share).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        let sum: f64 = shares.iter().map(|s| s.zenith_share).sum();
        assert!((sum - 1.0).abs() < 1e-12);
        let reference = Method::from_name("reference").unwrap_or(Method::Fast(Default::default()));
        let sky = Sky::prepare(&scene, &crate::RenderPlan::fixed(&scene));
        let direct = sky.eval(Direction::from_degrees(0.0, 0.0), &reference);
        for (l, d) in m.per_source.iter().zip(&direct.per_city_cd_m2) {
            // The fast method's tolerance, 1 %.
            assert!(
                (l.zenith_cd_m2 / d - 1.0).abs() < 0.01,
                "{} {d}",
                l.zenith_cd_m2
            );
        }
    }

    #[test]
    fn bortle_class_and_nelm_follow_their_tables() {
        assert_eq!(bortle_class(22.0), 1);
        assert_eq!(bortle_class(21.7), 3);
        assert_eq!(bortle_class(21.0), 4);
        assert_eq!(bortle_class(19.0), 6);
        assert_eq!(bortle_class(16.0), 9);
        assert!(naked_eye_limiting_magnitude(22.0) > naked_eye_limiting_magnitude(20.0));
        assert!((naked_eye_limiting_magnitude(22.0) - 6.62).abs() < 0.01);
    }
}
