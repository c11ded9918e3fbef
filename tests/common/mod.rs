//! Helpers shared by integration tests.

#![allow(dead_code)]

use std::path::PathBuf;
use std::process::Command;

/// A Python interpreter with `packages` installed: the system one if it already has
/// them, else a venv under `target/test-venv` that this helper creates with pip
/// (PyPI is reachable on developer and CI machines). Panics with the fix if neither works.
pub fn python_with(packages: &[&str]) -> PathBuf {
    let imports = packages
        .iter()
        .map(|p| p.replace('-', "_"))
        .collect::<Vec<_>>()
        .join(", ");
    let has = |py: &PathBuf| {
        Command::new(py)
            .args(["-c", &format!("import {imports}")])
            .output()
            .is_ok_and(|o| o.status.success())
    };
    let system = PathBuf::from(std::env::var("AMBIT_PYTHON").unwrap_or_else(|_| "python3".into()));
    if has(&system) {
        return system;
    }
    let venv = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("target/test-venv");
    let py = venv.join("bin/python");
    if !py.exists() {
        let ok = Command::new("python3")
            .args(["-m", "venv"])
            .arg(&venv)
            .status()
            .is_ok_and(|s| s.success());
        assert!(
            ok,
            "cannot create a Python venv at {} (install python3-venv)",
            venv.display()
        );
    }
    if !has(&py) {
        let ok = Command::new(&py)
            .args(["-m", "pip", "install", "-q"])
            .args(packages)
            .status()
            .is_ok_and(|s| s.success());
        assert!(
            ok,
            "pip install {} failed (needs PyPI): run `pip install {}` by hand",
            packages.join(" "),
            packages.join(" ")
        );
    }
    assert!(
        has(&py),
        "python packages {packages:?} still missing in {}",
        venv.display()
    );
    py
}

/// Parses and checks manifest `text` against `registry` (panicking with the diagnostics)
/// and runs it in this process with `opts`: the shared body of the in-process run tests.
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
        std::path::Path::new(env!("CARGO_BIN_EXE_ambit")),
    )
}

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
