//! Shared by the GPU test binaries: the context (or a loud skip), and error statistics.
#![allow(dead_code)]

use skyglow_gpu::GpuContext;
use std::io::Write as _;

/// Say loudly that a test skipped, past the test harness's capture of `eprintln!` (which would
/// hide it for a passing test): a `SKIPPED:` line per test on the process's own stderr, and the
/// reason and the remedy once per test binary.
pub fn skipped(what: &str, why: &str) {
    static ONCE: std::sync::Once = std::sync::Once::new();
    let test = std::thread::current()
        .name()
        .unwrap_or("a GPU test")
        .to_string();
    let mut err = std::io::stderr().lock();
    ONCE.call_once(|| {
        let _ = writeln!(
            err,
            "SKIPPED: the GPU tests below: {what}: {why}\n\
             SKIPPED: install mesa-vulkan-drivers libvulkan1 for lavapipe, or set \
             SKYGLOW_REQUIRE_GPU=1 to make this a failure"
        );
    });
    let _ = writeln!(err, "SKIPPED: {test}: {what}");
}

/// Whether CI asked for the GPU tests to fail rather than skip (`SKYGLOW_REQUIRE_GPU=1`).
pub fn gpu_required() -> bool {
    std::env::var("SKYGLOW_REQUIRE_GPU").is_ok_and(|v| v == "1")
}

/// The process-wide GPU context, or `None` with a loud `SKIPPED:` line when there is no usable
/// adapter (none at all, or only an OpenGL one, which the context refuses). With
/// `SKYGLOW_REQUIRE_GPU=1` (CI), a missing adapter fails the test instead.
pub fn gpu() -> Option<&'static GpuContext> {
    match GpuContext::global() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if gpu_required() {
                panic!("SKYGLOW_REQUIRE_GPU=1 but there is no usable GPU adapter: {e}");
            }
            skipped("no usable GPU adapter", &e.to_string());
            None
        }
    }
}

/// Relative error of `got` against `want`, with `floor` as the smallest denominator.
pub fn rel(got: f64, want: f64, floor: f64) -> f64 {
    let e = (got - want).abs() / want.abs().max(floor);
    if e.is_nan() { f64::INFINITY } else { e }
}

/// Error statistics of one table of cases.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// What was compared.
    pub name: String,
    /// The relative errors, with a description of each case.
    pub errors: Vec<(f64, String)>,
}

impl Table {
    pub fn new(name: &str) -> Self {
        Table {
            name: name.to_string(),
            errors: Vec::new(),
        }
    }

    pub fn push(&mut self, e: f64, case: impl FnOnce() -> String) {
        // Only the worst cases keep their description.
        let keep = self.errors.is_empty() || e >= self.max();
        self.errors
            .push((e, if keep { case() } else { String::new() }));
    }

    pub fn max(&self) -> f64 {
        self.errors.iter().map(|e| e.0).fold(0.0, f64::max)
    }

    pub fn percentile(&self, p: f64) -> f64 {
        let mut v: Vec<f64> = self.errors.iter().map(|e| e.0).collect();
        if v.is_empty() {
            return 0.0;
        }
        v.sort_by(f64::total_cmp);
        v[((v.len() as f64 * p).ceil() as usize).clamp(1, v.len()) - 1]
    }

    pub fn mean(&self) -> f64 {
        if self.errors.is_empty() {
            return 0.0;
        }
        self.errors.iter().map(|e| e.0).sum::<f64>() / self.errors.len() as f64
    }

    pub fn worst(&self) -> &str {
        self.errors
            .iter()
            .max_by(|a, b| a.0.total_cmp(&b.0))
            .map_or("", |e| e.1.as_str())
    }

    /// One row of the printed table.
    pub fn row(&self) -> String {
        format!(
            "| {:<34} | {:>6} | {:>9.2e} | {:>9.2e} | {:>9.2e} | {}",
            self.name,
            self.errors.len(),
            self.mean(),
            self.percentile(0.99),
            self.max(),
            self.worst()
        )
    }

