//! Hand-computed fuzzy systems: each defuzzifier, activation, norm, hedge and engine
//! feature on one- and two-input engines whose answers follow from the definitions.

use ambit_fuzzy::{FuzzyEngine, from_toml, parse_fll, to_fll, to_toml};

fn eval(fll: &str, inputs: &[f64]) -> Vec<f64> {
    let mut e = FuzzyEngine::from_fll(fll).unwrap_or_else(|err| panic!("{err}\n{fll}"));
    let mut out = vec![0.0; e.n_outputs()];
    e.evaluate(inputs, &mut out);
    out
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-9
}

/// One input `x` on [0, 1] fully in term `all`; output `y` with one Rectangle [0.2, 0.6].
fn rectangle_engine(defuzzifier: &str) -> String {
    format!(
        "Engine: r\nInputVariable: x\n  range: 0 1\n  term: all Rectangle 0 1\n\
OutputVariable: y\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: {defuzzifier}\n  term: box Rectangle 0.2 0.6\n\
RuleBlock:\n  implication: Minimum\n  activation: General\n  rule: if x is all then y is box\n"
    )
}

#[test]
fn integral_defuzzifiers_on_a_rectangle() {
    // 1000 midpoints 0.0005 + k/1000: the box holds 0.2005 ... 0.5995 (400 points)
    assert!(close(eval(&rectangle_engine("Centroid"), &[0.5])[0], 0.4));
    assert!(close(
        eval(&rectangle_engine("MeanOfMaximum"), &[0.5])[0],
        0.4
    ));
    assert!(close(
        eval(&rectangle_engine("SmallestOfMaximum"), &[0.5])[0],
        0.2005
    ));
    assert!(close(
        eval(&rectangle_engine("LargestOfMaximum"), &[0.5])[0],
        0.5995
    ));
    // the 200th of 400 equal samples holds exactly half the area
    assert!(close(
        eval(&rectangle_engine("Bisector"), &[0.5])[0],
        0.3995
    ));
    // resolution 10: midpoints 0.05 ... 0.95, the box holds 0.25 0.35 0.45 0.55
    assert!(close(
        eval(&rectangle_engine("Centroid 10"), &[0.5])[0],
        0.4
    ));
    assert!(close(
        eval(&rectangle_engine("SmallestOfMaximum 10"), &[0.5])[0],
        0.25
    ));
}

#[test]
fn centroid_of_clipped_triangles() {
    // Two triangles on [0, 2] clipped at 0.5 (left) and 1 (right), Larsen vs Mamdani.
    let fll = |imp: &str| {
        format!(
            "Engine: c\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n  term: high Ramp 0 1\n\
OutputVariable: y\n  range: 0 2\n  aggregation: Maximum\n  defuzzifier: Centroid 100000\n\
  term: a Triangle 0 0.5 1\n  term: b Triangle 1 1.5 2\n\
RuleBlock:\n  implication: {imp}\n  activation: General\n  rule: if x is low then y is a\n  rule: if x is high then y is b\n"
        )
    };
    // x = 0.5: both degrees 0.5, symmetric about 1
    assert!((eval(&fll("Minimum"), &[0.5])[0] - 1.0).abs() < 1e-9);
    // x = 0.25: Larsen scales: areas 0.75*0.5 and 0.25*0.5, centres 0.5 and 1.5 -> 0.75
    assert!((eval(&fll("AlgebraicProduct"), &[0.25])[0] - 0.75).abs() < 1e-7);
    // Mamdani clips: left trapezoid at 0.75 (area 0.5*(1+0.25)*0.75, centre 0.5),
    // right at 0.25 (area 0.5*(1+0.75)*0.25, centre 1.5)
    let (a1, a2) = (0.5 * 1.25 * 0.75, 0.5 * 1.75 * 0.25);
    let want = (a1 * 0.5 + a2 * 1.5) / (a1 + a2);
    assert!((eval(&fll("Minimum"), &[0.25])[0] - want).abs() < 1e-7);
}

