//! Fuzzy engine evaluation: ns per `process` on the project's own engines (Mamdani
//! tipping/tipper at fuzzylite's 1000 midpoints, Takagi-Sugeno tippersg, a dimmer).
//! The side-by-side comparison with fuzzylite's C++ binary is `ambit fis bench`.

use std::hint::black_box;

use ambit_fuzzy::FuzzyEngine;
use criterion::{Criterion, criterion_group, criterion_main};

fn fixture(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/tests/fixtures/fuzzy/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

fn bench_engine(c: &mut Criterion, label: &str, fll: &str) {
    let mut e = FuzzyEngine::from_fll(fll).unwrap();
    let n = e.n_inputs();
    // a fixed sweep over the inputs' ranges, so fired rules vary as in real use
    let points: Vec<Vec<f64>> = (0..64)
        .map(|k| {
            e.def()
                .inputs
                .iter()
                .enumerate()
                .map(|(i, v)| {
                    v.minimum + (v.maximum - v.minimum) * (((k * (7 + i)) % 64) as f64 + 0.5) / 64.0
                })
                .collect()
        })
        .collect();
    let mut out = vec![0.0; e.n_outputs()];
    let mut k = 0;
    c.bench_function(label, |b| {
        b.iter(|| {
            k = (k + 1) % points.len();
            e.evaluate(black_box(&points[k][..n]), &mut out);
            black_box(out[0])
        })
    });
}

fn fis(c: &mut Criterion) {
    let tipping = fixture("tipping.fll").replace("Centroid 200000", "Centroid");
    bench_engine(c, "fis/mamdani_tipping_1000", &tipping);
    bench_engine(
        c,
        "fis/mamdani_matlab_tipper_1000",
        &fixture("matlab_tipper.fll"),
    );
    bench_engine(
        c,
        "fis/takagi_sugeno_tippersg",
        &fixture("matlab_tippersg.fll"),
    );
    let dimmer = "Engine: dimmer\nInputVariable: ambient\n  range: 0 1\n  term: dark Triangle 0 0.25 0.5\n\
  term: medium Triangle 0.25 0.5 0.75\n  term: bright Triangle 0.5 0.75 1\n\
OutputVariable: power\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: Centroid\n\
  term: low Triangle 0 0.25 0.5\n  term: medium Triangle 0.25 0.5 0.75\n  term: high Triangle 0.5 0.75 1\n\
RuleBlock:\n  implication: Minimum\n  activation: General\n  rule: if ambient is dark then power is high\n\
  rule: if ambient is medium then power is medium\n  rule: if ambient is bright then power is low\n";
    bench_engine(c, "fis/mamdani_dimmer_1000", dimmer);
}

criterion_group!(benches, fis);
criterion_main!(benches);