    /// Fail unless p99 ≤ `p99` and max ≤ `max`.
    pub fn check(&self, p99: f64, max: f64, reason: &str) -> Result<(), String> {
        if self.errors.is_empty() {
            return Err(format!("{}: no cases were compared", self.name));
        }
        if self.percentile(0.99) <= p99 && self.max() <= max {
            Ok(())
        } else {
            Err(format!(
                "{}: p99 {:.2e} (allowed {p99:.0e}), max {:.2e} (allowed {max:.0e}; {reason}) at {}",
                self.name,
                self.percentile(0.99),
                self.max(),
                self.worst()
            ))
        }
    }
}

pub const TABLE_HEADER: &str = "| what                               | cases  |   mean    |    p99    |    max    | worst case";

/// The core's luminance of `dir` exactly as `Sky::eval` computes it, except that each line's first
/// sample at u0 is taken at the right limit: where the core's s cos ψ = plane + u0·rise rounds to
/// a tiny negative number (a coin flip of f64 rounding), its `uniform` and `paper` samplers drop
/// the sample at u0; u0 is moved up by an ulp or a few until the integrand there is the limit from
/// above, as the GPU (which measures s cos ψ from u0) always takes it. Only that sample changes.
pub fn core_luminance_right_limit(
    sky: &skyglow_core::Sky,
    dir: skyglow_core::Direction,
    method: &skyglow_core::Method,
) -> (f64, u64) {
    use skyglow_core::sky::wrap_angle;
    use skyglow_model::disk::Disk;
    use skyglow_model::geometry::ElementPosition;
    use skyglow_model::integrand::LineIntegrand;
    use skyglow_model::methods::{LineContext, line_integral};
    let mut total = 0.0;
    let mut evaluations = 0;
    if !dir.is_above_horizon() {
        return (0.0, 0);
    }
    for (city, &on) in sky.cities.iter().zip(&sky.simulated) {
        if !on {
            continue;
        }
        let zenith = dir.zenith_rad;
        let beta = wrap_angle(dir.azimuth_rad - city.azimuth_rad);
        let element = |rho: f64, alpha: f64| {
            let beta_el = wrap_angle(beta - alpha);
            let position = ElementPosition {
                distance_km: rho,
                observer_height_km: city.observer_height_km,
            };
            let mut integrand = LineIntegrand::new(&city.optics, zenith, beta_el, position);
            let line = &mut integrand.line;
            if line.visible && line.start_km > 0.0 {
                for _ in 0..8 {
                    let s = line.start_km;
                    let p = line.at(s);
                    if p.cos_psi >= 0.0 {
                        break;
                    }
                    line.start_km = s.next_up();
                }
            }
            let context = LineContext {
                zenith,
                beta: beta_el,
                position,
            };
            line_integral(method, &integrand, &context)
        };
        let r = match city.disk_radius_km {
            None => element(city.distance_km, 0.0),
            Some(radius_km) => Disk {
                centre_distance_km: city.distance_km,
                radius_km,
            }
            .integrate_fixed(
                beta,
                zenith,
                method.disk_rule(),
                city.ground_crossing(zenith),
                &element,
            ),
        };
        total += r.value * skyglow_model::units::CD_M2_PER_CD_KM2;
        evaluations += r.evaluations;
    }
    (total, evaluations)
}

/// The image of [`core_luminance_right_limit`], through the core's render loop.
pub fn core_render_right_limit(
    sky: &skyglow_core::Sky,
    method: &skyglow_core::Method,
    camera: &skyglow_core::Camera,
    width: usize,
    height: usize,
) -> skyglow_core::Rendered {
    use skyglow_core::render::{never_cancelled, no_progress, render_rows};
    let frame = skyglow_core::Frame::whole(*camera, width, height);
    render_rows(&frame, &no_progress, &never_cancelled, |dir| {
        core_luminance_right_limit(sky, dir, method)
    })
    .expect("never cancelled")
}
