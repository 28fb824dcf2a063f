//! The integrand of the master integral (docs/model.md section 8) for one city element and one line of
//! sight, and the bound on its tail that lets every integrator stop at a known error.

use crate::atmosphere::{
    AerosolPhase, Coefficients, DOUBLE_SCATTERING_MOLECULAR_WEIGHT, RAYLEIGH_PHASE_MAX,
    rayleigh_phase,
};
use crate::emission::Emission;
use crate::extinction::{ColumnRule, curved_column_km, flat_column_km};
use crate::geometry::{Earth, ElementPosition, SightLine};

/// A point source has no size. So that a line of sight straight through one (an observer below a
/// city looking at it, or the exact horizon of a flat Earth) stays finite, the miss distance is
/// never taken below 1 mm. Any real city is far larger; see docs/hard-cases.md.
pub const MIN_MISS_DISTANCE_KM: f64 = 1.0e-6;

/// The same floor for the elements of a disk city, 1 nm. A disk's integral over its elements is
/// finite without any floor (docs/model.md 12.7), but a floor changes it: at the horizon from the
/// ground inside a disk the line of sight runs through the elements along its ground track, and
/// the elements it passes within the floor (out to ρ ≈ √(4 R floor) on a curved Earth) lose
/// about √floor of the sky: the 1 mm floor took 0.87 % off the hard scene's home town at the
/// horizon (0.6 % at 1e-4° above it); 1 nm takes 9e-6 (that change shrinks like √floor: 2.8e-4
/// at 1 μm). It stays far above the rounding of the miss distance (1e-16 of the element's
/// distance).
pub const DISK_ELEMENT_MIN_MISS_DISTANCE_KM: f64 = 1.0e-12;

/// Which terms of the model are computed: effects as data. A term that is off costs nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Optics {
    /// The city element's emission (for a disk city, the whole city's output: docs/model.md 9).
    pub emission: Emission,
    /// Scattering and extinction at the city's ground; aerosols off means zero aerosol terms.
    pub coefficients: Coefficients,
    /// The aerosol phase function.
    pub aerosol_phase: AerosolPhase,
    /// Whether the double-scattering factor DS is applied.
    pub double_scattering: bool,
    /// Flat or curved Earth.
    pub earth: Earth,
    /// How curved-Earth optical depths are integrated.
    pub column_rule: ColumnRule,
    /// On a flat Earth, the height (km above the city's ground) where the atmosphere ends.
    pub flat_top_km: f64,
    /// The floor under the line of sight's miss distance from the element, km:
    /// [`MIN_MISS_DISTANCE_KM`] for a point city, [`DISK_ELEMENT_MIN_MISS_DISTANCE_KM`] for a
    /// disk's elements.
    pub min_miss_distance_km: f64,
}

impl Optics {
    /// Whether the aerosol terms are present at all.
    #[inline]
    pub fn has_aerosols(&self) -> bool {
        self.coefficients.aerosol_extinction_per_km > 0.0
            || self.coefficients.aerosol_scattering_per_km > 0.0
    }

    /// Molecular and aerosol columns (km) of a straight path from height h0 at zenith angle ζ.
    #[inline]
    pub fn columns(&self, start_height_km: f64, length_km: f64, cos_zenith: f64) -> (f64, f64) {
        let c = &self.coefficients;
        let aerosols = self.has_aerosols();
        match self.earth {
            Earth::Flat => (
                flat_column_km(
                    c.molecular_scale_per_km,
                    start_height_km,
                    length_km,
                    cos_zenith,
                ),
                if aerosols {
                    flat_column_km(
                        c.aerosol_scale_per_km,
                        start_height_km,
                        length_km,
                        cos_zenith,
                    )
                } else {
                    0.0
                },
            ),
            Earth::Curved { sphere_radius_km } => (
                curved_column_km(
                    c.molecular_scale_per_km,
                    sphere_radius_km,
                    start_height_km,
                    length_km,
                    cos_zenith,
                    self.column_rule,
                ),
                if aerosols {
                    curved_column_km(
                        c.aerosol_scale_per_km,
                        sphere_radius_km,
                        start_height_km,
                        length_km,
                        cos_zenith,
                        self.column_rule,
                    )
                } else {
                    0.0
                },
            ),
        }
    }

