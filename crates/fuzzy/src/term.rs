//! Linguistic terms: the 23 membership-function kinds of fuzzylite (the other two of its
//! 25, `Activated` and `Aggregated`, are the engine's output sets, see `output_set.rs`).
//!
//! Each formula mirrors pyfuzzylite 8's `term.py`, including its edge conventions: NaN in
//! gives NaN out, `height` scales the degree, and the `tsukamoto` inverses of the six
//! monotonic kinds.

use super::function::Expr;

/// The shape of a term and its parameters.
#[derive(Debug, Clone, PartialEq)]
pub enum TermKind {
    /// Quarter circle from `start` (0) to `end` (1).
    Arc { start: f64, end: f64 },
    /// Generalised bell `1 / (1 + |(x-c)/w|^(2s))`.
    Bell { center: f64, width: f64, slope: f64 },
    /// 1 from `start` towards `direction` (a step).
    Binary { start: f64, direction: f64 },
    /// Concave curve with 0.5 at `inflection` and 1 at `end`.
    Concave { inflection: f64, end: f64 },
    /// A constant (Takagi-Sugeno consequents); ignores `x` and height.
    Constant { value: f64 },
    /// Raised cosine of `width` centred on `center`.
    Cosine { center: f64, width: f64 },
    /// Piecewise-linear through points `(x, y)`, sorted by `x`; flat beyond the ends.
    Discrete { points: Vec<(f64, f64)> },
    /// A formula of `x` and engine variables.
    Function { expr: Expr },
    /// Gaussian of `mean` and `standard_deviation`.
    Gaussian { mean: f64, standard_deviation: f64 },
    /// Left half of one Gaussian, flat top, right half of another.
    GaussianProduct {
        mean_a: f64,
        standard_deviation_a: f64,
        mean_b: f64,
        standard_deviation_b: f64,
    },
    /// `sum c_i * input_i (+ constant)` over the engine's inputs (Takagi-Sugeno).
    Linear { coefficients: Vec<f64> },
    /// S-shape up from `bottom_left` to `top_left`, Z-shape down from `top_right` to `bottom_right`.
    PiShape {
        bottom_left: f64,
        top_left: f64,
        top_right: f64,
        bottom_right: f64,
    },
    /// Linear from 0 at `start` to 1 at `end`.
    Ramp { start: f64, end: f64 },
    /// 1 on `[start, end]`.
    Rectangle { start: f64, end: f64 },
    /// Half ellipse over `[start, end]`.
    SemiEllipse { start: f64, end: f64 },
    /// Logistic `1 / (1 + exp(-slope (x - inflection)))`.
    Sigmoid { inflection: f64, slope: f64 },
    /// `|sigmoid(left, rising) - sigmoid(right, falling)|`.
    SigmoidDifference {
        left: f64,
        rising: f64,
        falling: f64,
        right: f64,
    },
    /// `sigmoid(left, rising) * sigmoid(right, falling)`.
    SigmoidProduct {
        left: f64,
        rising: f64,
        falling: f64,
        right: f64,
    },
    /// `exp(-|10/width (x - center)|)`.
    Spike { center: f64, width: f64 },
    /// Smooth step from 0 at `start` to 1 at `end`.
    SShape { start: f64, end: f64 },
    /// Trapezoid with corners `a <= b <= c <= d`.
    Trapezoid {
        bottom_left: f64,
        top_left: f64,
        top_right: f64,
        bottom_right: f64,
    },
    /// Triangle with corners `left <= top <= right`.
    Triangle { left: f64, top: f64, right: f64 },
    /// Smooth step from 1 at `start` to 0 at `end`.
    ZShape { start: f64, end: f64 },
}

/// A named term of a linguistic variable.
#[derive(Debug, Clone, PartialEq)]
pub struct Term {
    /// The name used in rules.
    pub name: String,
    /// Shape and parameters.
    pub kind: TermKind,
    /// Scale of the membership degree (1 unless given; unused by Constant/Linear/Function).
    pub height: f64,
}

/// All kind names accepted in FLL.
pub const TERM_KINDS: [&str; 23] = [
    "Arc",
    "Bell",
    "Binary",
    "Concave",
    "Constant",
    "Cosine",
    "Discrete",
    "Function",
    "Gaussian",
    "GaussianProduct",
    "Linear",
    "PiShape",
    "Ramp",
    "Rectangle",
    "SemiEllipse",
    "Sigmoid",
    "SigmoidDifference",
    "SigmoidProduct",
    "Spike",
    "SShape",
    "Trapezoid",
    "Triangle",
    "ZShape",
];