/// Input x on [0, 1]: low = 1 - x, mid = triangle peaking at 0.5, high = x;
/// rules low -> a (1), mid -> b (2), high -> c (3) under `activation`.
fn three_rules(activation: &str, defuzzifier: &str) -> String {
    format!(
        "Engine: t\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n  term: mid Triangle 0 0.5 1\n  term: high Ramp 0 1\n\
OutputVariable: y\n  range: 0 5\n  aggregation: none\n  defuzzifier: {defuzzifier}\n\
  term: a Constant 1\n  term: b Constant 2\n  term: c Constant 3\n\
RuleBlock:\n  activation: {activation}\n  rule: if x is low then y is a\n  rule: if x is mid then y is b\n  rule: if x is high then y is c\n"
    )
}

#[test]
fn activation_methods_pick_the_right_rules() {
    // x = 0.25: degrees low 0.75, mid 0.5, high 0.25
    let wa = |act: &str| eval(&three_rules(act, "WeightedAverage"), &[0.25])[0];
    assert!(close(wa("General"), 2.5 / 1.5));
    assert!(close(wa("First 1 0"), 1.0));
    assert!(close(wa("First 2 0"), (0.75 + 1.0) / 1.25));
    assert!(close(wa("First 2 0.6"), 1.0)); // mid and high below 0.6
    assert!(close(wa("Last 1 0"), 3.0));
    assert!(close(wa("Last 2 0"), (0.25 * 3.0 + 0.5 * 2.0) / 0.75));
    assert!(close(wa("Highest 1"), 1.0));
    assert!(close(wa("Highest 2"), 1.75 / 1.25));
    assert!(close(wa("Lowest 1"), 3.0));
    assert!(close(wa("Lowest 2"), 1.75 / 0.75));
    assert!(close(wa("Threshold >= 0.5"), 1.75 / 1.25));
    assert!(close(wa("Threshold < 0.5"), 3.0));
    assert!(close(wa("Proportional"), 2.5 / 1.5));
    // Proportional normalises the degrees: the weighted sum becomes the average
    let ws = |act: &str| eval(&three_rules(act, "WeightedSum"), &[0.25])[0];
    assert!(close(ws("General"), 2.5));
    assert!(close(ws("Proportional"), 2.5 / 1.5));
    let mut e = FuzzyEngine::from_fll(&three_rules("Proportional", "WeightedSum")).unwrap();
    e.evaluate(&[0.25], &mut [0.0]);
    let d = e.rule_degrees(0);
    assert!(close(d[0], 0.5) && close(d[1], 1.0 / 3.0) && close(d[2], 1.0 / 6.0));
}

#[test]
fn rule_weights_and_weighted_sum() {
    let fll = three_rules("General", "WeightedSum").replace("then y is c", "then y is c with 0.5");
    // 0.75*1 + 0.5*2 + 0.125*3
    assert!(close(eval(&fll, &[0.25])[0], 0.75 + 1.0 + 0.375));
}

/// Inputs a, b on [0, 1] with `t` = identity; TS output = degree of `if a is t OP b is t`.
fn two_inputs(op: &str, conj: &str, disj: &str) -> String {
    format!(
        "Engine: n\nInputVariable: a\n  range: 0 1\n  term: t Ramp 0 1\nInputVariable: b\n  range: 0 1\n  term: t Ramp 0 1\n\
OutputVariable: y\n  range: 0 1\n  aggregation: none\n  defuzzifier: WeightedSum\n  term: one Constant 1\n\
RuleBlock:\n  conjunction: {conj}\n  disjunction: {disj}\n  activation: General\n  rule: if a is t {op} b is t then y is one\n"
    )
}

