//! Tests of the terms: degrees worked by hand, Tsukamoto inverses, parameter errors.

use super::*;

fn t(kind: &str, p: &[f64]) -> Term {
    Term::from_values("t", kind, p.to_vec()).unwrap()
}

fn m(term: &Term, x: f64) -> f64 {
    term.membership(x, &[], 0)
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn memberships_by_hand() {
    let tri = t("Triangle", &[0.0, 1.0, 2.0]);
    assert!(close(m(&tri, 0.5), 0.5) && close(m(&tri, 1.0), 1.0) && close(m(&tri, 1.5), 0.5));
    assert!(close(m(&tri, -1.0), 0.0) && close(m(&tri, 2.0), 0.0) && m(&tri, f64::NAN).is_nan());
    let trap = t("Trapezoid", &[0.0, 1.0, 2.0, 3.0]);
    assert!(close(m(&trap, 0.5), 0.5) && close(m(&trap, 1.5), 1.0) && close(m(&trap, 2.5), 0.5));
    assert!(close(m(&t("Bell", &[0.0, 2.0, 1.0]), 2.0), 0.5));
    assert!(close(m(&t("Gaussian", &[0.0, 1.0]), 1.0), (-0.5f64).exp()));
    let gp = t("GaussianProduct", &[0.0, 1.0, 2.0, 1.0]);
    assert!(
        close(m(&gp, 1.0), 1.0)
            && close(m(&gp, -1.0), (-0.5f64).exp())
            && close(m(&gp, 3.0), (-0.5f64).exp())
    );
    assert!(
        close(m(&t("Ramp", &[0.0, 2.0]), 0.5), 0.25)
            && close(m(&t("Ramp", &[2.0, 0.0]), 0.5), 0.75)
    );
    assert!(
        close(m(&t("Rectangle", &[1.0, 2.0]), 1.5), 1.0)
            && close(m(&t("Rectangle", &[1.0, 2.0]), 2.5), 0.0)
    );
    assert!(close(
        m(&t("SemiEllipse", &[0.0, 2.0]), 0.5),
        0.75f64.sqrt()
    ));
    let arc = t("Arc", &[0.0, 2.0]);
    assert!(
        close(m(&arc, 0.0), 0.0) && close(m(&arc, 1.0), 0.75f64.sqrt()) && close(m(&arc, 3.0), 1.0)
    );
    assert!(close(m(&t("Sigmoid", &[0.0, 1.0]), 0.0), 0.5));
    let s10 = 1.0 / (1.0 + (-10.0f64).exp());
    assert!(close(
        m(&t("SigmoidDifference", &[-1.0, 10.0, 10.0, 1.0]), 0.0),
        s10 - (1.0 - s10)
    ));
    assert!(close(
        m(&t("SigmoidProduct", &[-1.0, 10.0, -10.0, 1.0]), 0.0),
        s10 * s10
    ));
    assert!(close(m(&t("Spike", &[0.0, 10.0]), 1.0), (-1.0f64).exp()));
    let s = t("SShape", &[0.0, 2.0]);
    assert!(close(m(&s, 0.5), 0.125) && close(m(&s, 1.5), 0.875));
    assert!(close(m(&t("ZShape", &[0.0, 2.0]), 0.5), 0.875));
    assert!(close(m(&t("PiShape", &[0.0, 1.0, 2.0, 3.0]), 0.5), 0.5));
    let cc = t("Concave", &[1.0, 2.0]);
    assert!(close(m(&cc, 0.0), 1.0 / 3.0) && close(m(&cc, 1.0), 0.5) && close(m(&cc, 2.0), 1.0));
    assert!(
        close(m(&t("Cosine", &[0.0, 2.0]), 0.5), 0.5)
            && close(m(&t("Cosine", &[0.0, 2.0]), 1.5), 0.0)
    );
    assert!(
        close(m(&t("Binary", &[1.0, 2.0]), 1.0), 1.0)
            && close(m(&t("Binary", &[1.0, 2.0]), 0.5), 0.0)
    );
    assert!(close(m(&t("Binary", &[1.0, 0.0]), 0.5), 1.0));
    let d = t("Discrete", &[2.0, 0.0, 0.0, 0.0, 1.0, 1.0]); // unsorted on purpose
    assert!(close(m(&d, 0.5), 0.5) && close(m(&d, 5.0), 0.0) && close(m(&d, -1.0), 0.0));
    assert!(close(m(&t("Constant", &[3.0]), 0.1), 3.0));
    assert!(close(
        t("Linear", &[2.0, 3.0, 1.0]).membership(0.0, &[1.0, 2.0], 2),
        9.0
    ));
    let f = Term::from_fll("f", "Function", "x ^ 2").unwrap();
    assert!(close(m(&f, 3.0), 9.0));
    // height is the last parameter
    assert!(close(m(&t("Triangle", &[0.0, 1.0, 2.0, 0.5]), 0.5), 0.25));
}

#[test]
fn tsukamoto_inverts_monotonic_terms() {
    for (term, x) in [
        (t("Ramp", &[0.0, 10.0]), 3.0),
        (t("SShape", &[0.0, 2.0]), 0.5),
        (t("SShape", &[0.0, 2.0]), 1.5),
        (t("ZShape", &[0.0, 2.0]), 0.5),
        (t("Sigmoid", &[0.0, 1.0]), 0.7),
        (t("Concave", &[1.0, 2.0]), 0.0),
        (t("Arc", &[0.0, 2.0]), 1.0),
    ] {
        assert!(term.is_monotonic());
        let y = m(&term, x);
        assert!(
            (term.tsukamoto(y) - x).abs() < 1e-9,
            "{} at {x}",
            term.kind_name()
        );
    }
    assert!(!t("Triangle", &[0.0, 1.0, 2.0]).is_monotonic());
}

#[test]
fn parameter_errors_say_what_was_expected() {
    let e = Term::from_fll("a", "Triangle", "0 1").unwrap_err();
    assert!(
        e.message
            .contains("expected 3 parameters (or 4 including height), found 2"),
        "{e}"
    );
    let e = Term::from_fll("a", "Bell", "0 x 1").unwrap_err();
    assert!(e.message.contains("expected a number, found 'x'"), "{e}");
    let e = Term::from_fll("a", "Blob", "1").unwrap_err();
    assert!(e.message.contains("unknown term kind 'Blob'"), "{e}");
    assert_eq!(parse_number("-inf"), Some(f64::NEG_INFINITY));
    assert!(parse_number("nan").unwrap().is_nan());
    assert_eq!(parse_number("1e-3"), Some(0.001));
    assert_eq!(parse_number("0x10"), None);
}
