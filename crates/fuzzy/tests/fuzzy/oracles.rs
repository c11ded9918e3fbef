//! Fuzzy engine against numbers from outside Ambit: scikit-fuzzy's tipping problem
//! (exact continuous centroid), Matlab's tipper / tippersg point values. pyfuzzylite's
//! 61 engines are in fuzzylite.rs.

use ambit_fuzzy::{Defuzzifier, FUZZYLITE6_FIRING_THRESHOLD, FuzzyEngine, parse_fll};

fn engine(name: &str) -> FuzzyEngine {
    let path = format!("{}/tests/fixtures/fuzzy/{name}", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap();
    FuzzyEngine::from_fll(&text).unwrap_or_else(|e| panic!("{}", e.with_file(path)))
}

#[test]
fn tipping_problem_matches_the_exact_centroid() {
    // Exact continuous centroid for quality 6.5, service 9.8: 19.857759 (oracles README).
    // The fixture integrates with 200000 midpoints, so the midpoint rule is within 1e-6.
    let mut e = engine("tipping.fll");
    e.set_input(0, 6.5);
    e.set_input(1, 9.8);
    e.process();
    assert!(
        (e.output(0) - 19.857759).abs() < 1e-6,
        "tip = {}",
        e.output(0)
    );
    // the rule degrees behind it: service average 0.04, service good 0.96
    assert_eq!(e.rules_fired(0), [false, true, true]);
    assert!((e.rule_degrees(0)[1] - 0.04).abs() < 1e-12);
    assert!((e.rule_degrees(0)[2] - 0.96).abs() < 1e-12);
}

#[test]
fn matlab_tipper_point_values_at_fuzzylite_5_resolution() {
    // The README's Matlab tipper values come from fuzzylite's C++ engine, which
    // integrated at 200 midpoints and fired rules above 1e-6.
    let path = format!(
        "{}/tests/fixtures/fuzzy/matlab_tipper.fll",
        env!("CARGO_MANIFEST_DIR")
    );
    let mut def = parse_fll(&std::fs::read_to_string(path).unwrap()).unwrap();
    def.outputs[0].defuzzifier = Some(Defuzzifier::Centroid { resolution: 200 });
    let mut e = FuzzyEngine::new(def).unwrap();
    e.set_firing_threshold(FUZZYLITE6_FIRING_THRESHOLD);
    let mut out = [0.0];
    e.evaluate(&[0.0, 0.0], &mut out);
    assert!((out[0] - 5.075718097).abs() < 1e-9, "{}", out[0]);
    // pyfuzzylite 8's rule (the default) also fires the degrees <= 1e-6
    let mut e = FuzzyEngine::new(e.def().clone()).unwrap();
    e.evaluate(&[0.0, 0.0], &mut out);
    assert!((out[0] - 5.075718106).abs() < 1e-9, "{}", out[0]);
    e.evaluate(&[10.0, 0.0], &mut out);
    assert!((out[0] - 15.0).abs() < 1e-9, "{}", out[0]);
}

#[test]
fn matlab_tippersg_point_values() {
    let mut e = engine("matlab_tippersg.fll");
    let mut out = [0.0];
    e.evaluate(&[0.0, 0.0], &mut out);
    assert!((out[0] - 5.038510324).abs() < 1e-8, "{}", out[0]);
    e.evaluate(&[10.0, 10.0], &mut out);
    assert!((out[0] - 24.961489676).abs() < 1e-8, "{}", out[0]);
}

#[test]
fn tippersg_fires_small_degrees_as_pyfuzzylite_8() {
    // pyfuzzylite 8.0.6 gives 6.532811114 here; fuzzylite 6 C++, dropping the rules of
    // degree <= 1e-6, gives 6.532803456
    let mut e = engine("matlab_tippersg.fll");
    let (point, mut out) = ([1.730904512, 4.158379976], [0.0]);
    e.evaluate(&point, &mut out);
    assert!((out[0] - 6.532811114).abs() < 1e-9, "{}", out[0]);
    e.set_firing_threshold(FUZZYLITE6_FIRING_THRESHOLD);
    e.evaluate(&point, &mut out);
    assert!((out[0] - 6.532803456).abs() < 1e-9, "{}", out[0]);
}

#[test]
fn simple_dimmer_without_firing_rule_is_nan() {
    let fll = "Engine: dimmer
InputVariable: ambient
  range: 0 1
  term: dark Triangle 0 0.25 0.5
  term: medium Triangle 0.25 0.5 0.75
  term: bright Triangle 0.5 0.75 1
OutputVariable: power
  range: 0 1
  aggregation: Maximum
  defuzzifier: Centroid
  term: low Triangle 0 0.25 0.5
  term: medium Triangle 0.25 0.5 0.75
  term: high Triangle 0.5 0.75 1
RuleBlock:
  implication: Minimum
  activation: General
  rule: if ambient is dark then power is high
  rule: if ambient is medium then power is medium
  rule: if ambient is bright then power is low
";
    let mut e = FuzzyEngine::from_fll(fll).unwrap();
    e.evaluate(&[0.0], &mut [0.0]);
    assert!(e.output(0).is_nan());
    assert!(e.activated(0).is_empty());
    // a symmetric clipped triangle keeps its centre
    e.evaluate(&[0.1], &mut [0.0]);
    assert!((e.output(0) - 0.75).abs() < 1e-12, "{}", e.output(0));
}