#[test]
fn conjunctions_and_disjunctions_in_rules() {
    let (a, b) = (0.7, 0.6);
    let t = |n: &str| eval(&two_inputs("and", n, "none"), &[a, b])[0];
    let s = |n: &str| eval(&two_inputs("or", "none", n), &[a, b])[0];
    assert!(close(t("Minimum"), 0.6));
    assert!(close(t("AlgebraicProduct"), 0.42));
    assert!(close(t("BoundedDifference"), 0.3));
    assert!(close(t("EinsteinProduct"), 0.42 / (2.0 - (1.3 - 0.42))));
    assert!(close(t("HamacherProduct"), 0.42 / (1.3 - 0.42)));
    assert!(close(t("NilpotentMinimum"), 0.6));
    assert!(t("DrasticProduct").is_nan()); // 0: no rule fires
    assert!(close(t("Function a * b"), 0.42));
    assert!(close(s("Maximum"), 0.7));
    assert!(close(s("AlgebraicSum"), 1.3 - 0.42));
    assert!(close(s("BoundedSum"), 1.0));
    assert!(close(s("DrasticSum"), 1.0));
    assert!(close(s("EinsteinSum"), 1.3 / 1.42));
    assert!(close(s("HamacherSum"), (1.3 - 0.84) / (1.0 - 0.42)));
    assert!(close(s("NilpotentMaximum"), 1.0));
    assert!(close(s("NormalizedSum"), 1.0));
    assert!(close(s("UnboundedSum"), 1.3));
    // and binds tighter than or; parentheses regroup
    let fll = two_inputs("and", "Minimum", "Maximum")
        .replace("if a is t and b is t", "if a is t or a is t and b is not t");
    assert!(close(eval(&fll, &[0.7, 0.6])[0], 0.7)); // 0.7 or (0.7 and 0.4)
    let fll = two_inputs("and", "Minimum", "Maximum").replace(
        "if a is t and b is t",
        "if (a is t or a is t) and b is not t",
    );
    assert!(close(eval(&fll, &[0.7, 0.6])[0], 0.4));
}

#[test]
fn hedges_in_antecedents_and_consequents() {
    let h = |hedge: &str, x: f64| {
        eval(
            &two_inputs("and", "Minimum", "none")
                .replace("b is t then", &format!("b is {hedge} t then")),
            &[1.0, x],
        )[0]
    };
    assert!(close(h("very", 0.5), 0.25));
    assert!(close(h("somewhat", 0.25), 0.5));
    assert!(close(h("not", 0.25), 0.75));
    assert!(close(h("extremely", 0.25), 0.125));
    assert!(close(h("extremely", 0.75), 1.0 - 2.0 * 0.0625));
    assert!(close(h("seldom", 0.32), 0.4));
    assert!(close(h("very very", 0.5), 0.0625));
    assert!(close(h("not very", 0.5), 0.75)); // right to left: very, then not
    let any = two_inputs("and", "Minimum", "none").replace("b is t then", "b is any then");
    assert!(close(eval(&any, &[0.3, 0.0])[0], 0.3));
    // a consequent hedge modifies the degree that reaches the output
    let cons = two_inputs("and", "Minimum", "none").replace("y is one", "y is very one");
    assert!(close(eval(&cons, &[0.5, 1.0])[0], 0.25));
}

#[test]
fn tsukamoto_and_function_consequents() {
    let fll = "Engine: k\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n\
OutputVariable: y\n  range: 0 10\n  aggregation: none\n  defuzzifier: WeightedAverage\n  term: up Ramp 0 10\n\
OutputVariable: z\n  range: -10 10\n  aggregation: none\n  defuzzifier: WeightedAverage TakagiSugeno\n  term: f Function 2 * x + 3 * y\n\
RuleBlock:\n  activation: General\n  rule: if x is low then y is up and z is f\n";
    let out = eval(fll, &[0.25]);
    // Tsukamoto: Ramp 0..10 reaches degree 0.75 at 7.5
    assert!(close(out[0], 7.5));
    // Function consequents read x = the degree (0.75) and the engine variables: y = 7.5
    // is already defuzzified when z is
    assert!(close(out[1], 2.0 * 0.75 + 3.0 * 7.5), "{}", out[1]);
}