    /// The point at distance u along `line` as every wavelength sees it (see [`PathPoint`]), or
    /// `None` where F(u) = 0 at every wavelength (before the start, past the end, no emission).
    #[inline]
    fn path_point(
        &self,
        line: &SightLine,
        end_km: f64,
        leg: Option<&ObserverLeg>,
        u: f64,
    ) -> Option<PathPoint> {
        if !line.visible || u < line.start_km || u > end_km {
            return None;
        }
        let p = line.at(u);
        let intensity = self.emission.intensity_cd(p.psi, p.cos_psi);
        if intensity <= 0.0 {
            return None;
        }
        let (m_xq, a_xq) = self.columns(0.0, p.s_km, p.cos_psi);
        let (m_qo, a_qo) = self.observer_columns(line, leg, u);
        let c = &self.coefficients;
        let aerosols = c.aerosol_scattering_per_km > 0.0;
        Some(PathPoint {
            intensity_over_s2: intensity / (p.s_km * p.s_km),
            molecular_xq_km: m_xq,
            aerosol_xq_km: a_xq,
            molecular_km: m_xq + m_qo,
            aerosol_km: a_xq + a_qo,
            molecular_density: (-c.molecular_scale_per_km * p.height_km).exp(),
            rayleigh_phase: rayleigh_phase(p.cos_omega),
            aerosol_density_phase: if aerosols {
                Some((
                    (-c.aerosol_scale_per_km * p.height_km).exp(),
                    self.aerosol_phase.value(p.omega),
                ))
            } else {
                None
            },
        })
    }

    /// The columns of the leg from the point at `u` along `line` back to the observer: from
    /// `leg` where one was made for this line's zenith angle and observer, else computed.
    #[inline]
    fn observer_columns(&self, line: &SightLine, leg: Option<&ObserverLeg>, u: f64) -> (f64, f64) {
        match leg {
            Some(leg) => leg.columns(u),
            None => self.columns(line.observer_height_km, u, line.cos_zenith),
        }
    }

    /// F at `point` with the coefficients `c` (this city's at one wavelength).
    #[inline]
    fn value_at(&self, point: &PathPoint, c: &Coefficients) -> f64 {
        let tau = optical_depth(c, point.molecular_km, point.aerosol_km);
        let ds = self.double_scattering_factor(c, point.molecular_xq_km, point.aerosol_xq_km);
        let mut scatter = c.molecular_per_km * point.molecular_density * point.rayleigh_phase;
        if let Some((density, phase)) = point.aerosol_density_phase {
            scatter += c.aerosol_scattering_per_km * density * phase;
        }
        point.intensity_over_s2 * (-tau).exp() * ds * scatter
    }

    /// Garstang's double-scattering factor DS = 1 + γ τ_m,XQ + τ_a,sca,XQ (docs/model.md 7.1), or 1 when off.
    #[inline]
    fn double_scattering_factor(
        &self,
        c: &Coefficients,
        molecular_km: f64,
        aerosol_km: f64,
    ) -> f64 {
        if !self.double_scattering {
            return 1.0;
        }
        1.0 + DOUBLE_SCATTERING_MOLECULAR_WEIGHT * c.molecular_per_km * molecular_km
            + c.aerosol_scattering_per_km * aerosol_km
    }
}

/// Optical depth (extinction) of a path with the given molecular and aerosol columns.
#[inline]
fn optical_depth(c: &Coefficients, molecular_km: f64, aerosol_km: f64) -> f64 {
    c.molecular_per_km * molecular_km + c.aerosol_extinction_per_km * aerosol_km
}

/// What F(u) at one point of a line of sight shares between wavelengths: the geometry, the
/// emission, both legs' columns, the densities' height profiles and the phase functions. Only
/// the coefficients differ (the scale heights and phase functions do not depend on λ), so a
/// colour render's wavelength nodes cost one of these and a few products each.
#[derive(Debug, Clone, Copy)]
struct PathPoint {
    /// I(ψ)/s², cd km⁻².
    intensity_over_s2: f64,
    /// Molecular and aerosol columns of the leg X→Q, km.
    molecular_xq_km: f64,
    aerosol_xq_km: f64,
    /// Molecular and aerosol columns of both legs, km.
    molecular_km: f64,
    aerosol_km: f64,
    /// exp(−c h) at Q, and P_R(ω).
    molecular_density: f64,
    rayleigh_phase: f64,
    /// exp(−a h) at Q and f(ω), where the aerosols scatter.
    aerosol_density_phase: Option<(f64, f64)>,
}

