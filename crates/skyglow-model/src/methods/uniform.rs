//! The paper's uniform baseline: samples at a fixed spacing (D/20) from the start of the line of
//! sight, summed by the trapezoid rule.

use super::paper::range_end;
use super::{DiskRule, LineContext, PaperParams, UpperEnd};
use crate::integrand::LineFunction;
use crate::quadrature::Integral;

/// Settings of the uniform sampler.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct UniformParams {
    /// Number of samples along the line of sight (the paper: 30).
    pub samples: usize,
    /// Spacing as a fraction of the element's ground distance D (the paper: 1/20).
    pub spacing_fraction_of_distance: f64,
    /// Instead of that spacing, spread the samples evenly from u0 to this end (the paper sampler's
    /// range rule, with its 1000 km cap).
    pub spread_to: Option<UpperEnd>,
    /// Rule over extended cities.
    pub disk: DiskRule,
}

impl Default for UniformParams {
    fn default() -> Self {
        UniformParams {
            samples: 30,
            spacing_fraction_of_distance: 1.0 / 20.0,
            spread_to: None,
            disk: DiskRule::default(),
        }
    }
}

/// Trapezoid sum of `samples` values at spacing D·fraction from u0 (or spread to an end).
pub fn line_integral(
    integrand: &impl LineFunction,
    context: &LineContext,
    params: &UniformParams,
) -> Integral {
    let line = integrand.line();
    if !line.visible || params.samples < 2 {
        return Integral::default();
    }
    let n = params.samples;
    let step = match params.spread_to {
        None => context.position.distance_km.max(1e-6) * params.spacing_fraction_of_distance,
        Some(end) => {
            let paper = PaperParams {
                upper_end: end,
                ..PaperParams::default()
            };
            let u_end = range_end(integrand, context, &paper);
            if u_end <= line.start_km {
                return Integral::default();
            }
            (u_end - line.start_km) / (n - 1) as f64
        }
    };
    let mut sum = 0.0;
    for i in 0..n {
        let weight = if i == 0 || i == n - 1 { 0.5 } else { 1.0 };
        sum += weight * integrand.value(line.start_km + i as f64 * step);
    }
    Integral {
        value: sum * step,
        error: f64::NAN,
        evaluations: n as u64,
    }
}
