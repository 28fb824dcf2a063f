//! The paper's adaptive sampler (Ishikawa & Dobashi, section 4; `docs` of the project restate it):
//!
//! 1. cut the range into equal intervals of length D/4 and sample every interval end;
//! 2. sample each interval's midpoint; if it is `threshold` (30 %) or more above the linear
//!    interpolation of the ends, split the interval in two and repeat on the halves;
//!    a midpoint that does not split is still one of "the resulting samples": by default (the
//!    paper at its strongest) it is integrated with its ends as two trapezoids, and
//!    `midpoint_kept: false` is the literal reading that keeps the ends' trapezoid only;
//! 3. when z > 87° and |β| < 2°, split the interval near the city (the one holding the closest
//!    approach u*) while it is still D/8 or longer, whatever the midpoint test says;
//! 4. sum the samples with the trapezoid rule.
//!
//! Where the paper is silent, choices of ours, each a parameter: the upper end of the range (by
//! default where the line of sight reaches 60 km of height, as docs/model.md 11.2's reference does, at
//! most 1000 km), the maximum refinement depth (12 halvings), and a cap on the number of initial
//! intervals (for elements very close to the observer, where D/4 would give millions).

use super::{DiskRule, LineContext};
use crate::integrand::LineFunction;
use crate::quadrature::Integral;

/// Where the paper's range ends (the paper does not say).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum UpperEnd {
    /// Where the line of sight reaches this height above the city's ground, km (capped by the
    /// sampler's `max_path_km`).
    HeightKm(f64),
    /// At this multiple of the ground distance D (1.45 D is the range of the 30-sample baseline).
    DistanceMultiple(f64),
}

/// Settings of the paper's sampler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PaperParams {
    /// Split when the midpoint is this fraction or more above the interpolation (the paper: 0.30).
    pub threshold: f64,
    /// Apply the forced refinement near the horizon towards the city (the paper: on).
    pub horizon_rule: bool,
    /// Zenith angle above which the horizon rule applies, degrees (the paper: 87).
    pub horizon_zenith_deg: f64,
    /// |β| below which the horizon rule applies, degrees (the paper: 2).
    pub horizon_beta_deg: f64,
    /// Initial interval length as a fraction of D (the paper: 1/4).
    pub interval_fraction_of_distance: f64,
    /// Maximum number of halvings of an initial interval (the paper does not say).
    pub max_depth: u32,
    /// Where the range ends (the paper does not say).
    pub upper_end: UpperEnd,
    /// Longest line of sight followed, km.
    pub max_path_km: f64,
    /// Most initial intervals per line (the paper does not say; matters only for D ≪ 1 km).
    pub max_initial_intervals: usize,
    /// Integrate the midpoint of an interval that does not split (two trapezoids) rather than
    /// only its ends (one): the paper's samples at their strongest use (default true).
    pub midpoint_kept: bool,
    /// Rule over extended cities (the paper has point cities only).
    pub disk: DiskRule,
}

impl Default for PaperParams {
    fn default() -> Self {
        PaperParams {
            threshold: 0.30,
            horizon_rule: true,
            horizon_zenith_deg: 87.0,
            horizon_beta_deg: 2.0,
            interval_fraction_of_distance: 0.25,
            max_depth: 12,
            upper_end: UpperEnd::HeightKm(60.0),
            max_path_km: 1000.0,
            max_initial_intervals: 4096,
            midpoint_kept: true,
            disk: DiskRule::default(),
        }
    }
}

impl PaperParams {
    /// One line naming the settings.
    pub fn describe(&self) -> String {
        let end = match self.upper_end {
            UpperEnd::HeightKm(h) => format!("to h = {h} km"),
            UpperEnd::DistanceMultiple(m) => format!("to {m} D"),
        };
        format!(
            "paper (threshold {:.0}%, horizon rule {}, D/{} intervals, {end}, depth ≤ {}, {})",
            100.0 * self.threshold,
            if self.horizon_rule { "on" } else { "off" },
            1.0 / self.interval_fraction_of_distance,
            self.max_depth,
            if self.midpoint_kept {
                "unsplit midpoints kept"
            } else {
                "unsplit midpoints dropped"
            }
        )
    }
}

