//! Properties of the fuzzy engine's parts (proptest): memberships in [0, 1], monotone
//! hedges, t-norm/s-norm laws, and parsers that never panic.

use ambit_fuzzy::{Expr, FuzzyEngine, Hedge, SNorm, TNorm, Term, parse_fll};
use proptest::prelude::*;

const TNORMS: [TNorm; 7] = [
    TNorm::AlgebraicProduct,
    TNorm::BoundedDifference,
    TNorm::DrasticProduct,
    TNorm::EinsteinProduct,
    TNorm::HamacherProduct,
    TNorm::Minimum,
    TNorm::NilpotentMinimum,
];
const SNORMS: [SNorm; 9] = [
    SNorm::AlgebraicSum,
    SNorm::BoundedSum,
    SNorm::DrasticSum,
    SNorm::EinsteinSum,
    SNorm::HamacherSum,
    SNorm::Maximum,
    SNorm::NilpotentMaximum,
    SNorm::NormalizedSum,
    SNorm::UnboundedSum,
];

/// A term of each bounded kind from sorted corner points in [-5, 5].
fn terms(p: [f64; 4], w: f64) -> Vec<Term> {
    let mut s = p;
    s.sort_by(f64::total_cmp);
    let [a, b, c, d] = s;
    let specs: Vec<(&str, Vec<f64>)> = vec![
        ("Arc", vec![a, d]),
        ("Arc", vec![d, a]),
        ("Bell", vec![b, w, 2.0]),
        ("Binary", vec![b, c]),
        ("Concave", vec![b, c]),
        ("Concave", vec![c, b]),
        ("Cosine", vec![b, w]),
        ("Discrete", vec![a, 0.0, b, 1.0, c, 0.3, d, 0.0]),
        ("Gaussian", vec![b, w]),
        ("GaussianProduct", vec![a, w, d, w]),
        ("PiShape", vec![a, b, c, d]),
        ("Ramp", vec![a, d]),
        ("Ramp", vec![d, a]),
        ("Rectangle", vec![b, c]),
        ("SemiEllipse", vec![a, d]),
        ("Sigmoid", vec![b, 1.0 / w]),
        ("SigmoidDifference", vec![a, 5.0, 5.0, d]),
        ("SigmoidProduct", vec![a, 5.0, -5.0, d]),
        ("Spike", vec![b, w]),
        ("SShape", vec![a, d]),
        ("Trapezoid", vec![a, b, c, d]),
        ("Triangle", vec![a, b, d]),
        ("ZShape", vec![a, d]),
    ];
    specs
        .into_iter()
        .filter_map(|(k, v)| Term::from_values("t", k, v).ok())
        .collect()
}

/// How far `s(a, b)` may sit from its exact value. Hamacher's sum keeps fuzzylite's
/// formula `(a + b - 2ab) / (1 - ab)`, whose rounding error grows like `eps / (1 - ab)`
/// as `ab -> 1` (a = 0.99993, b = 1 is off by 3e-12); the others are well conditioned.
fn slack(s: &SNorm, a: f64, b: f64) -> f64 {
    match s {
        SNorm::HamacherSum => 1e-12 + 8.0 * f64::EPSILON / (1.0 - a * b).max(f64::EPSILON),
        _ => 1e-12,
    }
}