/// The integrand along one line of sight against one city element.
#[derive(Debug, Clone, Copy)]
pub struct LineIntegrand<'a> {
    /// The terms and the emission.
    pub optics: &'a Optics,
    /// The geometry of the line of sight against the element.
    pub line: SightLine,
    /// Where the line of sight leaves the atmosphere, km (infinite on a curved Earth).
    pub end_km: f64,
    /// The observer's leg of this line of sight, shared with the other elements seen along it
    /// (`None`: computed at each point).
    pub observer_leg: Option<&'a ObserverLeg>,
}

impl<'a> LineIntegrand<'a> {
    /// The integrand for the line of sight (zenith `zenith`, relative azimuth `beta`, radians) against
    /// an element at `position`.
    pub fn new(optics: &'a Optics, zenith: f64, beta: f64, position: ElementPosition) -> Self {
        let mut line = SightLine::new(zenith, beta, position, optics.earth);
        line.miss_distance_km = line.miss_distance_km.max(optics.min_miss_distance_km);
        let end_km = match optics.earth {
            Earth::Flat if line.cos_zenith > 0.0 => {
                ((optics.flat_top_km - line.observer_height_km) / line.cos_zenith)
                    .max(line.start_km)
            }
            _ => f64::INFINITY,
        };
        LineIntegrand {
            optics,
            line,
            end_km,
            observer_leg: None,
        }
    }

    /// This integrand with the observer's columns taken from `leg` (made by [`ObserverLeg::new`]
    /// for the same optics, zenith angle and observer height; `None` computes them).
    pub fn with_observer_leg(mut self, leg: Option<&'a ObserverLeg>) -> Self {
        debug_assert!(leg.is_none_or(|l| l.is_for(&self.line)));
        self.observer_leg = leg;
        self
    }

    /// F(u) = I(ψ)/s² · EF_XQ · EF_QO · DS · [β_m(h) P_R(ω) + β_a(h) f(ω)], in cd km⁻³, so that
    /// ∫ F du is a luminance in cd km⁻² (×1e-6 for cd/m²).
    #[inline]
    pub fn value(&self, u: f64) -> f64 {
        self.optics
            .path_point(&self.line, self.end_km, self.observer_leg, u)
            .map_or(0.0, |p| self.optics.value_at(&p, &self.optics.coefficients))
    }

    /// F(u) at several wavelengths at once: `out[n]` with the coefficients `lanes[n]` (this
    /// city's at a colour render's node n; their scale heights must be this optics' own). The
    /// geometry and the columns are computed once for all of them.
    #[inline]
    pub fn values(&self, u: f64, lanes: &[Coefficients], out: &mut [f64]) {
        match (self.optics).path_point(&self.line, self.end_km, self.observer_leg, u) {
            Some(p) => {
                for (o, c) in out.iter_mut().zip(lanes) {
                    *o = self.optics.value_at(&p, c);
                }
            }
            None => out.fill(0.0),
        }
    }

    /// An upper bound of ∫_U^∞ F(u) du, from s ≥ u − l, EF_XQ·DS ≤ 1, I ≤ I_max, heights and
    /// the Q→O optical depth non-decreasing in u, and f non-increasing in bound beyond ω(U).
    /// Infinite when U ≤ l (no bound from the triangle inequality yet).
    pub fn tail_bound(&self, upper_km: f64) -> f64 {
        let mut bound = [0.0];
        self.tail_bounds(
            upper_km,
            std::slice::from_ref(&self.optics.coefficients),
            &mut bound,
        );
        bound[0]
    }

