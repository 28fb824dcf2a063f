//! Shared by the GPU test binaries: the context (or a loud skip), and error statistics.
#![allow(dead_code)]

use skyglow_gpu::GpuContext;

/// The process-wide GPU context, or `None` with a loud message when there is no adapter.
/// With `SKYGLOW_REQUIRE_GPU=1` (CI), a missing adapter fails the test instead.
pub fn gpu() -> Option<&'static GpuContext> {
    match GpuContext::global() {
        Ok(ctx) => Some(ctx),
        Err(e) => {
            if std::env::var("SKYGLOW_REQUIRE_GPU").is_ok_and(|v| v == "1") {
                panic!("SKYGLOW_REQUIRE_GPU=1 but there is no usable GPU adapter: {e}");
            }
            eprintln!(
                "\n**************************************************************\n\
                 SKIPPED: no GPU adapter ({e}).\n\
                 Install mesa-vulkan-drivers libvulkan1, or set SKYGLOW_REQUIRE_GPU=1\n\
                 to make this a failure.\n\
                 **************************************************************\n"
            );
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
