//! Constructing [`Term`]s from FLL kind names and parameters, and back.

use super::error::FuzzyError;
use super::function::Expr;
use super::term::{TERM_KINDS, Term, TermKind, parse_number};

impl Term {
    /// Build a term from its FLL kind name and parameter text (everything after the
    /// kind on a `term:` line). Errors name the kind and the expected parameter count.
    pub fn from_fll(name: &str, kind: &str, params: &str) -> Result<Self, FuzzyError> {
        if kind == "Function" {
            let expr = Expr::parse(params).map_err(|e| {
                FuzzyError::new(format!(
                    "in Function term '{name}', column {} of the formula: {}",
                    e.column, e.message
                ))
            })?;
            return Ok(Self::new(name, TermKind::Function { expr }));
        }
        let mut values = Vec::new();
        for tok in params.split_whitespace() {
            values.push(parse_number(tok).ok_or_else(|| {
                FuzzyError::new(format!(
                    "term '{name}' ({kind}): expected a number, found '{tok}'"
                ))
            })?);
        }
        Self::from_values(name, kind, values)
    }

    /// Build a term from its kind name and numeric parameters (height optionally last,
    /// as in FLL). `Function` terms need [`Term::from_fll`] (a formula, not numbers).
    pub fn from_values(name: &str, kind: &str, values: Vec<f64>) -> Result<Self, FuzzyError> {
        let mut values = values;
        if kind == "Function" {
            return Err(FuzzyError::new(format!(
                "term '{name}' (Function): expected a formula, not numbers"
            )));
        }
        let fixed = |required: usize, values: &[f64]| -> Result<(Vec<f64>, f64), FuzzyError> {
            if values.len() == required {
                Ok((values.to_vec(), 1.0))
            } else if values.len() == required + 1 {
                Ok((values[..required].to_vec(), values[required]))
            } else {
                Err(FuzzyError::new(format!(
                    "term '{name}' ({kind}): expected {required} parameters (or {} including height), found {}",
                    required + 1,
                    values.len()
                )))
            }
        };
        let (kind, height) = match kind {
            "Arc" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Arc {
                        start: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            "Bell" => {
                let (p, h) = fixed(3, &values)?;
                (
                    TermKind::Bell {
                        center: p[0],
                        width: p[1],
                        slope: p[2],
                    },
                    h,
                )
            }
            "Binary" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Binary {
                        start: p[0],
                        direction: p[1],
                    },
                    h,
                )
            }
            "Concave" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Concave {
                        inflection: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            "Constant" => {
                if values.len() != 1 {
                    return Err(FuzzyError::new(format!(
                        "term '{name}' (Constant): expected 1 parameter, found {}",
                        values.len()
                    )));
                }
                (TermKind::Constant { value: values[0] }, 1.0)
            }
            "Cosine" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Cosine {
                        center: p[0],
                        width: p[1],
                    },
                    h,
                )
            }
            "Discrete" => {
                let h = if values.len() % 2 == 1 {
                    values.pop().unwrap_or(1.0)
                } else {
                    1.0
                };
                if values.is_empty() {
                    return Err(FuzzyError::new(format!(
                        "term '{name}' (Discrete): expected pairs of x y values, found none"
                    )));
                }
                let mut points: Vec<(f64, f64)> = values.chunks(2).map(|c| (c[0], c[1])).collect();
                // numpy.interp needs increasing x; a stable sort keeps equal-x order
                points.sort_by(|a, b| a.0.total_cmp(&b.0));
                (TermKind::Discrete { points }, h)
            }
            "Gaussian" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Gaussian {
                        mean: p[0],
                        standard_deviation: p[1],
                    },
                    h,
                )
            }
            "GaussianProduct" => {
                let (p, h) = fixed(4, &values)?;
                (
                    TermKind::GaussianProduct {
                        mean_a: p[0],
                        standard_deviation_a: p[1],
                        mean_b: p[2],
                        standard_deviation_b: p[3],
                    },
                    h,
                )
            }
            "Linear" => (
                TermKind::Linear {
                    coefficients: values,
                },
                1.0,
            ),
            "PiShape" => {
                let (p, h) = fixed(4, &values)?;
                (
                    TermKind::PiShape {
                        bottom_left: p[0],
                        top_left: p[1],
                        top_right: p[2],
                        bottom_right: p[3],
                    },
                    h,
                )
            }
            "Ramp" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Ramp {
                        start: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            "Rectangle" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Rectangle {
                        start: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            "SemiEllipse" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::SemiEllipse {
                        start: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            "Sigmoid" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Sigmoid {
                        inflection: p[0],
                        slope: p[1],
                    },
                    h,
                )
            }
            "SigmoidDifference" => {
                let (p, h) = fixed(4, &values)?;
                (
                    TermKind::SigmoidDifference {
                        left: p[0],
                        rising: p[1],
                        falling: p[2],
                        right: p[3],
                    },
                    h,
                )
            }
            "SigmoidProduct" => {
                let (p, h) = fixed(4, &values)?;
                (
                    TermKind::SigmoidProduct {
                        left: p[0],
                        rising: p[1],
                        falling: p[2],
                        right: p[3],
                    },
                    h,
                )
            }
            "Spike" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::Spike {
                        center: p[0],
                        width: p[1],
                    },
                    h,
                )
            }
            "SShape" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::SShape {
                        start: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            "Trapezoid" => {
                let (p, h) = fixed(4, &values)?;
                (
                    TermKind::Trapezoid {
                        bottom_left: p[0],
                        top_left: p[1],
                        top_right: p[2],
                        bottom_right: p[3],
                    },
                    h,
                )
            }
            "Triangle" => {
                let (p, h) = fixed(3, &values)?;
                (
                    TermKind::Triangle {
                        left: p[0],
                        top: p[1],
                        right: p[2],
                    },
                    h,
                )
            }
            "ZShape" => {
                let (p, h) = fixed(2, &values)?;
                (
                    TermKind::ZShape {
                        start: p[0],
                        end: p[1],
                    },
                    h,
                )
            }
            other => {
                return Err(FuzzyError::new(format!(
                    "unknown term kind '{other}' for term '{name}'; expected one of: {}",
                    TERM_KINDS.join(", ")
                )));
            }
        };
        Ok(Self {
            name: name.to_string(),
            kind,
            height,
        })
    }

    /// The numeric parameters in FLL order (without height; formula terms give none).
    pub fn parameters(&self) -> Vec<f64> {
        match &self.kind {
            TermKind::Arc { start, end }
            | TermKind::Ramp { start, end }
            | TermKind::Rectangle { start, end }
            | TermKind::SemiEllipse { start, end }
            | TermKind::SShape { start, end }
            | TermKind::ZShape { start, end } => vec![*start, *end],
            TermKind::Bell {
                center,
                width,
                slope,
            } => vec![*center, *width, *slope],
            TermKind::Binary { start, direction } => vec![*start, *direction],
            TermKind::Concave { inflection, end } => vec![*inflection, *end],
            TermKind::Constant { value } => vec![*value],
            TermKind::Cosine { center, width } | TermKind::Spike { center, width } => {
                vec![*center, *width]
            }
            TermKind::Discrete { points } => points.iter().flat_map(|p| [p.0, p.1]).collect(),
            TermKind::Function { .. } => vec![],
            TermKind::Gaussian {
                mean,
                standard_deviation,
            } => vec![*mean, *standard_deviation],
            TermKind::GaussianProduct {
                mean_a,
                standard_deviation_a,
                mean_b,
                standard_deviation_b,
            } => {
                vec![
                    *mean_a,
                    *standard_deviation_a,
                    *mean_b,
                    *standard_deviation_b,
                ]
            }
            TermKind::Linear { coefficients } => coefficients.clone(),
            TermKind::PiShape {
                bottom_left,
                top_left,
                top_right,
                bottom_right,
            }
            | TermKind::Trapezoid {
                bottom_left,
                top_left,
                top_right,
                bottom_right,
            } => {
                vec![*bottom_left, *top_left, *top_right, *bottom_right]
            }
            TermKind::Sigmoid { inflection, slope } => vec![*inflection, *slope],
            TermKind::SigmoidDifference {
                left,
                rising,
                falling,
                right,
            }
            | TermKind::SigmoidProduct {
                left,
                rising,
                falling,
                right,
            } => vec![*left, *rising, *falling, *right],
            TermKind::Triangle { left, top, right } => vec![*left, *top, *right],
        }
    }
}
