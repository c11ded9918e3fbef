//! All 61 engines pyfuzzylite 8.0.6 ships, against its results: a subset of each shipped
//! FLD file and points of our own making that pyfuzzylite evaluated (fixtures made by
//! tests/fixtures/fuzzylite/make_fixtures.py; how they were chosen is in the README
//! there). Every output must agree within 1e-6 of its range, nan matching nan.
//!
//! terms/discrete: pyfuzzylite misses its own shipped FLD by 1.5e-6 there, so that
//! fixture's FLD outputs are pyfuzzylite's evaluation of the same rows instead.

use ambit_fuzzy::FuzzyEngine;

const ENGINES: usize = 61;

fn dir() -> String {
    format!("{}/tests/fixtures/fuzzylite", env!("CARGO_MANIFEST_DIR"))
}

fn names() -> Vec<String> {
    std::fs::read_to_string(format!("{}/engines.txt", dir()))
        .unwrap()
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty() && !l.starts_with('#'))
        .map(String::from)
        .collect()
}

/// Header and rows of an FLD file.
fn read_fld(path: &str) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text
        .lines()
        .filter(|l| !l.trim().is_empty() && !l.starts_with('#'));
    let header = lines
        .next()
        .unwrap()
        .split_whitespace()
        .map(String::from)
        .collect();
    let rows = lines
        .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

/// Evaluates the rows in order on one engine (lock-previous carries over, as when
/// pyfuzzylite wrote them); returns the mismatches.
fn mismatches(name: &str, fld: &str) -> Vec<String> {
    let path = format!("{}/{name}.fll", dir());
    let fll = std::fs::read_to_string(&path).unwrap();
    let mut e = FuzzyEngine::from_fll(&fll).unwrap_or_else(|err| panic!("{path}: {err}"));
    let (n_in, n_out) = (e.n_inputs(), e.n_outputs());
    let (header, rows) = read_fld(&format!("{}/{name}.{fld}", dir()));
    assert_eq!(
        header.len(),
        n_in + n_out,
        "{name}.{fld}: header {header:?}"
    );
    assert!(!rows.is_empty(), "{name}.{fld}: no rows");
    let tol: Vec<f64> = e
        .def()
        .outputs
        .iter()
        .map(|v| {
            let r = (v.maximum - v.minimum).abs();
            1e-6 * if r == 0.0 { 1.0 } else { r }
        })
        .collect();
    let mut out = vec![0.0; n_out];
    let mut bad = Vec::new();
    for (i, row) in rows.iter().enumerate() {
        e.evaluate(&row[..n_in], &mut out);
        for (o, (&got, &want)) in out.iter().zip(&row[n_in..]).enumerate() {
            let ok = if want.is_nan() {
                got.is_nan()
            } else {
                got == want || (got - want).abs() <= tol[o]
            };
            if !ok {
                bad.push(format!(
                    "{name}.{fld} row {} {}: got {got} want {want}",
                    i + 1,
                    header[n_in + o]
                ));
            }
        }
    }
    bad
}

#[test]
fn every_shipped_engine_is_listed() {
    let names = names();
    assert_eq!(names.len(), ENGINES);
    for n in &names {
        for ext in ["fll", "fld", "random.fld"] {
            let p = format!("{}/{n}.{ext}", dir());
            assert!(std::path::Path::new(&p).is_file(), "missing {p}");
        }
    }
}

#[test]
fn every_engine_matches_pyfuzzylite_fld_rows() {
    let bad: Vec<String> = names().iter().flat_map(|n| mismatches(n, "fld")).collect();
    assert!(
        bad.is_empty(),
        "{} values off:\n{}",
        bad.len(),
        bad.join("\n")
    );
}

#[test]
fn every_engine_matches_pyfuzzylite_at_random_points() {
    let bad: Vec<String> = names()
        .iter()
        .flat_map(|n| mismatches(n, "random.fld"))
        .collect();
    assert!(
        bad.is_empty(),
        "{} values off:\n{}",
        bad.len(),
        bad.join("\n")
    );
}