proptest! {
    #![proptest_config(ambit_testkit::proptest_config(256))]

    #[test]
    fn memberships_stay_in_unit_interval(
        p in prop::array::uniform4(-5.0f64..5.0),
        w in 0.05f64..3.0,
        x in -8.0f64..8.0,
    ) {
        // distinct corners avoid 0/0 in degenerate shapes (fuzzylite gives NaN there too)
        let mut s = p;
        s.sort_by(f64::total_cmp);
        prop_assume!(s.windows(2).all(|q| q[1] - q[0] > 1e-3));
        for t in terms(p, w) {
            let m = t.membership(x, &[], 0);
            prop_assert!((0.0..=1.0).contains(&m), "{} {:?} at {x}: {m}", t.kind_name(), t.parameters());
        }
    }

    #[test]
    fn hedges_are_monotone(a in 0.0f64..=1.0, b in 0.0f64..=1.0) {
        let (lo, hi) = if a <= b { (a, b) } else { (b, a) };
        for h in [Hedge::Very, Hedge::Somewhat, Hedge::Extremely, Hedge::Seldom] {
            prop_assert!(h.hedge(lo) <= h.hedge(hi) + 1e-15, "{} not increasing", h.name());
            prop_assert!((0.0..=1.0).contains(&h.hedge(lo)));
        }
        prop_assert!(Hedge::Not.hedge(lo) >= Hedge::Not.hedge(hi));
        prop_assert_eq!(Hedge::Any.hedge(lo), 1.0);
    }

    #[test]
    fn tnorm_laws(a in 0.0f64..=1.0, b in 0.0f64..=1.0, c in 0.0f64..=1.0) {
        for t in &TNORMS {
            let n = t.name();
            prop_assert!((t.compute(a, b) - t.compute(b, a)).abs() < 1e-12, "{n} commutative");
            prop_assert!((t.compute(a, 1.0) - a).abs() < 1e-12, "{n} identity 1");
            prop_assert!(t.compute(a, 0.0).abs() < 1e-12, "{n} absorbing 0");
            let (lo, hi) = if b <= c { (b, c) } else { (c, b) };
            prop_assert!(t.compute(a, lo) <= t.compute(a, hi) + 1e-12, "{n} monotone");
            prop_assert!((t.compute(a, t.compute(b, c)) - t.compute(t.compute(a, b), c)).abs() < 1e-9, "{n} associative");
            prop_assert!(t.compute(a, b) <= a.min(b) + 1e-12, "{n} below minimum");
        }
    }

    #[test]
    fn snorm_laws(a in 0.0f64..=1.0, b in 0.0f64..=1.0, c in 0.0f64..=1.0) {
        for s in &SNORMS {
            let n = s.name();
            let tol = |x: f64, y: f64| slack(s, x, y);
            prop_assert!((s.compute(a, b) - s.compute(b, a)).abs() < 1e-12, "{n} commutative");
            prop_assert!((s.compute(a, 0.0) - a).abs() < 1e-12, "{n} identity 0");
            let (lo, hi) = if b <= c { (b, c) } else { (c, b) };
            prop_assert!(s.compute(a, lo) <= s.compute(a, hi) + tol(a, lo).max(tol(a, hi)), "{n} monotone");
            prop_assert!((s.compute(a, s.compute(b, c)) - s.compute(s.compute(a, b), c)).abs() < 1e-9, "{n} associative");
            prop_assert!(s.compute(a, b) >= a.max(b) - tol(a, b), "{n} above maximum");
            if !matches!(s, SNorm::UnboundedSum) {
                prop_assert!((s.compute(a, 1.0) - 1.0).abs() < tol(a, 1.0), "{n} absorbing 1");
            }
        }
    }

    #[test]
    fn fll_parser_never_panics_on_arbitrary_text(text in "\\PC{0,400}") {
        let _ = parse_fll(&text).map(FuzzyEngine::new);
    }

    #[test]
    fn fll_parser_never_panics_on_mangled_engines(cut in 0usize..2000, insert in "[ -~\n]{0,12}", at in 0usize..2000) {
        let base = include_str!("../fixtures/fuzzy/matlab_tipper.fll");
        let mut s: String = base.chars().take(cut.min(base.len())).collect();
        let tail: String = base.chars().skip(cut.min(base.len()) + 3).collect();
        let at = at % (s.chars().count() + 1);
        let byte = s.char_indices().nth(at).map_or(s.len(), |p| p.0);
        s.insert_str(byte, &insert);
        s.push_str(&tail);
        if let Ok(mut e) = parse_fll(&s).and_then(FuzzyEngine::new) {
            let n = e.n_inputs();
            e.set_inputs(&vec![0.5; n]);
            e.process();
        }
    }

    #[test]
    fn formula_parser_never_panics(text in "[-+*/^%!~().,a-z0-9 ]{0,60}") {
        if let Ok(e) = Expr::parse(&text) {
            let _ = e.eval(0.5, &[]);
        }
    }
}

/// The input CI's random seed found: `s(a, 1)` is 1 up to the formula's conditioning.
#[test]
fn hamacher_sum_absorbs_one_near_one() {
    let a = 0.999_928_584_793_569_6;
    let s = SNorm::HamacherSum.compute(a, 1.0);
    assert!((s - 1.0).abs() < slack(&SNorm::HamacherSum, a, 1.0), "{s}");
    assert!((s - 1.0).abs() > 1e-13, "still fuzzylite's formula: {s}");
}
