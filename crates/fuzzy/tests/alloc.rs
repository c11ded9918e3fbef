//! Evaluation allocates nothing once the engine is built: counted by stats_alloc's
//! instrumented system allocator (no `unsafe` of ours).

use std::alloc::System;

use ambit_fuzzy::FuzzyEngine;
use stats_alloc::{INSTRUMENTED_SYSTEM, StatsAlloc};

#[global_allocator]
static GLOBAL: &StatsAlloc<System> = &INSTRUMENTED_SYSTEM;

fn allocations() -> usize {
    let s = GLOBAL.stats();
    s.allocations + s.reallocations
}

fn fixture(name: &str) -> String {
    std::fs::read_to_string(format!(
        "{}/tests/fixtures/fuzzy/{name}",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap()
}

#[test]
fn evaluation_allocates_nothing() {
    let chained = "Engine: ch\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n  term: high Function x\n\
OutputVariable: y1\n  range: 0 1\n  aggregation: AlgebraicSum\n  defuzzifier: Bisector 300\n  term: a Triangle 0 0.2 0.6\n  term: b Gaussian 0.7 0.1\n\
OutputVariable: y2\n  range: 0 10\n  aggregation: Maximum\n  defuzzifier: MeanOfMaximum\n  term: p Function 0.5 * x + 0 * y1\n  term: q Ramp 4 9\n\
OutputVariable: y3\n  range: 0 10\n  aggregation: none\n  defuzzifier: WeightedAverage\n  term: s Ramp 0 10\n  term: l Linear 2 1\n\
RuleBlock:\n  conjunction: Minimum\n  disjunction: Maximum\n  implication: Minimum\n  activation: Highest 2\n\
  rule: if x is low then y1 is a and y3 is s\n  rule: if x is high or x is very low then y1 is b and y3 is l\n\
RuleBlock:\n  conjunction: AlgebraicProduct\n  implication: AlgebraicProduct\n  activation: Proportional\n\
  rule: if y1 is a then y2 is p\n  rule: if y1 is b and x is somewhat high then y2 is q with 0.8\n";
    let texts = [
        fixture("tipping.fll"),
        fixture("matlab_tipper.fll"),
        fixture("matlab_tippersg.fll"),
        chained.to_string(),
    ];
    for text in &texts {
        let mut e = FuzzyEngine::from_fll(text).unwrap();
        let n = e.n_inputs();
        let mut inputs = vec![0.0; n];
        let mut out = vec![0.0; e.n_outputs()];
        let mut phi = vec![0.0; e.def().blocks[0].rules.len()];
        let before = allocations();
        for k in 0..60 {
            for (i, v) in inputs.iter_mut().enumerate() {
                *v = ((k * 13 + i * 7) % 101) as f64 / 10.0;
            }
            e.evaluate(&inputs, &mut out);
            e.normalized_firing(0, &mut phi);
        }
        let after = allocations();
        assert_eq!(
            after - before,
            0,
            "{} allocations in 60 evaluations of {}",
            after - before,
            e.def().name
        );
        assert!(out.iter().any(|v| v.is_finite()));
    }
}