    /// [`Self::tail_bound`] at several wavelengths at once (`lanes` as in [`Self::values`]).
    pub fn tail_bounds(&self, upper_km: f64, lanes: &[Coefficients], out: &mut [f64]) {
        let line = &self.line;
        if !line.visible || upper_km >= self.end_km {
            out.fill(0.0);
            return;
        }
        let gap = upper_km - line.element_distance_km;
        if gap <= 0.0 {
            out.fill(f64::INFINITY);
            return;
        }
        let o = self.optics;
        let s = &o.coefficients;
        let h = line.height_km(upper_km);
        let (m_qo, a_qo) = o.observer_columns(line, self.observer_leg, upper_km);
        let omega = line
            .miss_distance_km
            .atan2(line.closest_approach_km - upper_km);
        let molecular = (-s.molecular_scale_per_km * h).exp() * RAYLEIGH_PHASE_MAX;
        let aerosol = (-s.aerosol_scale_per_km * h).exp() * o.aerosol_phase.sup_beyond(omega);
        for (bound, c) in out.iter_mut().zip(lanes) {
            let transmission = (-optical_depth(c, m_qo, a_qo)).exp();
            let scatter_max =
                c.molecular_per_km * molecular + c.aerosol_scattering_per_km * aerosol;
            *bound = o.emission.max_intensity_cd() * transmission * scatter_max / gap;
        }
    }

    /// Where the integrand is not smooth or changes scale, in increasing order from u0: the start,
    /// the crossing of the element's horizon plane, the phase-function kinks, the closest approach u* (which is also where ω = 90°), the points
    /// where the line of sight reaches the aerosol and molecular scale heights, and the end of the
    /// atmosphere when it is finite (a flat Earth).
    pub fn breakpoints(&self) -> Vec<f64> {
        let line = &self.line;
        let start = line.start_km;
        let mut points = vec![start];
        let end = self.end_km;
        let mut push = |u: f64| {
            if u.is_finite() && u > start && u < end {
                points.push(u);
            }
        };
        push(line.closest_approach_km);
        // Where Q crosses the element's horizon plane (s cos ψ = 0, linear in u): the light switches
        // on or off there, a step that a fixed rule cannot resolve inside a panel.
        if line.rise_per_km != 0.0 {
            push(-line.plane_height_km / line.rise_per_km);
        }
        for kink in self.optics.aerosol_phase.kinks_rad() {
            push(line.distance_at_scattering_angle(kink));
        }
        let c = &self.optics.coefficients;
        if line.cos_zenith > 1e-3 {
            for scale in [1.0 / c.aerosol_scale_per_km, 1.0 / c.molecular_scale_per_km] {
                let rise = scale - line.observer_height_km;
                if rise > 0.0 {
                    push(rise / line.cos_zenith);
                }
            }
        }
        if end.is_finite() {
            points.push(end);
        }
        points.sort_by(f64::total_cmp);
        points.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-9));
        points
    }

    /// [`Self::breakpoints`] with a geometric ladder added from the start (a step of 0.1 km or a
    /// tenth of the distance to the element, growing by `ratio`) up to `upper_km`: an adaptive rule started on
    /// one long panel can miss a feature that all its first nodes step over (a near-horizontal line
    /// of sight is thousands of km long, its light comes from the first tens).
    pub fn breakpoints_with_ladder(&self, upper_km: f64, ratio: f64) -> Vec<f64> {
        let mut points = self.breakpoints();
        let start = self.line.start_km;
        let mut step = (0.1 * self.line.element_distance_km).clamp(1e-4, 0.1);
        while start + step < upper_km {
            points.push(start + step);
            step *= ratio.max(1.1);
        }
        if upper_km.is_finite() {
            points.push(upper_km);
        }
        points.retain(|&u| u <= upper_km);
        points.sort_by(f64::total_cmp);
        points.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs().max(1e-9));
        points
    }
}

/// The molecular and aerosol columns of the observer's leg Q→O of one line of sight, as functions
/// of the distance u along it, on a curved Earth: one Chebyshev series a panel of u.
///
/// Why: that leg depends on the observer's height above the elements' ground and the zenith angle
/// only, not on the element, so every element of a disk seen along one line of sight, and every
/// element of a kernel row, has the same one. Computed at each point it was half of every
/// evaluation's columns (two curved columns of the four, the most of an evaluation's time); a
/// panel's series is a few dozen multiplications. The columns are analytic in u (their
/// derivative is the density at height h(u), with branch points a sphere's radius away), so a
/// series of degree [`ObserverLeg::DEGREE`] holds them to [`ObserverLeg::TOLERANCE`] relative on
/// panels that are halved until it does; beyond the height where the curved column stops
/// (`ColumnRule::max_efolds`) they are constant.
#[derive(Debug, Clone, PartialEq)]
pub struct ObserverLeg {
    /// cos z and the observer's height A (km) it was made for.
    cos_zenith: f64,
    observer_height_km: f64,
    /// The panels' lower ends in u, km, increasing (the first is 0); each ends where the next
    /// starts, the last at `saturated_from_km`.
    panel_starts_km: Vec<f64>,
    /// Each panel's Chebyshev coefficients, molecular then aerosol.
    coefficients: Vec<[[f64; ObserverLeg::DEGREE + 1]; 2]>,
    /// Where the columns stop changing, km, and their values from there on.
    saturated_from_km: f64,
    saturated: (f64, f64),
}

