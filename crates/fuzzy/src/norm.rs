//! Triangular norms (conjunction, implication) and conorms (disjunction, aggregation).
//!
//! Formulas follow fuzzylite (pyfuzzylite 8 `norm.py`), including its conventions at the
//! corners (e.g. Hamacher product of 0 and 0 is 0).

use super::function::Expr;

/// A t-norm: fuzzy AND, used for conjunction and implication.
#[derive(Debug, Clone)]
pub enum TNorm {
    /// `a * b`
    AlgebraicProduct,
    /// `max(0, a + b - 1)`
    BoundedDifference,
    /// `min(a, b)` if `max(a, b) == 1`, else 0
    DrasticProduct,
    /// `a b / (2 - (a + b - a b))`
    EinsteinProduct,
    /// `a b / (a + b - a b)`, 0 when `a + b == 0`
    HamacherProduct,
    /// `min(a, b)`
    Minimum,
    /// `min(a, b)` if `a + b > 1`, else 0
    NilpotentMinimum,
    /// A formula in the variables `a` and `b` (fuzzylite's `NormFunction`).
    Function(Expr),
    /// A plain function pointer (fuzzylite's `NormLambda`); not representable in FLL.
    Lambda(fn(f64, f64) -> f64),
}

/// An s-norm (t-conorm): fuzzy OR, used for disjunction and aggregation.
#[derive(Debug, Clone)]
pub enum SNorm {
    /// `a + b - a b`
    AlgebraicSum,
    /// `min(1, a + b)`
    BoundedSum,
    /// `max(a, b)` if `min(a, b) == 0`, else 1
    DrasticSum,
    /// `(a + b) / (1 + a b)`
    EinsteinSum,
    /// `(a + b - 2ab) / (1 - ab)`, 1 when `ab == 1`
    HamacherSum,
    /// `max(a, b)`
    Maximum,
    /// `max(a, b)` if `a + b < 1`, else 1
    NilpotentMaximum,
    /// `(a + b) / max(1, a + b)`
    NormalizedSum,
    /// `a + b`
    UnboundedSum,
    /// A formula in the variables `a` and `b` (fuzzylite's `NormFunction`).
    Function(Expr),
    /// A plain function pointer (fuzzylite's `NormLambda`); not representable in FLL.
    Lambda(fn(f64, f64) -> f64),
}

/// numpy's `minimum`/`maximum` propagate NaN; fuzzylite's results depend on that.
#[inline(always)]
pub(crate) fn np_min(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.min(b)
    }
}

#[inline(always)]
pub(crate) fn np_max(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

impl TNorm {
    /// Names accepted in FLL, in fuzzylite's spelling.
    pub const NAMES: [&'static str; 7] = [
        "AlgebraicProduct",
        "BoundedDifference",
        "DrasticProduct",
        "EinsteinProduct",
        "HamacherProduct",
        "Minimum",
        "NilpotentMinimum",
    ];

    /// The t-norm called `name` in FLL (`None` if unknown).
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "AlgebraicProduct" => Self::AlgebraicProduct,
            "BoundedDifference" => Self::BoundedDifference,
            "DrasticProduct" => Self::DrasticProduct,
            "EinsteinProduct" => Self::EinsteinProduct,
            "HamacherProduct" => Self::HamacherProduct,
            "Minimum" => Self::Minimum,
            "NilpotentMinimum" => Self::NilpotentMinimum,
            _ => return None,
        })
    }

    /// FLL name (`Function` for formulas, `Lambda` for function pointers).
    pub fn name(&self) -> &'static str {
        match self {
            Self::AlgebraicProduct => "AlgebraicProduct",
            Self::BoundedDifference => "BoundedDifference",
            Self::DrasticProduct => "DrasticProduct",
            Self::EinsteinProduct => "EinsteinProduct",
            Self::HamacherProduct => "HamacherProduct",
            Self::Minimum => "Minimum",
            Self::NilpotentMinimum => "NilpotentMinimum",
            Self::Function(_) => "Function",
            Self::Lambda(_) => "Lambda",
        }
    }

    /// `T(a, b)`.
    #[inline]
    pub fn compute(&self, a: f64, b: f64) -> f64 {
        match self {
            Self::AlgebraicProduct => a * b,
            Self::BoundedDifference => np_max(0.0, a + b - 1.0),
            Self::DrasticProduct => {
                if np_max(a, b) == 1.0 {
                    np_min(a, b)
                } else {
                    0.0
                }
            }
            Self::EinsteinProduct => a * b / (2.0 - (a + b - a * b)),
            Self::HamacherProduct => {
                if a + b != 0.0 {
                    a * b / (a + b - a * b)
                } else {
                    0.0
                }
            }
            Self::Minimum => np_min(a, b),
            Self::NilpotentMinimum => {
                if a + b > 1.0 {
                    np_min(a, b)
                } else {
                    0.0
                }
            }
            Self::Function(e) => e.eval_ab(a, b),
            Self::Lambda(f) => f(a, b),
        }
    }
}

impl SNorm {
    /// Names accepted in FLL, in fuzzylite's spelling.
    pub const NAMES: [&'static str; 9] = [
        "AlgebraicSum",
        "BoundedSum",
        "DrasticSum",
        "EinsteinSum",
        "HamacherSum",
        "Maximum",
        "NilpotentMaximum",
        "NormalizedSum",
        "UnboundedSum",
    ];

