//! Hedges: modifiers of a membership degree (`very`, `somewhat`, `not`, ...).

use super::function::Expr;

/// A linguistic hedge applied to a membership degree.
#[derive(Debug, Clone)]
pub enum Hedge {
    /// Always 1 (`x is any`): the proposition holds whatever the term.
    Any,
    /// `2x²` below 0.5, `1 - 2(1-x)²` above.
    Extremely,
    /// `1 - x`
    Not,
    /// `sqrt(x/2)` below 0.5, `1 - sqrt((1-x)/2)` above.
    Seldom,
    /// `sqrt(x)`
    Somewhat,
    /// `x²`
    Very,
    /// A named formula in `x` (fuzzylite's `HedgeFunction`).
    Function {
        /// The word used in rules.
        name: String,
        /// The formula, evaluated with `x` = degree.
        expr: Expr,
    },
    /// A named function pointer (fuzzylite's `HedgeLambda`); not representable in FLL.
    Lambda {
        /// The word used in rules.
        name: String,
        /// `degree -> hedged degree`.
        function: fn(f64) -> f64,
    },
}

impl Hedge {
    /// The built-in hedge called `name` in rules.
    pub fn builtin(name: &str) -> Option<Self> {
        Some(match name {
            "any" => Self::Any,
            "extremely" => Self::Extremely,
            "not" => Self::Not,
            "seldom" => Self::Seldom,
            "somewhat" => Self::Somewhat,
            "very" => Self::Very,
            _ => return None,
        })
    }

    /// The word used in rules.
    pub fn name(&self) -> &str {
        match self {
            Self::Any => "any",
            Self::Extremely => "extremely",
            Self::Not => "not",
            Self::Seldom => "seldom",
            Self::Somewhat => "somewhat",
            Self::Very => "very",
            Self::Function { name, .. } | Self::Lambda { name, .. } => name,
        }
    }

    /// Apply the hedge to degree `x`.
    #[inline]
    pub fn hedge(&self, x: f64) -> f64 {
        match self {
            Self::Any => 1.0,
            Self::Extremely => {
                if x <= 0.5 {
                    2.0 * x * x
                } else {
                    1.0 - 2.0 * (1.0 - x) * (1.0 - x)
                }
            }
            Self::Not => 1.0 - x,
            Self::Seldom => {
                if x <= 0.5 {
                    (0.5 * x).sqrt()
                } else {
                    1.0 - (0.5 * (1.0 - x)).sqrt()
                }
            }
            Self::Somewhat => x.sqrt(),
            Self::Very => x * x,
            Self::Function { expr, .. } => expr.eval(x, &[]),
            Self::Lambda { function, .. } => function(x),
        }
    }
}

impl PartialEq for Hedge {
    fn eq(&self, other: &Self) -> bool {
        match (self, other) {
            (Self::Function { name: a, expr: x }, Self::Function { name: b, expr: y }) => {
                a == b && x == y
            }
            (
                Self::Lambda {
                    name: a,
                    function: f,
                },
                Self::Lambda {
                    name: b,
                    function: g,
                },
            ) => a == b && std::ptr::fn_addr_eq(*f, *g),
            (a, b) => std::mem::discriminant(a) == std::mem::discriminant(b),
        }
    }
}