impl ObserverLeg {
    /// The degree of each panel's series.
    pub const DEGREE: usize = 16;
    /// A panel is accepted when its last two coefficients are below this fraction of its
    /// largest column (the curved column itself is accurate to about 1e-12, which is the floor
    /// of what a series of its values can show).
    pub const TOLERANCE: f64 = 1e-11;
    /// Panels are not halved below this length, km.
    const MIN_PANEL_KM: f64 = 1e-6;

    /// The leg of lines of sight at `zenith` (radians) from an observer `observer_height_km`
    /// above the elements' ground of `optics`; `None` on a flat Earth (there the columns are one
    /// closed form each, cheaper than a series).
    pub fn new(optics: &Optics, observer_height_km: f64, zenith: f64) -> Option<ObserverLeg> {
        let Earth::Curved { sphere_radius_km } = optics.earth else {
            return None;
        };
        let cos_zenith = zenith.cos();
        let columns = |u: f64| optics.columns(observer_height_km, u, cos_zenith);
        let saturated_from_km = Self::saturation_km(
            optics,
            sphere_radius_km + observer_height_km,
            cos_zenith.clamp(0.0, 1.0),
        );
        let mut leg = ObserverLeg {
            cos_zenith,
            observer_height_km,
            panel_starts_km: Vec::new(),
            coefficients: Vec::new(),
            saturated_from_km,
            saturated: columns(saturated_from_km),
        };
        // First panels growing geometrically from 1 km (or the whole range, if shorter); each is
        // halved until its series converges.
        let mut lower = 0.0;
        let mut upper = saturated_from_km.min(1.0);
        while lower < saturated_from_km {
            leg.fit(&columns, lower, upper);
            lower = upper;
            upper = (2.0 * upper).min(saturated_from_km);
        }
        Some(leg)
    }

    /// Where the curved columns from radius `r0` at cos ζ = `mu` stop changing: the molecules'
    /// (the gentler scale) `max_efolds` e-folds up, km along the line.
    fn saturation_km(optics: &Optics, r0: f64, mu: f64) -> f64 {
        let c = &optics.coefficients;
        let scale = c.molecular_scale_per_km.min(if optics.has_aerosols() {
            c.aerosol_scale_per_km
        } else {
            f64::INFINITY
        });
        let rise = optics.column_rule.max_efolds / scale;
        // u with |O + u v| − r0 = rise: u² + 2 u r0 μ − (rise² + 2 rise r0) = 0, its positive root
        // written without cancellation.
        let q = rise * rise + 2.0 * rise * r0;
        q / (r0 * mu + (r0 * r0 * mu * mu + q).sqrt())
    }

    /// Fits [lower, upper], halving it until its series converges.
    fn fit(&mut self, columns: &impl Fn(f64) -> (f64, f64), lower: f64, upper: f64) {
        const N: usize = ObserverLeg::DEGREE + 1;
        let (mid, half) = (0.5 * (upper + lower), 0.5 * (upper - lower));
        // The columns at the Chebyshev points of the first kind, molecular then aerosol.
        let mut values = [[0.0; N]; 2];
        let [molecular, aerosol] = &mut values;
        for (j, (m, a)) in molecular.iter_mut().zip(aerosol.iter_mut()).enumerate() {
            let x = (std::f64::consts::PI * (j as f64 + 0.5) / N as f64).cos();
            (*m, *a) = columns(mid + half * x);
        }
        let mut coefficients = [[0.0; N]; 2];
        for (c, v) in coefficients.iter_mut().zip(&values) {
            for (k, ck) in c.iter_mut().enumerate() {
                let sum: f64 = (0..N)
                    .map(|j| {
                        v[j] * (std::f64::consts::PI * k as f64 * (j as f64 + 0.5) / N as f64).cos()
                    })
                    .sum();
                *ck = 2.0 * sum / N as f64;
            }
            c[0] *= 0.5;
        }
        let converged = coefficients.iter().zip(&values).all(|(c, v)| {
            let largest = v.iter().fold(0.0f64, |a, &b| a.max(b.abs()));
            c[N - 1].abs() + c[N - 2].abs() <= Self::TOLERANCE * largest
        });
        if converged || upper - lower <= Self::MIN_PANEL_KM {
            self.panel_starts_km.push(lower);
            self.coefficients.push(coefficients);
        } else {
            self.fit(columns, lower, mid);
            self.fit(columns, mid, upper);
        }
    }