/// fuzzylite's Trapezoid membership (infinite feet are shoulders; NaN in, NaN out).
fn trapezoid(x: f64, a: f64, b: f64, c: f64, d: f64) -> f64 {
    if x < a || x > d {
        0.0
    } else if (b <= x && x <= c)
        || (a == f64::NEG_INFINITY && x < b)
        || (d == f64::INFINITY && x > c)
    {
        1.0
    } else if x < b {
        (x - a) / (b - a)
    } else if x > c {
        (d - x) / (d - c)
    } else {
        f64::NAN
    }
}

#[inline(always)]
fn nan_guard(x: f64) -> f64 {
    // numpy's `where(isnan(x), nan, 1.0)` factor
    if x.is_nan() { f64::NAN } else { 1.0 }
}

#[inline]
fn sigmoid(x: f64, i: f64, s: f64) -> f64 {
    nan_guard(x) / (1.0 + (-s * (x - i)).exp())
}

#[inline]
fn s_shape(x: f64, s: f64, e: f64) -> f64 {
    let y = if x <= s {
        0.0
    } else if x <= 0.5 * (s + e) {
        2.0 * ((x - s) / (e - s)).powi(2)
    } else if x < e {
        1.0 - 2.0 * ((x - e) / (e - s)).powi(2)
    } else {
        1.0
    };
    nan_guard(x) * y
}

#[inline]
fn z_shape(x: f64, s: f64, e: f64) -> f64 {
    let y = if x <= s {
        1.0
    } else if x < 0.5 * (s + e) {
        1.0 - 2.0 * ((x - s) / (e - s)).powi(2)
    } else if x < e {
        2.0 * ((x - e) / (e - s)).powi(2)
    } else {
        0.0
    };
    nan_guard(x) * y
}

#[inline]
fn gaussian(x: f64, m: f64, sd: f64) -> f64 {
    nan_guard(x) * (-(x - m).powi(2) / (2.0 * sd * sd)).exp()
}

/// numpy.interp over sorted points: flat beyond the ends, NaN for NaN.
fn interp(x: f64, pts: &[(f64, f64)]) -> f64 {
    if x.is_nan() || pts.is_empty() {
        return f64::NAN;
    }
    let (x0, y0) = pts[0];
    let (xn, yn) = pts[pts.len() - 1];
    if x <= x0 {
        return y0;
    }
    if x >= xn {
        return yn;
    }
    // first index with pts[i].0 > x
    let i = pts.partition_point(|p| p.0 <= x);
    let (xa, ya) = pts[i - 1];
    let (xb, yb) = pts[i];
    if xb == xa {
        return yb;
    }
    let slope = (yb - ya) / (xb - xa);
    slope * (x - xa) + ya
}

impl Term {
    /// A term of `kind` with height 1.
    pub fn new(name: impl Into<String>, kind: TermKind) -> Self {
        Self {
            name: name.into(),
            kind,
            height: 1.0,
        }
    }

    /// Same term with another height.
    pub fn with_height(mut self, height: f64) -> Self {
        self.height = height;
        self
    }

