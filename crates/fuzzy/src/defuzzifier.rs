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

/// Eight-lane accumulators of `(sum x y, sum y)`: independent lanes let the loop
/// vectorise and make the rounding resemble numpy's pairwise sum more than a single
/// running sum does. The one implementation of the Centroid sums, also used by the
/// engine's fused fast path.
pub(crate) type Lanes = [f64; 8];

/// Add `sum x y` and `sum y` over `x`, `y` (same length) into the lanes.
#[inline(always)]
pub(crate) fn accumulate_sums(x: &[f64], y: &[f64], sxy: &mut Lanes, sy: &mut Lanes) {
    let xc = x.chunks_exact(8);
    let yc = y.chunks_exact(8);
    let (xr, yr) = (xc.remainder(), yc.remainder());
    for (xs, ys) in xc.zip(yc) {
        for k in 0..8 {
            sxy[k] += xs[k] * ys[k];
            sy[k] += ys[k];
        }
    }
    for (k, (xi, yi)) in xr.iter().zip(yr).enumerate() {
        sxy[k] += xi * yi;
        sy[k] += yi;
    }
}

/// The total of the lanes, summed pairwise.
#[inline(always)]
pub(crate) fn fold_lanes(a: Lanes) -> f64 {
    ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
}

/// `(sum x y, sum y)` over `x`, `y` (same length).
#[inline]
fn weighted_sums(x: &[f64], y: &[f64]) -> (f64, f64) {
    let (mut sxy, mut sy) = ([0.0; 8], [0.0; 8]);
    accumulate_sums(x, y, &mut sxy, &mut sy);
    (fold_lanes(sxy), fold_lanes(sy))
}

/// Largest value (NaN if any value is NaN), vectorisable.
#[inline]
fn max_of(y: &[f64]) -> f64 {
    let mut m = [f64::NEG_INFINITY; 8];
    let mut nan = [false; 8];
    let yc = y.chunks_exact(8);
    let yr = yc.remainder();
    for ys in yc {
        for k in 0..8 {
            m[k] = if ys[k] > m[k] { ys[k] } else { m[k] };
            nan[k] |= ys[k].is_nan();
        }
    }
    for (k, v) in yr.iter().enumerate() {
        m[k] = if *v > m[k] { *v } else { m[k] };
        nan[k] |= v.is_nan();
    }
    if nan.iter().any(|n| *n) {
        return f64::NAN;
    }
    m.iter()
        .fold(f64::NEG_INFINITY, |a, b| if *b > a { *b } else { a })
}

/// Defuzzify sampled memberships `y` at midpoints `x` (same length) with an integral
/// defuzzifier; follows pyfuzzylite's numpy formulas (NaN when the set is empty).
///
/// For Centroid and the maximum-based methods the slices may be cut to any range that
/// holds every non-zero `y`: zeros add nothing to the sums and never reach the maximum
/// (which must be positive). Bisector needs the whole range.
pub(crate) fn integral(kind: &Defuzzifier, x: &[f64], y: &[f64]) -> f64 {
    match kind {
        Defuzzifier::Centroid { .. } => {
            let (sxy, sy) = weighted_sums(x, y);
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
            let ymax = max_of(y);
            if ymax.is_nan() || ymax <= 0.0 {
                return f64::NAN;
            }
            match kind {
                Defuzzifier::LargestOfMaximum { .. } => y
                    .iter()
                    .rposition(|v| *v == ymax)
                    .map_or(f64::NAN, |i| x[i]),
                Defuzzifier::SmallestOfMaximum { .. } => {
                    y.iter().position(|v| *v == ymax).map_or(f64::NAN, |i| x[i])
                }
                _ => {
                    let mut sum = [0.0f64; 8];
                    let mut n = [0.0f64; 8];
                    let xc = x.chunks_exact(8);
                    let yc = y.chunks_exact(8);
                    let (xr, yr) = (xc.remainder(), yc.remainder());
                    for (xs, ys) in xc.zip(yc) {
                        for k in 0..8 {
                            let hit = if ys[k] == ymax { 1.0 } else { 0.0 };
                            sum[k] += hit * xs[k];
                            n[k] += hit;
                        }
                    }
                    for (k, (xi, v)) in xr.iter().zip(yr).enumerate() {
                        let hit = if *v == ymax { 1.0 } else { 0.0 };
                        sum[k] += hit * xi;
                        n[k] += hit;
                    }
                    sum.iter().sum::<f64>() / n.iter().sum::<f64>()
                }
            }
        }
        _ => f64::NAN,
    }
}
