//! Defuzzifiers: from an output's fuzzy set to one number.
//!
//! Integral ones sample the aggregated set at the midpoints `min + (i + 0.5) (max - min) / n`,
//! `i = 0..n` (`n` = resolution, fuzzylite's default 1000), exactly as pyfuzzylite does.

use super::error::FuzzyError;

/// Default number of midpoints of the integral defuzzifiers (pyfuzzylite's).
pub const DEFAULT_RESOLUTION: usize = 1000;

/// How a weighted defuzzifier reads each activated term.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WeightedKind {
    /// Infer per term: Constant/Linear/Function as Takagi-Sugeno, monotonic terms as
    /// Tsukamoto, other terms by their membership at the degree.
    Automatic,
    /// `z = term.membership(degree)` (Constant, Linear, Function consequents).
    TakagiSugeno,
    /// `z = term.tsukamoto(degree)` (monotonic consequents).
    Tsukamoto,
}

/// fuzzylite's 7 defuzzifiers.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Defuzzifier {
    /// Centre of area `sum x y / sum y` over the midpoints.
    Centroid { resolution: usize },
    /// The midpoint splitting the area closest to half (mean of ties).
    Bisector { resolution: usize },
    /// Largest midpoint of maximum (positive) degree.
    LargestOfMaximum { resolution: usize },
    /// Mean of the midpoints of maximum (positive) degree.
    MeanOfMaximum { resolution: usize },
    /// Smallest midpoint of maximum (positive) degree.
    SmallestOfMaximum { resolution: usize },
    /// `sum w z / sum w` over the activated terms.
    WeightedAverage { kind: WeightedKind },
    /// `sum w z` over the activated terms.
    WeightedSum { kind: WeightedKind },
}

impl Defuzzifier {
    /// Names accepted in FLL.
    pub const NAMES: [&'static str; 7] = [
        "Centroid",
        "Bisector",
        "LargestOfMaximum",
        "MeanOfMaximum",
        "SmallestOfMaximum",
        "WeightedAverage",
        "WeightedSum",
    ];

    /// Parse the value of an FLL `defuzzifier:` line; `Ok(None)` for `none`.
    pub fn parse(text: &str) -> Result<Option<Self>, FuzzyError> {
        let mut it = text.split_whitespace();
        let Some(name) = it.next() else {
            return Ok(None);
        };
        let param = it.next();
        if let Some(extra) = it.next() {
            return Err(FuzzyError::new(format!(
                "defuzzifier {name}: unexpected '{extra}', expected end of line"
            )));
        }
        let resolution = || -> Result<usize, FuzzyError> {
            match param {
                None => Ok(DEFAULT_RESOLUTION),
                Some(p) => match p.parse::<usize>() {
                    Ok(n) if n > 0 => Ok(n),
                    _ => Err(FuzzyError::new(format!(
                        "defuzzifier {name}: expected a positive whole resolution, found '{p}'"
                    ))),
                },
            }
        };
        let kind = || -> Result<WeightedKind, FuzzyError> {
            match param {
                None | Some("Automatic") => Ok(WeightedKind::Automatic),
                Some("TakagiSugeno") => Ok(WeightedKind::TakagiSugeno),
                Some("Tsukamoto") => Ok(WeightedKind::Tsukamoto),
                Some(p) => Err(FuzzyError::new(format!(
                    "defuzzifier {name}: expected Automatic, TakagiSugeno or Tsukamoto, found '{p}'"
                ))),
            }
        };
        Ok(Some(match name {
            "none" => return Ok(None),
            "Centroid" => Self::Centroid {
                resolution: resolution()?,
            },
            "Bisector" => Self::Bisector {
                resolution: resolution()?,
            },
            "LargestOfMaximum" => Self::LargestOfMaximum {
                resolution: resolution()?,
            },
            "MeanOfMaximum" => Self::MeanOfMaximum {
                resolution: resolution()?,
            },
            "SmallestOfMaximum" => Self::SmallestOfMaximum {
                resolution: resolution()?,
            },
            "WeightedAverage" => Self::WeightedAverage { kind: kind()? },
            "WeightedSum" => Self::WeightedSum { kind: kind()? },
            other => {
                return Err(FuzzyError::new(format!(
                    "unknown defuzzifier '{other}'; expected one of: {}, none",
                    Self::NAMES.join(", ")
                )));
            }
        }))
    }

