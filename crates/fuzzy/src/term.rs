//! Linguistic terms: the 23 membership-function kinds of fuzzylite (the other two of its
//! 25, `Activated` and `Aggregated`, are the engine's output sets, see `output_set.rs`).
//!
//! Each formula (`term/membership.rs`) mirrors pyfuzzylite 8's `term.py`, including its
//! edge conventions: NaN in gives NaN out, `height` scales the degree, and the
//! `tsukamoto` inverses of the six monotonic kinds.

use super::function::Expr;

mod membership;
#[cfg(test)]
mod tests;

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
