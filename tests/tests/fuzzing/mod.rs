//! What the fuzz tests (fuzz.rs, fuzz_cities.rs) share: the number of cases, and runners of
//! proptest cases, one a core. docs/fuzzing.md has the commands and the measurements.

use proptest::strategy::Strategy;
use proptest::test_runner::{Config, TestCaseResult, TestRunner};
use rayon::prelude::*;

/// The number of cases of each fuzz test: `SKYGLOW_FUZZ_CASES`, 10,000 by default.
pub fn fuzz_cases() -> u32 {
    std::env::var("SKYGLOW_FUZZ_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(10_000)
}

/// A runner of `cases` cases, with a random seed of its own (a failure prints its inputs).
pub fn runner_of(cases: u32) -> TestRunner {
    TestRunner::new(Config {
        cases,
        failure_persistence: None,
        ..Config::default()
    })
}

/// Runs `cases` cases of `test` on inputs of `strategy()`: a runner is serial, so one runner a
/// core, each with its share of the cases, its own seed and its own strategy. Panics with every
/// failure (each with its shrunk input); prints the count of `what` cases and the time they took.
pub fn run_on_every_core<S: Strategy>(
    what: &str,
    cases: u32,
    strategy: impl Fn() -> S + Sync,
    test: impl Fn(S::Value) -> TestCaseResult + Sync,
) {
    let threads = rayon::current_num_threads().max(1) as u32;
    let started = std::time::Instant::now();
    let failures: Vec<String> = (0..threads)
        .into_par_iter()
        .filter_map(|t| {
            let share = cases / threads + u32::from(t < cases % threads);
            runner_of(share)
                .run(&strategy(), &test)
                .err()
                .map(|e| e.to_string())
        })
        .collect();
    assert!(failures.is_empty(), "{}", failures.join("\n\n"));
    eprintln!(
        "{cases} {what} cases on {threads} threads in {:.1} s",
        started.elapsed().as_secs_f64()
    );
}
