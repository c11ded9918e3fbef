//! # ambit-testkit: what Ambit's test suites share
//!
//! - [`proptest_config`]: proptest with a fixed seed, so every run draws the same inputs.
//! - [`python_with`]: a Python interpreter with the packages a cross-language test needs.
//! - `run_manifest` (feature `run`): check and run a manifest text against a registry.
//! - `heap` (feature `heap`): a counting global allocator that keeps a backtrace of any
//!   heap operation inside a scheduler's steady-state window.

#[cfg(feature = "heap")]
pub mod heap;

use std::path::PathBuf;
use std::process::Command;

/// Proptest settings for `cases` cases with a fixed seed, so every run of the suite
/// (and CI) draws the same inputs and a failure reproduces; set `PROPTEST_RNG_SEED` to
/// explore other inputs.
pub fn proptest_config(cases: u32) -> proptest::test_runner::Config {
    let mut c = proptest::test_runner::Config {
        cases,
        ..proptest::test_runner::Config::default()
    };
    if std::env::var_os("PROPTEST_RNG_SEED").is_none() {
        c.rng_seed = proptest::test_runner::RngSeed::Fixed(0x0A3B_1720);
    }
    c
}

/// The Python interpreter of `AMBIT_PYTHON` (default `python3`), checked to import
/// `packages`. Tests that need it are `#[ignore]`d in the default suite; `.ci/run`
/// creates a venv with the packages, sets `AMBIT_PYTHON` and runs them. Panics with the
/// fix when the interpreter lacks a package (nothing is installed behind your back).
pub fn python_with(packages: &[&str]) -> PathBuf {
    let imports = packages
        .iter()
        .map(|p| p.replace('-', "_"))
        .collect::<Vec<_>>()
        .join(", ");
    let py = PathBuf::from(std::env::var("AMBIT_PYTHON").unwrap_or_else(|_| "python3".into()));
    let ok = Command::new(&py)
        .args(["-c", &format!("import {imports}")])
        .output()
        .is_ok_and(|o| o.status.success());
    assert!(
        ok,
        "{} cannot import {imports}: create a venv (python3 -m venv .venv && .venv/bin/pip install {}) \
         and set AMBIT_PYTHON=$PWD/.venv/bin/python, as .ci/run does",
        py.display(),
        packages.join(" ")
    );
    py
}

#[cfg(feature = "run")]
/// Parses and checks manifest `text` against `registry` (panicking with the diagnostics)
/// and runs it in this process with `opts` (one process group only).
pub fn run_manifest(
    name: &str,
    text: &str,
    registry: &ambit_runtime::Registry,
    opts: &ambit_runtime::launcher::RunOptions,
) -> Result<ambit_runtime::RunReport, ambit_runtime::RunError> {
    let checked = ambit_runtime::Manifest::parse(name, text)
        .and_then(|m| m.check(registry))
        .unwrap_or_else(|d| panic!("{d}"));
    ambit_runtime::launcher::run(
        &checked,
        registry,
        opts,
        // In-process only: a manifest with other process groups fails to start them,
        // naming this path; such tests belong to the root package, which has the binary.
        std::path::Path::new("in-process-runs-start-no-child"),
    )
}
