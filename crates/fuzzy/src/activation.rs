//! Activation methods: which rules of a block fire, and with what degree.

use super::error::FuzzyError;
use super::term::parse_number;

/// Comparison used by [`Activation::Threshold`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Comparator {
    /// `<`
    LessThan,
    /// `<=`
    LessThanOrEqualTo,
    /// `==`
    EqualTo,
    /// `!=`
    NotEqualTo,
    /// `>=`
    GreaterThanOrEqualTo,
    /// `>`
    GreaterThan,
}

impl Comparator {
    /// The operator as written in FLL.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::LessThan => "<",
            Self::LessThanOrEqualTo => "<=",
            Self::EqualTo => "==",
            Self::NotEqualTo => "!=",
            Self::GreaterThanOrEqualTo => ">=",
            Self::GreaterThan => ">",
        }
    }

    fn from_symbol(s: &str) -> Option<Self> {
        Some(match s {
            "<" => Self::LessThan,
            "<=" => Self::LessThanOrEqualTo,
            "==" => Self::EqualTo,
            "!=" => Self::NotEqualTo,
            ">=" => Self::GreaterThanOrEqualTo,
            ">" => Self::GreaterThan,
            _ => return None,
        })
    }

    /// `a <op> b`.
    pub fn holds(self, a: f64, b: f64) -> bool {
        match self {
            Self::LessThan => a < b,
            Self::LessThanOrEqualTo => a <= b,
            Self::EqualTo => a == b,
            Self::NotEqualTo => a != b,
            Self::GreaterThanOrEqualTo => a >= b,
            Self::GreaterThan => a > b,
        }
    }
}

/// How a rule block turns rule degrees into fired rules (fuzzylite's 7 methods).
#[derive(Debug, Clone, PartialEq)]
pub enum Activation {
    /// Every rule whose degree passes the firing threshold.
    General,
    /// The first `rules` rules (in order) with degree above the firing threshold and `>= threshold`.
    First { rules: usize, threshold: f64 },
    /// The last `rules` rules (in reverse order), as `First`.
    Last { rules: usize, threshold: f64 },
    /// The `rules` rules of highest degree (ties: earlier rule first).
    Highest { rules: usize },
    /// The `rules` rules of lowest positive degree (ties: earlier rule first).
    Lowest { rules: usize },
    /// Every rule, its degree divided by the sum of degrees of the block.
    Proportional,
    /// The rules whose degree compares true against `threshold`.
    Threshold {
        comparator: Comparator,
        threshold: f64,
    },
}

impl Activation {
    /// Names accepted in FLL.
    pub const NAMES: [&'static str; 7] = [
        "General",
        "First",
        "Last",
        "Highest",
        "Lowest",
        "Proportional",
        "Threshold",
    ];

    /// Parse the value of an FLL `activation:` line (name and optional parameters);
    /// `Ok(None)` for `none`.
    pub fn parse(text: &str) -> Result<Option<Self>, FuzzyError> {
        let mut it = text.split_whitespace();
        let Some(name) = it.next() else {
            return Ok(None);
        };
        let params: Vec<&str> = it.collect();
        let num = |s: &str| {
            parse_number(s).ok_or_else(|| {
                FuzzyError::new(format!("activation {name}: expected a number, found '{s}'"))
            })
        };
        let count = |s: &str| {
            s.parse::<usize>().map_err(|_| {
                FuzzyError::new(format!(
                    "activation {name}: expected a whole number of rules, found '{s}'"
                ))
            })
        };
        let arity = |n: usize| {
            if params.is_empty() || params.len() == n {
                Ok(())
            } else {
                Err(FuzzyError::new(format!(
                    "activation {name}: expected {n} parameter(s), found {}",
                    params.len()
                )))
            }
        };
        Ok(Some(match name {
            "none" => return Ok(None),
            "General" => {
                arity(0)?;
                Self::General
            }
            "Proportional" => {
                arity(0)?;
                Self::Proportional
            }
            "First" | "Last" => {
                arity(2)?;
                let (rules, threshold) = if params.is_empty() {
                    (1, 0.0)
                } else {
                    (count(params[0])?, num(params[1])?)
                };
                if name == "First" {
                    Self::First { rules, threshold }
                } else {
                    Self::Last { rules, threshold }
                }
            }
            "Highest" | "Lowest" => {
                arity(1)?;
                let rules = if params.is_empty() {
                    1
                } else {
                    count(params[0])?
                };
                if name == "Highest" {
                    Self::Highest { rules }
                } else {
                    Self::Lowest { rules }
                }
            }
            "Threshold" => {
                arity(2)?;
                if params.is_empty() {
                    Self::Threshold {
                        comparator: Comparator::GreaterThan,
                        threshold: 0.0,
                    }
                } else {
                    let comparator = Comparator::from_symbol(params[0]).ok_or_else(|| {
                        FuzzyError::new(format!(
                            "activation Threshold: expected a comparator (<, <=, ==, !=, >=, >), found '{}'",
                            params[0]
                        ))
                    })?;
                    Self::Threshold {
                        comparator,
                        threshold: num(params[1])?,
                    }
                }
            }
            other => {
                return Err(FuzzyError::new(format!(
                    "unknown activation '{other}'; expected one of: {}, none",
                    Self::NAMES.join(", ")
                )));
            }
        }))
    }

    /// The FLL name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::General => "General",
            Self::First { .. } => "First",
            Self::Last { .. } => "Last",
            Self::Highest { .. } => "Highest",
            Self::Lowest { .. } => "Lowest",
            Self::Proportional => "Proportional",
            Self::Threshold { .. } => "Threshold",
        }
    }
}