    /// Whether this leg was made for `line`'s zenith angle and observer.
    pub fn is_for(&self, line: &SightLine) -> bool {
        self.cos_zenith == line.cos_zenith && self.observer_height_km == line.observer_height_km
    }

    /// The panels of the series (their number: what a leg costs to make and to search).
    pub fn panels(&self) -> usize {
        self.panel_starts_km.len()
    }

    /// The molecular and aerosol columns (km) from distance `u` (km) along the line back to the
    /// observer.
    #[inline]
    pub fn columns(&self, u: f64) -> (f64, f64) {
        if u >= self.saturated_from_km {
            return self.saturated;
        }
        if u <= 0.0 {
            return (0.0, 0.0);
        }
        let i = self
            .panel_starts_km
            .partition_point(|&start| start <= u)
            .saturating_sub(1);
        let lower = self.panel_starts_km[i];
        let upper = (self.panel_starts_km.get(i + 1)).map_or(self.saturated_from_km, |&next| next);
        let x = (2.0 * u - lower - upper) / (upper - lower);
        let [m, a] = &self.coefficients[i];
        (clenshaw(m, x), clenshaw(a, x))
    }
}

/// Σ c_k T_k(x) by Clenshaw's recurrence.
#[inline]
fn clenshaw(c: &[f64], x: f64) -> f64 {
    let (mut b1, mut b2) = (0.0, 0.0);
    for &ck in c.iter().skip(1).rev() {
        let b0 = 2.0 * x * b1 - b2 + ck;
        b2 = b1;
        b1 = b0;
    }
    x * b1 - b2 + c[0]
}

/// What the line integrators need of an integrand along a line of sight. The model's integrand is
/// [`LineIntegrand`]; tests implement it for closed-form integrands to check the integrators.
pub trait LineFunction {
    /// The line of sight (its start, closest approach and miss distance).
    fn line(&self) -> &SightLine;
    /// Where the integrand ends (infinite when the tail must be bounded instead).
    fn end_km(&self) -> f64;
    /// The integrand at distance u.
    fn value(&self, u: f64) -> f64;
    /// Increasing breakpoints from the start (and the end when finite).
    fn breakpoints(&self) -> Vec<f64>;
    /// The breakpoints with a geometric ladder up to `upper_km` (see [`LineIntegrand::breakpoints_with_ladder`]).
    fn breakpoints_with_ladder(&self, upper_km: f64, _ratio: f64) -> Vec<f64> {
        let mut points = self.breakpoints();
        points.retain(|&u| u <= upper_km);
        if upper_km.is_finite() && points.last().is_none_or(|&l| l < upper_km) {
            points.push(upper_km);
        }
        points
    }
    /// An upper bound of the integral from `upper_km` to the end.
    fn tail_bound(&self, upper_km: f64) -> f64;
}

impl LineFunction for LineIntegrand<'_> {
    fn line(&self) -> &SightLine {
        &self.line
    }
    fn end_km(&self) -> f64 {
        self.end_km
    }
    #[inline]
    fn value(&self, u: f64) -> f64 {
        LineIntegrand::value(self, u)
    }
    fn breakpoints(&self) -> Vec<f64> {
        LineIntegrand::breakpoints(self)
    }
    fn breakpoints_with_ladder(&self, upper_km: f64, ratio: f64) -> Vec<f64> {
        LineIntegrand::breakpoints_with_ladder(self, upper_km, ratio)
    }
    fn tail_bound(&self, upper_km: f64) -> f64 {
        LineIntegrand::tail_bound(self, upper_km)
    }
}
