//! The report panel's data: core's [`Report`] of the scene (the numbers `skyglow report` prints,
//! from the same function), computed on a thread of its own once the sky on screen has converged,
//! and laid out as rows with their units. Nothing here computes an indicator.

use skyglow_core::Scene;
use skyglow_core::products::indicators::GridSpec;
use skyglow_core::products::report::{Report, Unit, measure};
use skyglow_model::methods::{FastParams, Method};
use std::sync::mpsc::{Receiver, TryRecvError, channel};
use std::time::{Duration, Instant};

/// The method a report is measured with: the window's, except the reference (too slow for the
/// report's tens of thousands of directions), for which the fast method at the scene's tolerance.
pub fn report_method(method: &Method, scene: &Scene) -> Method {
    match method {
        Method::Reference(_) => Method::Fast(FastParams {
            tolerance: scene.render.tolerance,
        }),
        other => other.clone(),
    }
}

/// A report being computed on another thread.
pub struct ReportRun {
    /// The scene revision it is of.
    pub revision: u64,
    result: Receiver<Result<Report, String>>,
    started: Instant,
}

impl ReportRun {
    /// Start measuring `scene` with `method` on `grid` (the report's own grid in the window).
    pub fn start(
        scene: Scene,
        method: Method,
        grid: GridSpec,
        revision: u64,
    ) -> Result<ReportRun, String> {
        let (tx, rx) = channel();
        std::thread::Builder::new()
            .name("skyglow-report".into())
            .spawn(move || {
                let report = measure(&scene, &method, grid).map(|m| Report::new(&m, None));
                let _ = tx.send(report);
            })
            .map_err(|e| format!("cannot start the report's thread: {e}"))?;
        Ok(ReportRun {
            revision,
            result: rx,
            started: Instant::now(),
        })
    }

    /// The time it has taken so far.
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }

    /// The report once it is ready.
    pub fn poll(&self) -> Option<Result<Report, String>> {
        match self.result.try_recv() {
            Ok(r) => Some(r),
            Err(TryRecvError::Empty) => None,
            Err(TryRecvError::Disconnected) => {
                Some(Err("the report's thread stopped without finishing".into()))
            }
        }
    }

    /// Wait for the report (tests).
    pub fn wait(self) -> Result<Report, String> {
        self.result
            .recv()
            .unwrap_or_else(|_| Err("the report's thread stopped".into()))
    }
}

/// One indicator's row of the panel, formatted.
#[derive(Debug, Clone, PartialEq)]
pub struct IndicatorRow {
    /// What it is.
    pub label: &'static str,
    /// The artificial light's value, with its unit.
    pub artificial: String,
    /// The natural sky's value, with its unit.
    pub natural: String,
    /// Artificial over natural.
    pub ratio: String,
    /// The total in mag/arcsec² (luminances; empty for illuminances).
    pub total_mag: String,
    /// The quadrature error of the artificial value, with its unit.
    pub quadrature_error: String,
}

/// A value with its unit, in the panel's form.
fn with_unit(value: f64, unit: Unit) -> String {
    format!("{value:.3e} {}", unit.symbol())
}

/// The rows of the six indicators with a unit (the luminances and the illuminances).
pub fn indicator_rows(r: &Report) -> Vec<IndicatorRow> {
    r.indicators()
        .map(|i| IndicatorRow {
            label: i.label,
            artificial: with_unit(i.artificial, i.unit),
            natural: with_unit(i.natural, i.unit),
            ratio: format!("{:.3}", i.ratio_to_natural()),
            total_mag: i
                .total_mag_arcsec2()
                .map_or(String::new(), |m| format!("{m:.2} mag/arcsec²")),
            quadrature_error: with_unit(i.quadrature_error, i.unit),
        })
        .collect()
}

/// The lines below the table: (what, value with its unit).
pub fn summary_lines(r: &Report) -> Vec<(&'static str, String)> {
    let mut lines = vec![
        (
            "SQM-L at the zenith",
            format!("{:.2} mag/arcsec²", r.sqm_zenith_mag_arcsec2),
        ),
        ("Bortle class", r.bortle_class.to_string()),
        ("naked-eye limit (NELM)", format!("{:.2} mag", r.nelm_mag)),
        (
            "vertical surface faces",
            format!("azimuth {:.0}°", r.max_vertical_facing_deg),
        ),
        (
            "natural sky at the zenith",
            format!("{:.1} µcd/m²", r.natural.zenith_cd_m2 * 1e6),
        ),
    ];
    if let Some(f) = &r.fractions {
        lines.push((
            "sky ≥ 10 % above natural",
            format!("{:.1} % of the hemisphere", 100.0 * f.above_10_percent),
        ));
        lines.push((
            "sky ≥ 100 % above natural",
            format!("{:.1} % of the hemisphere", 100.0 * f.above_100_percent),
        ));
    }
    lines
}

/// The cities' shares: (name, zenith share, all-sky share), in per cent.
pub fn share_rows(r: &Report) -> Vec<(String, String, String)> {
    r.cities
        .iter()
        .map(|c| {
            (
                c.name.clone(),
                format!("{:.1} %", 100.0 * c.zenith_share),
                format!("{:.1} %", 100.0 * c.all_sky_share),
            )
        })
        .collect()
}