    /// The FLL name of the kind.
    pub fn kind_name(&self) -> &'static str {
        match &self.kind {
            TermKind::Arc { .. } => "Arc",
            TermKind::Bell { .. } => "Bell",
            TermKind::Binary { .. } => "Binary",
            TermKind::Concave { .. } => "Concave",
            TermKind::Constant { .. } => "Constant",
            TermKind::Cosine { .. } => "Cosine",
            TermKind::Discrete { .. } => "Discrete",
            TermKind::Function { .. } => "Function",
            TermKind::Gaussian { .. } => "Gaussian",
            TermKind::GaussianProduct { .. } => "GaussianProduct",
            TermKind::Linear { .. } => "Linear",
            TermKind::PiShape { .. } => "PiShape",
            TermKind::Ramp { .. } => "Ramp",
            TermKind::Rectangle { .. } => "Rectangle",
            TermKind::SemiEllipse { .. } => "SemiEllipse",
            TermKind::Sigmoid { .. } => "Sigmoid",
            TermKind::SigmoidDifference { .. } => "SigmoidDifference",
            TermKind::SigmoidProduct { .. } => "SigmoidProduct",
            TermKind::Spike { .. } => "Spike",
            TermKind::SShape { .. } => "SShape",
            TermKind::Trapezoid { .. } => "Trapezoid",
            TermKind::Triangle { .. } => "Triangle",
            TermKind::ZShape { .. } => "ZShape",
        }
    }

    /// Whether the degree depends on engine variables (Linear, or a Function naming them).
    pub fn depends_on_engine(&self) -> bool {
        match &self.kind {
            TermKind::Linear { .. } => true,
            TermKind::Function { expr } => !expr.variable_names().is_empty(),
            _ => false,
        }
    }

    /// Membership degree at `x`. `values` holds the engine's variable values (inputs
    /// first, then outputs), read by Linear and Function terms.
    #[inline]
    pub fn membership(&self, x: f64, values: &[f64], n_inputs: usize) -> f64 {
        let h = self.height;
        match &self.kind {
            TermKind::Triangle {
                left: a,
                top: b,
                right: c,
            } => {
                // fuzzylite's Triangle is its Trapezoid with one top point.
                h * nan_guard(x) * trapezoid(x, *a, *b, *b, *c)
            }
            TermKind::Trapezoid {
                bottom_left: a,
                top_left: b,
                top_right: c,
                bottom_right: d,
            } => h * nan_guard(x) * trapezoid(x, *a, *b, *c, *d),
            TermKind::Arc { start: s, end: e } => {
                let (s, e) = (*s, *e);
                let r = e - s;
                let c = s + r;
                let left = s > e;
                let right = s < e;
                let y = if (left && c <= x && x <= s) || (right && s <= x && x <= c) {
                    (r * r - (x - c) * (x - c)).sqrt() / r.abs()
                } else if (left && x < e) || (right && x > e) {
                    1.0
                } else {
                    0.0
                };
                h * nan_guard(x) * y
            }
            TermKind::Bell {
                center,
                width,
                slope,
            } => h * nan_guard(x) * (1.0 / (1.0 + ((x - center) / width).abs().powf(2.0 * slope))),
            TermKind::Binary { start, direction } => {
                let right = direction > start && x >= *start;
                let left = direction < start && x <= *start;
                h * nan_guard(x) * if right || left { 1.0 } else { 0.0 }
            }
            TermKind::Concave {
                inflection: i,
                end: e,
            } => {
                let (i, e) = (*i, *e);
                let y = if i <= e && x < e {
                    (e - i) / (2.0 * e - i - x)
                } else if i >= e && x > e {
                    (i - e) / (i - 2.0 * e + x)
                } else {
                    1.0
                };
                h * nan_guard(x) * y
            }
            TermKind::Constant { value } => *value,
            TermKind::Cosine {
                center: c,
                width: w,
            } => {
                let within = x >= c - 0.5 * w && x <= c + 0.5 * w;
                let y = if x.is_finite() && within {
                    0.5 * (1.0 + (2.0 / w * std::f64::consts::PI * (x - c)).cos())
                } else {
                    0.0
                };
                h * nan_guard(x) * y
            }
            TermKind::Discrete { points } => h * interp(x, points),
            TermKind::Function { expr } => expr.eval(x, values),
            TermKind::Gaussian {
                mean,
                standard_deviation,
            } => h * gaussian(x, *mean, *standard_deviation),
            TermKind::GaussianProduct {
                mean_a,
                standard_deviation_a,
                mean_b,
                standard_deviation_b,
            } => {
                let a = if x < *mean_a {
                    gaussian(x, *mean_a, *standard_deviation_a)
                } else {
                    1.0
                };
                let b = if x > *mean_b {
                    gaussian(x, *mean_b, *standard_deviation_b)
                } else {
                    1.0
                };
                h * nan_guard(x) * a * b
            }
            TermKind::Linear { coefficients } => {
                let n = n_inputs.min(values.len());
                if coefficients.len() != n && coefficients.len() != n + 1 {
                    return f64::NAN;
                }
                let mut y = 0.0;
                for (c, v) in coefficients.iter().zip(&values[..n]) {
                    y += c * v;
                }
                if coefficients.len() > n {
                    y += coefficients[n];
                }
                y
            }
            TermKind::PiShape {
                bottom_left,
                top_left,
                top_right,
                bottom_right,
            } => {
                h * nan_guard(x)
                    * s_shape(x, *bottom_left, *top_left)
                    * z_shape(x, *top_right, *bottom_right)
            }
            TermKind::Ramp { start: s, end: e } => {
                let (s, e) = (*s, *e);
                let inc = s < e;
                let dec = s > e;
                let guard = if x.is_nan() || inc == dec {
                    f64::NAN
                } else {
                    1.0
                };
                let y = if inc && e > x && x > s {
                    (x - s) / (e - s)
                } else if dec && e < x && x < s {
                    (s - x) / (s - e)
                } else if (inc && x >= e) || (dec && x <= e) {
                    1.0
                } else {
                    0.0
                };
                h * guard * y
            }
            TermKind::Rectangle { start, end } => {
                let s = start.min(*end);
                let e = start.max(*end);
                h * nan_guard(x) * if s <= x && x <= e { 1.0 } else { 0.0 }
            }
            TermKind::SemiEllipse { start, end } => {
                let s = start.min(*end);
                let e = start.max(*end);
                let r = (e - s) / 2.0;
                let c = s + r;
                let y = if x >= s && x <= e {
                    (r * r - (x - c) * (x - c)).sqrt() / r
                } else {
                    0.0
                };
                h * nan_guard(x) * y
            }
            TermKind::Sigmoid { inflection, slope } => h * sigmoid(x, *inflection, *slope),
            TermKind::SigmoidDifference {
                left,
                rising,
                falling,
                right,
            } => {
                let a = sigmoid(x, *left, *rising);
                let b = sigmoid(x, *right, *falling);
                h * nan_guard(x) * (a - b).abs()
            }
            TermKind::SigmoidProduct {
                left,
                rising,
                falling,
                right,
            } => {
                let a = sigmoid(x, *left, *rising);
                let b = sigmoid(x, *right, *falling);
                h * nan_guard(x) * (a * b)
            }
            TermKind::Spike { center, width } => {
                h * nan_guard(x) * (-(10.0 / width * (x - center)).abs()).exp()
            }
            TermKind::SShape { start, end } => h * s_shape(x, *start, *end),
            TermKind::ZShape { start, end } => h * z_shape(x, *start, *end),
        }
    }

    /// Whether the term has a Tsukamoto inverse (Arc, Concave, Ramp, Sigmoid, SShape, ZShape).
    pub fn is_monotonic(&self) -> bool {
        matches!(
            self.kind,
            TermKind::Arc { .. }
                | TermKind::Concave { .. }
                | TermKind::Ramp { .. }
                | TermKind::Sigmoid { .. }
                | TermKind::SShape { .. }
                | TermKind::ZShape { .. }
        )
    }

    /// The `x` at which a monotonic term reaches degree `y` (Tsukamoto inference); NaN for
    /// other kinds.
    #[inline]
    pub fn tsukamoto(&self, y: f64) -> f64 {
        let h = self.height;
        match &self.kind {
            TermKind::Arc { start: s, end: e } => {
                let r = e - s;
                let c = s + r;
                let sign = if s < e { -1.0 } else { 1.0 };
                c + sign * (r * r - (y * r / h).powi(2)).sqrt()
            }
            TermKind::Concave {
                inflection: i,
                end: e,
            } => h * (i - e) / y + 2.0 * e - i,
            TermKind::Ramp { start: s, end: e } => s + (e - s) * y / h,
            TermKind::Sigmoid {
                inflection: i,
                slope: s,
            } => i + (h / y - 1.0).ln() / -s,
            TermKind::SShape { start: s, end: e } => {
                if y <= h / 2.0 {
                    s + (e - s) * (y / (2.0 * h)).sqrt()
                } else {
                    e - (e - s) * ((h - y) / (2.0 * h)).sqrt()
                }
            }
            TermKind::ZShape { start: s, end: e } => {
                if y <= h / 2.0 {
                    e - (e - s) * (y / (2.0 * h)).sqrt()
                } else {
                    s + (e - s) * ((h - y) / (2.0 * h)).sqrt()
                }
            }
            _ => f64::NAN,
        }
    }
}