    /// The FLL name.
    pub fn name(&self) -> &'static str {
        match self {
            Self::Centroid { .. } => "Centroid",
            Self::Bisector { .. } => "Bisector",
            Self::LargestOfMaximum { .. } => "LargestOfMaximum",
            Self::MeanOfMaximum { .. } => "MeanOfMaximum",
            Self::SmallestOfMaximum { .. } => "SmallestOfMaximum",
            Self::WeightedAverage { .. } => "WeightedAverage",
            Self::WeightedSum { .. } => "WeightedSum",
        }
    }

    /// The resolution of an integral defuzzifier, `None` for weighted ones.
    pub fn resolution(&self) -> Option<usize> {
        match *self {
            Self::Centroid { resolution }
            | Self::Bisector { resolution }
            | Self::LargestOfMaximum { resolution }
            | Self::MeanOfMaximum { resolution }
            | Self::SmallestOfMaximum { resolution } => Some(resolution),
            _ => None,
        }
    }

    /// Whether it integrates the aggregated set (Mamdani/Larsen outputs).
    pub fn is_integral(&self) -> bool {
        self.resolution().is_some()
    }

    /// The FLL parameter text (`""` when default).
    pub fn parameters(&self) -> String {
        match *self {
            Self::WeightedAverage { kind } | Self::WeightedSum { kind } => match kind {
                WeightedKind::Automatic => String::new(),
                WeightedKind::TakagiSugeno => "TakagiSugeno".into(),
                WeightedKind::Tsukamoto => "Tsukamoto".into(),
            },
            _ => match self.resolution() {
                Some(r) if r != DEFAULT_RESOLUTION => r.to_string(),
                _ => String::new(),
            },
        }
    }
}

/// Defuzzify sampled memberships `y` at midpoints `x` (same length) with an integral
/// defuzzifier; follows pyfuzzylite's numpy formulas (NaN when the set is empty).
pub(crate) fn integral(kind: &Defuzzifier, x: &[f64], y: &[f64]) -> f64 {
    match kind {
        Defuzzifier::Centroid { .. } => {
            let (mut sxy, mut sy) = (0.0, 0.0);
            for (xi, yi) in x.iter().zip(y) {
                sxy += xi * yi;
                sy += yi;
            }
            sxy / sy
        }
        Defuzzifier::Bisector { .. } => {
            // nancumsum: NaN counts as 0
            let total: f64 = y.iter().map(|v| if v.is_nan() { 0.0 } else { *v }).sum();
            let (mut cum, mut best) = (0.0, f64::INFINITY);
            for v in y {
                cum += if v.is_nan() { 0.0 } else { *v };
                let d = (cum / total - 0.5).abs();
                if d.is_nan() {
                    return f64::NAN;
                }
                if d < best {
                    best = d;
                }
            }
            let (mut cum, mut sum, mut n) = (0.0, 0.0, 0usize);
            for (xi, v) in x.iter().zip(y) {
                cum += if v.is_nan() { 0.0 } else { *v };
                if (cum / total - 0.5).abs() == best {
                    sum += xi;
                    n += 1;
                }
            }
            if n == 0 { f64::NAN } else { sum / n as f64 }
        }
        Defuzzifier::LargestOfMaximum { .. }
        | Defuzzifier::MeanOfMaximum { .. }
        | Defuzzifier::SmallestOfMaximum { .. } => {
            let mut ymax = f64::NEG_INFINITY;
            for v in y {
                if v.is_nan() {
                    return f64::NAN;
                }
                ymax = ymax.max(*v);
            }
            let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0usize);
            for (xi, v) in x.iter().zip(y) {
                if *v > 0.0 && *v == ymax {
                    lo = lo.min(*xi);
                    hi = hi.max(*xi);
                    sum += xi;
                    n += 1;
                }
            }
            if n == 0 {
                return f64::NAN;
            }
            match kind {
                Defuzzifier::LargestOfMaximum { .. } => hi,
                Defuzzifier::SmallestOfMaximum { .. } => lo,
                _ => sum / n as f64,
            }
        }
        _ => f64::NAN,
    }
}