    /// The s-norm called `name` in FLL (`None` if unknown).
    pub fn from_name(name: &str) -> Option<Self> {
        Some(match name {
            "AlgebraicSum" => Self::AlgebraicSum,
            "BoundedSum" => Self::BoundedSum,
            "DrasticSum" => Self::DrasticSum,
            "EinsteinSum" => Self::EinsteinSum,
            "HamacherSum" => Self::HamacherSum,
            "Maximum" => Self::Maximum,
            "NilpotentMaximum" => Self::NilpotentMaximum,
            "NormalizedSum" => Self::NormalizedSum,
            "UnboundedSum" => Self::UnboundedSum,
            _ => return None,
        })
    }

    /// FLL name (`Function` for formulas, `Lambda` for function pointers).
    pub fn name(&self) -> &'static str {
        match self {
            Self::AlgebraicSum => "AlgebraicSum",
            Self::BoundedSum => "BoundedSum",
            Self::DrasticSum => "DrasticSum",
            Self::EinsteinSum => "EinsteinSum",
            Self::HamacherSum => "HamacherSum",
            Self::Maximum => "Maximum",
            Self::NilpotentMaximum => "NilpotentMaximum",
            Self::NormalizedSum => "NormalizedSum",
            Self::UnboundedSum => "UnboundedSum",
            Self::Function(_) => "Function",
            Self::Lambda(_) => "Lambda",
        }
    }

    /// `S(a, b)`.
    #[inline]
    pub fn compute(&self, a: f64, b: f64) -> f64 {
        match self {
            Self::AlgebraicSum => a + b - a * b,
            Self::BoundedSum => np_min(1.0, a + b),
            Self::DrasticSum => {
                if np_min(a, b) == 0.0 {
                    np_max(a, b)
                } else {
                    1.0
                }
            }
            Self::EinsteinSum => (a + b) / (1.0 + a * b),
            Self::HamacherSum => {
                if a * b != 1.0 {
                    (a + b - 2.0 * a * b) / (1.0 - a * b)
                } else {
                    1.0
                }
            }
            Self::Maximum => np_max(a, b),
            Self::NilpotentMaximum => {
                if a + b < 1.0 {
                    np_max(a, b)
                } else {
                    1.0
                }
            }
            Self::NormalizedSum => (a + b) / np_max(1.0, a + b),
            Self::UnboundedSum => a + b,
            Self::Function(e) => e.eval_ab(a, b),
            Self::Lambda(f) => f(a, b),
        }
    }
}

/// How FLL and the TOML form spell an optional norm: a name, `Function <formula>`, or
/// `none` (also empty). One parser for both formats so they accept the same texts.
fn parse_spec<N>(
    s: &str,
    kind: &str,
    names: &[&str],
    from_name: fn(&str) -> Option<N>,
    function: fn(Expr) -> N,
) -> Result<Option<N>, String> {
    if s.is_empty() || s == "none" {
        return Ok(None);
    }
    if let Some(f) = s.strip_prefix("Function ") {
        return Expr::parse_norm(f)
            .map(|e| Some(function(e)))
            .map_err(|e| e.message);
    }
    from_name(s).map(Some).ok_or_else(|| {
        format!(
            "unknown {kind} '{s}'; expected one of: {}, Function <formula>, none",
            names.join(", ")
        )
    })
}

impl TNorm {
    /// Parses `none`, a name of [`TNorm::NAMES`] or `Function <formula>`.
    pub fn parse_spec(s: &str) -> Result<Option<Self>, String> {
        parse_spec(s, "t-norm", &Self::NAMES, Self::from_name, Self::Function)
    }

    /// The text [`TNorm::parse_spec`] reads back; a Lambda (code, not text) has none.
    pub fn spec(t: &Option<Self>) -> Result<String, &'static str> {
        Ok(match t {
            None => "none".into(),
            Some(Self::Function(e)) => format!("Function {}", e.formula()),
            Some(Self::Lambda(_)) => {
                return Err("a Lambda t-norm has no text form; use a Function norm");
            }
            Some(n) => n.name().into(),
        })
    }
}

impl SNorm {
    /// Parses `none`, a name of [`SNorm::NAMES`] or `Function <formula>`.
    pub fn parse_spec(s: &str) -> Result<Option<Self>, String> {
        parse_spec(s, "s-norm", &Self::NAMES, Self::from_name, Self::Function)
    }

    /// The text [`SNorm::parse_spec`] reads back; a Lambda (code, not text) has none.
    pub fn spec(t: &Option<Self>) -> Result<String, &'static str> {
        Ok(match t {
            None => "none".into(),
            Some(Self::Function(e)) => format!("Function {}", e.formula()),
            Some(Self::Lambda(_)) => {
                return Err("a Lambda s-norm has no text form; use a Function norm");
            }
            Some(n) => n.name().into(),
        })
    }
}

impl PartialEq for TNorm {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Function(a), Self::Function(b)) => a == b,
            (Self::Lambda(a), Self::Lambda(b)) => std::ptr::fn_addr_eq(*a, *b),
            (a, b) => std::mem::discriminant(a) == std::mem::discriminant(b),
        }
    }
}

impl PartialEq for SNorm {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Function(a), Self::Function(b)) => a == b,
            (Self::Lambda(a), Self::Lambda(b)) => std::ptr::fn_addr_eq(*a, *b),
            (a, b) => std::mem::discriminant(a) == std::mem::discriminant(b),
        }
    }
}