/// Parse a number as Python's `float()` does for FLL files (`nan`, `inf`, `-inf` included).
pub fn parse_number(tok: &str) -> Option<f64> {
    let t = tok.trim();
    match t.to_ascii_lowercase().as_str() {
        "nan" | "+nan" | "-nan" => return Some(f64::NAN),
        "inf" | "+inf" | "infinity" | "+infinity" => return Some(f64::INFINITY),
        "-inf" | "-infinity" => return Some(f64::NEG_INFINITY),
        _ => {}
    }
    if t.chars()
        .all(|c| c.is_ascii_digit() || matches!(c, '.' | '-' | '+' | 'e' | 'E'))
    {
        t.parse().ok()
    } else {
        None
    }
}

#[cfg(test)]
mod tests {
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
        assert!(
            close(m(&tri, -1.0), 0.0) && close(m(&tri, 2.0), 0.0) && m(&tri, f64::NAN).is_nan()
        );
        let trap = t("Trapezoid", &[0.0, 1.0, 2.0, 3.0]);
        assert!(
            close(m(&trap, 0.5), 0.5) && close(m(&trap, 1.5), 1.0) && close(m(&trap, 2.5), 0.5)
        );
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
            close(m(&arc, 0.0), 0.0)
                && close(m(&arc, 1.0), 0.75f64.sqrt())
                && close(m(&arc, 3.0), 1.0)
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
        assert!(
            close(m(&cc, 0.0), 1.0 / 3.0) && close(m(&cc, 1.0), 0.5) && close(m(&cc, 2.0), 1.0)
        );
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
}