#[test]
fn default_lock_previous_and_lock_range() {
    let base = "Engine: l\nInputVariable: x\n  range: 0 1\n  LOCKIN\n  term: high Ramp 0.5 1\n\
OutputVariable: y\n  range: 0 2\n  aggregation: none\n  defuzzifier: WeightedAverage\n  OPTIONS\n  term: c Constant 3\n\
RuleBlock:\n  activation: General\n  rule: if x is high then y is c\n";
    let mk = |opts: &str, lockin: &str| base.replace("OPTIONS", opts).replace("LOCKIN", lockin);
    // nothing fires below 0.5: nan, or the default
    assert!(eval(&mk("default: nan", "lock-range: false"), &[0.2])[0].is_nan());
    assert!(close(
        eval(&mk("default: 7", "lock-range: false"), &[0.2])[0],
        7.0
    ));
    // lock-range clamps the output (3 -> 2) and the input (5 -> 1)
    assert!(close(
        eval(&mk("lock-range: true", "lock-range: false"), &[0.9])[0],
        2.0
    ));
    let mut e = FuzzyEngine::from_fll(&mk("default: nan", "lock-range: true")).unwrap();
    e.set_input(0, 5.0);
    assert!(close(e.input(0), 1.0));
    // lock-previous keeps the last value while nothing fires
    let mut e = FuzzyEngine::from_fll(&mk("lock-previous: true", "lock-range: false")).unwrap();
    e.evaluate(&[0.2], &mut [0.0]);
    assert!(e.output(0).is_nan());
    e.evaluate(&[0.9], &mut [0.0]);
    assert!(close(e.output(0), 3.0));
    e.evaluate(&[0.2], &mut [0.0]);
    assert!(close(e.output(0), 3.0));
    e.restart();
    e.evaluate(&[0.2], &mut [0.0]);
    assert!(e.output(0).is_nan());
}

#[test]
fn chained_outputs_and_multiple_blocks() {
    // y1 from block one; block two reads y1's activation degrees (not its value)
    let fll = "Engine: ch\nInputVariable: x\n  range: 0 1\n  term: low Ramp 1 0\n  term: high Ramp 0 1\n\
OutputVariable: y1\n  range: 0 1\n  aggregation: Maximum\n  defuzzifier: WeightedAverage\n  term: a Constant 0\n  term: b Constant 1\n\
OutputVariable: y2\n  range: 0 10\n  aggregation: none\n  defuzzifier: WeightedAverage\n  term: p Constant 2\n  term: q Constant 8\n\
RuleBlock: one\n  activation: General\n  rule: if x is low then y1 is a\n  rule: if x is high then y1 is b\n  rule: if x is high then y1 is b with 0.5\n\
RuleBlock: two\n  conjunction: AlgebraicProduct\n  activation: General\n  rule: if y1 is a then y2 is p\n  rule: if y1 is b and x is high then y2 is q\n";
    let mut e = FuzzyEngine::from_fll(fll).unwrap();
    let mut out = [0.0; 2];
    e.evaluate(&[0.25], &mut out);
    // y1: a 0.75, b max(0.25, 0.125) = 0.25 -> 0.25
    assert!(close(out[0], 0.25));
    assert!(close(e.activation_degree(0, 1), 0.25));
    // y2: p 0.75, q 0.25 * 0.25 -> (1.5 + 0.5) / 0.8125
    assert!(
        close(out[1], (0.75 * 2.0 + 0.0625 * 8.0) / 0.8125),
        "{}",
        out[1]
    );
    assert_eq!(e.activated(0).len(), 3);
}

#[test]
fn function_terms_read_engine_variables() {
    let fll = "Engine: f\nInputVariable: a\n  range: 0 1\n  term: t Ramp 0 1\nInputVariable: b\n  range: 0 10\n  term: u Function b / 10\n\
OutputVariable: y\n  range: 0 1\n  aggregation: none\n  defuzzifier: WeightedSum\n  term: one Constant 1\n\
RuleBlock:\n  conjunction: Minimum\n  activation: General\n  rule: if a is t and b is u then y is one\n";
    assert!(close(eval(fll, &[0.9, 4.0])[0], 0.4));
}

