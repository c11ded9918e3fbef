//! Membership degrees of the 23 kinds and the Tsukamoto inverses of the monotonic ones.

use super::{Term, TermKind};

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
