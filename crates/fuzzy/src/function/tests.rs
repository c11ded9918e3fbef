//! Tests of the expression language: precedence, functions, binding, errors and norms.

use super::*;

fn ev(f: &str, x: f64) -> f64 {
    Expr::parse(f).unwrap().eval(x, &[])
}

#[test]
fn precedence_matches_fuzzylite() {
    assert_eq!(ev("1 + 2 * 3", 0.0), 7.0);
    assert_eq!(ev("2 ^ 3 ^ 2", 0.0), 512.0); // right associative
    assert_eq!(ev("10 - 4 - 3", 0.0), 3.0); // left associative
    assert_eq!(ev("~x ^ 2", 3.0), 9.0); // ~ binds tighter than ^
    assert_eq!(ev(".-x ^ 2", 3.0), -9.0); // .- binds looser than ^
    assert_eq!(ev("-x ^ 2", 3.0), -9.0);
    assert_eq!(ev("1 or 0 and 0", 0.0), 1.0); // and before or
    assert_eq!(ev("(1 + 2) * 3", 0.0), 9.0);
    assert_eq!(ev("x * -1", 2.0), -2.0);
    assert_eq!(ev("1e-3 * 1000", 0.0), 1.0);
}

#[test]
fn functions_evaluate() {
    assert_eq!(ev("max(1, 2) + min(3, 4)", 0.0), 5.0);
    assert_eq!(ev("lt(x, 0.333) + gt(x, 1) + eq(x, 0.5)", 0.5), 1.0);
    assert!((ev("sin(pi / 2)", 0.0) - 1.0).abs() < 1e-15);
    assert_eq!(ev("-7 % 3", 0.0), 2.0);
    assert_eq!(ev("fmod(-7, 3)", 0.0), -1.0);
    assert_eq!(ev("round(2.5)", 0.0), 2.0);
    assert_eq!(ev("pow(2, 10)", 0.0), 1024.0);
    assert!((ev("atan2(1, 1)", 0.0) - std::f64::consts::FRAC_PI_4).abs() < 1e-15);
    assert_eq!(ev("!0 + !3", 0.0), 1.0);
}

#[test]
fn variables_bind_to_slots() {
    let mut e = Expr::parse("a_var * 2 + x").unwrap();
    assert_eq!(e.variable_names(), ["a_var"]);
    assert!(e.eval(1.0, &[5.0]).is_nan());
    e.bind(|n| (n == "a_var").then_some(1)).unwrap();
    assert_eq!(e.eval(1.0, &[0.0, 5.0]), 11.0);
    let mut f = Expr::parse("missing + 1").unwrap();
    let err = f.bind(|_| None).unwrap_err();
    assert!(
        err.message.contains("undefined variable 'missing'"),
        "{err}"
    );
}

#[test]
fn errors_name_the_column_and_expectation() {
    let e = Expr::parse("1 + * 2").unwrap_err();
    assert_eq!(e.column, 5, "{e}");
    assert!(e.message.contains("expected a number"), "{e}");
    let e = Expr::parse("max(1 2)").unwrap_err();
    assert!(e.message.contains("expected ','"), "{e}");
    let e = Expr::parse("foo(1)").unwrap_err();
    assert!(e.message.contains("unknown function 'foo'"), "{e}");
    assert!(Expr::parse("(1 + 2").is_err());
    assert!(Expr::parse("").is_err());
    assert!(Expr::parse("1 $ 2").is_err());
}

#[test]
fn norm_formulas_use_a_and_b() {
    let e = Expr::parse_norm("a * b").unwrap();
    assert_eq!(e.eval_ab(0.5, 0.4), 0.2);
    assert!(Expr::parse_norm("a * c").is_err());
}