#[test]
fn fll_and_toml_round_trips_preserve_results() {
    let dir = format!("{}/tests/fixtures/fuzzy", env!("CARGO_MANIFEST_DIR"));
    let texts = [
        std::fs::read_to_string(format!("{dir}/matlab_tipper.fll")).unwrap(),
        std::fs::read_to_string(format!("{dir}/matlab_tippersg.fll")).unwrap(),
        three_rules("Highest 2", "WeightedSum"),
        two_inputs("or", "Minimum", "Function a + b - a * b"),
    ];
    for text in &texts {
        let def = parse_fll(text).unwrap();
        let fll = to_fll(&def).unwrap();
        let toml = to_toml(&def).unwrap();
        let back_fll = parse_fll(&fll).unwrap_or_else(|e| panic!("{e}\n{fll}"));
        let back_toml = from_toml(&toml).unwrap_or_else(|e| panic!("{e}\n{toml}"));
        assert_eq!(to_fll(&back_fll).unwrap(), fll);
        let mut engines = [def, back_fll, back_toml].map(|d| FuzzyEngine::new(d).unwrap());
        let n = engines[0].n_inputs();
        for k in 0..50 {
            let x: Vec<f64> = (0..n)
                .map(|i| ((k * 7 + i * 3) % 50) as f64 / 5.0)
                .collect();
            let outs: Vec<Vec<f64>> = engines
                .iter_mut()
                .map(|e| {
                    let mut o = vec![0.0; e.n_outputs()];
                    e.evaluate(&x, &mut o);
                    o
                })
                .collect();
            for o in &outs[1..] {
                for (a, b) in o.iter().zip(&outs[0]) {
                    assert!(
                        a == b || (a.is_nan() && b.is_nan()),
                        "{a} vs {b} at {x:?}\n{fll}"
                    );
                }
            }
        }
    }
}

#[test]
fn parse_errors_name_the_place_and_the_fix() {
    let good = three_rules("General", "WeightedAverage");
    let err = |text: &str| parse_fll(text).and_then(FuzzyEngine::new).unwrap_err();
    // unknown term kind: named, with its column
    let e = err(&good.replace("term: mid Triangle", "term: mid Triangel"));
    assert_eq!((e.line, e.column), (5, 13), "{e}");
    assert!(
        e.message.contains("unknown term kind 'Triangel'") && e.message.contains("Triangle"),
        "{e}"
    );
    // undefined variable in a rule: named, column inside the rule line
    let e = err(&good.replace("if x is mid", "if z is mid"));
    assert_eq!((e.line, e.column), (17, 12), "{e}");
    assert!(e.message.contains("undefined variable 'z'"), "{e}");
    // expected token
    let e = err(&good.replace("if x is high", "if x high"));
    assert!(e.message.contains("expected keyword 'is'"), "{e}");
    let e = err(&good.replace("if x is high", "if x is tall"));
    assert!(e.message.contains("no term 'tall'"), "{e}");
    let e = err(&good.replace("  range: 0 5", "  range: 0"));
    assert_eq!((e.line, e.column), (8, 10), "{e}");
    assert!(
        e.message.contains("expected 'range: MINIMUM MAXIMUM'"),
        "{e}"
    );
    let e = err(&good.replace("aggregation: none", "aggregation: Maximal"));
    assert!(e.message.contains("unknown s-norm 'Maximal'"), "{e}");
    let e = err(&good.replace("  range: 0 1", "  rnage: 0 1"));
    assert!(e.message.contains("'rnage' is not a valid property"), "{e}");
    let e = err("Engine: e\nInputVariable x\n");
    assert_eq!((e.line, e.column), (2, 1), "{e}");
    // undefined variable in a formula
    let e = err(&good.replace("term: b Constant 2", "term: b Function 2 * speed"));
    assert!(e.message.contains("undefined variable 'speed'"), "{e}");
    // engine-level: an operator the rules need is missing
    let e = err(&two_inputs("and", "none", "none"));
    assert!(e.message.contains("no conjunction"), "{e}");
    assert!(e.to_string().starts_with("no conjunction") || e.line == 0);
    assert_eq!(
        format!("{}", e.clone().with_file("x.fll"))
            .split(':')
            .next(),
        Some("x.fll")
    );
}