/// The end of the range for this line.
pub(crate) fn range_end(
    integrand: &impl LineFunction,
    context: &LineContext,
    params: &PaperParams,
) -> f64 {
    let line = integrand.line();
    let end = match params.upper_end {
        UpperEnd::DistanceMultiple(m) => m * context.position.distance_km,
        UpperEnd::HeightKm(h) => {
            let a = line.observer_height_km;
            let cz = line.cos_zenith;
            match line.sphere_radius_km {
                None if cz > 0.0 => (h - a) / cz,
                None => f64::INFINITY,
                Some(r) => {
                    // |O + u v| = R + h: u² + 2u(R+A) cos z − [(R+h)² − (R+A)²] = 0.
                    let ra = r + a;
                    let rhs = (h - a) * (2.0 * r + h + a);
                    if rhs <= 0.0 {
                        0.0
                    } else {
                        rhs / (ra * cz + (ra * ra * cz * cz + rhs).sqrt())
                    }
                }
            }
        }
    };
    end.min(params.max_path_km)
}

struct Sampler<'a, F: LineFunction> {
    integrand: &'a F,
    params: &'a PaperParams,
    /// The horizon rule is active for this line, forcing splits down to this length near u*.
    forced_min_length: Option<f64>,
    closest: f64,
    evaluations: u64,
}

impl<F: LineFunction> Sampler<'_, F> {
    fn eval(&mut self, u: f64) -> f64 {
        self.evaluations += 1;
        self.integrand.value(u)
    }

    fn near_city(&self, a: f64, b: f64) -> bool {
        a <= self.closest && self.closest <= b
    }

    /// Trapezoid integral of [a, b] after refinement; fa, fb are the sampled end values.
    fn interval(&mut self, a: f64, b: f64, fa: f64, fb: f64, depth: u32) -> f64 {
        let trapezoid = 0.5 * (b - a) * (fa + fb);
        if depth >= self.params.max_depth {
            return trapezoid;
        }
        let forced = self
            .forced_min_length
            .is_some_and(|min| b - a >= min && self.near_city(a, b));
        let mid = 0.5 * (a + b);
        let fm = self.eval(mid);
        let interpolation = 0.5 * (fa + fb);
        let test = fm > 0.0 && fm - interpolation >= self.params.threshold * interpolation;
        if forced || test {
            self.interval(a, mid, fa, fm, depth + 1) + self.interval(mid, b, fm, fb, depth + 1)
        } else if self.params.midpoint_kept {
            // The midpoint is a sample like any other: two trapezoids.
            0.25 * (b - a) * (fa + 2.0 * fm + fb)
        } else {
            // The literal reading: the midpoint was looked at, the ends' trapezoid is kept.
            trapezoid
        }
    }
}

/// The paper's adaptive sampler on one line of sight.
pub fn line_integral(
    integrand: &impl LineFunction,
    context: &LineContext,
    params: &PaperParams,
) -> Integral {
    let line = integrand.line();
    if !line.visible {
        return Integral::default();
    }
    let start = line.start_km;
    let end = range_end(integrand, context, params);
    if end.partial_cmp(&start) != Some(std::cmp::Ordering::Greater) {
        return Integral::default();
    }
    let d = context.position.distance_km.max(1e-6);
    let nominal = d * params.interval_fraction_of_distance;
    let count = (((end - start) / nominal).ceil() as usize).clamp(1, params.max_initial_intervals);
    let step = (end - start) / count as f64;
    let horizon = params.horizon_rule
        && context.zenith.to_degrees() > params.horizon_zenith_deg
        && context.beta.to_degrees().abs() < params.horizon_beta_deg;
    let mut sampler = Sampler {
        integrand,
        params,
        forced_min_length: horizon.then_some(0.5 * nominal),
        closest: line.closest_approach_km,
        evaluations: 0,
    };
    let mut total = 0.0;
    let mut a = start;
    let mut fa = sampler.eval(a);
    for i in 1..=count {
        let b = if i == count {
            end
        } else {
            start + i as f64 * step
        };
        let fb = sampler.eval(b);
        total += sampler.interval(a, b, fa, fb, 0);
        a = b;
        fa = fb;
    }
    Integral {
        value: total,
        error: f64::NAN,
        evaluations: sampler.evaluations,
    }
}
