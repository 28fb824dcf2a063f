//! The methods for the line-of-sight integral, chosen by name: `reference` (the ground truth),
//! `paper` (the paper's adaptive sampler), `uniform` (the paper's baseline) and `fast` (this
//! project's tabulated method). Each reports how many integrand evaluations it used.

pub mod fast;
pub mod paper;
pub mod reference;
pub mod uniform;

pub use fast::FastParams;
pub use paper::{PaperParams, UpperEnd};
pub use reference::ReferenceParams;
pub use uniform::UniformParams;

use crate::geometry::ElementPosition;
use crate::integrand::LineFunction;
use crate::quadrature::Integral;

/// How extended (disk) cities are integrated by the sampling methods (`paper`, `uniform`, `fast`):
/// a fixed Gauss–Legendre rule over the disk in observer-centred polar coordinates, split at the
/// azimuth of the line of sight. The reference integrates the disk adaptively instead.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DiskRule {
    /// Gauss–Legendre points across the disk in azimuth (per piece between breakpoints).
    pub azimuth_nodes: usize,
    /// Gauss–Legendre points along each radius or chord.
    pub radial_nodes: usize,
}

impl Default for DiskRule {
    fn default() -> Self {
        DiskRule {
            azimuth_nodes: 12,
            radial_nodes: 8,
        }
    }
}

/// A method and its settings.
#[derive(Debug, Clone, PartialEq)]
pub enum Method {
    /// Adaptive Gauss–Kronrod with breakpoints and a bounded tail: the ground truth.
    Reference(ReferenceParams),
    /// The paper's adaptive sampler (D/4 intervals, the midpoint test, the horizon rule, trapezoids).
    Paper(PaperParams),
    /// The paper's uniform baseline (spacing D/20, 30 samples).
    Uniform(UniformParams),
    /// Tables of each city's sky in warped coordinates, interpolated; exact near each city.
    Fast(FastParams),
}

/// The names accepted by [`Method::from_name`].
pub const METHOD_NAMES: [&str; 4] = ["reference", "paper", "uniform", "fast"];

impl Method {
    /// The method called `name` with its default settings.
    pub fn from_name(name: &str) -> Option<Method> {
        match name {
            "reference" => Some(Method::Reference(ReferenceParams::default())),
            "paper" => Some(Method::Paper(PaperParams::default())),
            "uniform" => Some(Method::Uniform(UniformParams::default())),
            "fast" => Some(Method::Fast(FastParams::default())),
            _ => None,
        }
    }

    /// The method's name.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Reference(_) => "reference",
            Method::Paper(_) => "paper",
            Method::Uniform(_) => "uniform",
            Method::Fast(_) => "fast",
        }
    }

    /// The method and its settings in one line, for file attributes and reports.
    pub fn describe(&self) -> String {
        match self {
            Method::Reference(p) => format!("reference (rel_tol {:e})", p.rel_tol),
            Method::Paper(p) => p.describe(),
            Method::Uniform(p) => match p.spread_to {
                None => format!(
                    "uniform ({} samples, spacing D/{})",
                    p.samples,
                    1.0 / p.spacing_fraction_of_distance
                ),
                Some(UpperEnd::HeightKm(h)) => {
                    format!("uniform ({} samples to h = {h} km)", p.samples)
                }
                Some(UpperEnd::DistanceMultiple(m)) => {
                    format!("uniform ({} samples to {m} D)", p.samples)
                }
            },
            Method::Fast(p) => format!("fast (tolerance {})", p.tolerance),
        }
    }

    /// The disk rule of a sampling method (the reference has none: it is adaptive).
    pub fn disk_rule(&self) -> DiskRule {
        match self {
            Method::Reference(_) => DiskRule::default(),
            Method::Paper(p) => p.disk,
            Method::Uniform(p) => p.disk,
            Method::Fast(p) => p.disk_rule(),
        }
    }
}

/// The direction and the element that a line integral is taken for, as the samplers need them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LineContext {
    /// Zenith angle of the line of sight, radians.
    pub zenith: f64,
    /// Azimuth of the line of sight relative to the element, radians in [−π, π].
    pub beta: f64,
    /// The element's position.
    pub position: ElementPosition,
}

/// One line integral with a per-direction method (`reference`, `paper` or `uniform`).
pub fn line_integral(
    method: &Method,
    integrand: &impl LineFunction,
    context: &LineContext,
) -> Integral {
    match method {
        Method::Reference(p) => reference::line_integral(integrand, p.rel_tol),
        Method::Paper(p) => paper::line_integral(integrand, context, p),
        Method::Uniform(p) => uniform::line_integral(integrand, context, p),
        Method::Fast(p) => fast::direct_line_integral(integrand, p.rule()),
    }
}
