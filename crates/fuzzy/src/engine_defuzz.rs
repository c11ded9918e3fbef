//! Defuzzification of a [`FuzzyEngine`]'s outputs: weighted (Takagi-Sugeno, Tsukamoto)
//! and integral (midpoint rule, over precomputed samples when possible).

use super::defuzzifier::{self, Defuzzifier};
use super::engine::{FuzzyEngine, Table, aggregate};
use super::norm::{SNorm, TNorm, np_max};

/// Centroid sums `(sum x y, sum y)` over `x` (midpoints `lo..lo + x.len()`, the union
/// of the groups' supports) of the aggregated set `y = max_g T(d_g, m_g)`, in few passes:
/// the widest group writes `y` over its support (the rest of the range is zeroed), the
/// others take the maximum over their supports, and the last one is fused with the sums
/// over the whole range (zeros outside its support leave the maximum unchanged).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn max_centroid(
    x: &[f64],
    y: &mut [f64],
    table: &Table,
    res: usize,
    lo: usize,
    groups: &[usize],
    degree: &[f64],
    imp: impl Fn(f64, f64) -> f64,
) -> (f64, f64) {
    let n = x.len();
    let samples = &table.samples;
    let y = &mut y[..n];
    let width = |t: usize| table.support[t].1.saturating_sub(table.support[t].0);
    let Some(widest) = (0..groups.len()).max_by_key(|&g| width(groups[g])) else {
        return (0.0, 0.0);
    };
    let last = if groups.len() == 1 {
        widest
    } else if widest == groups.len() - 1 {
        groups.len() - 2
    } else {
        groups.len() - 1
    };
    if groups.len() == 1 {
        y.iter_mut().for_each(|v| *v = 0.0);
    } else {
        let t = groups[widest];
        let (l, h) = table.support[t];
        let (l, h) = (l.max(lo) - lo, h.min(lo + n).max(lo) - lo);
        y[..l].iter_mut().for_each(|v| *v = 0.0);
        y[h..].iter_mut().for_each(|v| *v = 0.0);
        let d = degree[t];
        for (yv, m) in y[l..h]
            .iter_mut()
            .zip(&samples[t * res + lo + l..t * res + lo + h])
        {
            *yv = imp(d, *m);
        }
        for (g, &t) in groups.iter().enumerate() {
            if g == widest || g == last {
                continue;
            }
            // cut to the integrated range: a term that is zero everywhere has the
            // empty support (0, 0), which may lie outside it
            let (l, h) = table.support[t];
            let (l, h) = (l.max(lo) - lo, h.min(lo + n).max(lo) - lo);
            let d = degree[t];
            for (yv, m) in y[l..h]
                .iter_mut()
                .zip(&samples[t * res + lo + l..t * res + lo + h])
            {
                let v = imp(d, *m);
                *yv = if v > *yv { v } else { *yv };
            }
        }
    }
    // the last group fused with the sums over its support, plain sums elsewhere
    let t = groups[last];
    let d = degree[t];
    let (l, h) = table.support[t];
    let (l, h) = (l.max(lo) - lo, h.min(lo + n).max(lo) - lo);
    let (mut sxy, mut sy) = ([0.0; 8], [0.0; 8]);
    defuzzifier::accumulate_sums(&x[..l], &y[..l], &mut sxy, &mut sy);
    defuzzifier::accumulate_sums(&x[h..], &y[h..], &mut sxy, &mut sy);
    let r = &samples[t * res + lo + l..t * res + lo + h];
    let (x, y) = (&x[l..h], &y[l..h]);
    let xc = x.chunks_exact(8);
    let yc = y.chunks_exact(8);
    let rc = r.chunks_exact(8);
    let (xr, yr, rr) = (xc.remainder(), yc.remainder(), rc.remainder());
    for ((xs, ys), ms) in xc.zip(yc).zip(rc) {
        for k in 0..8 {
            let v = imp(d, ms[k]);
            let yv = if v > ys[k] { v } else { ys[k] };
            sxy[k] += xs[k] * yv;
            sy[k] += yv;
        }
    }
    for (k, ((xi, yi), m)) in xr.iter().zip(yr).zip(rr).enumerate() {
        let v = imp(d, *m);
        let yv = if v > *yi { v } else { *yi };
        sxy[k] += xi * yv;
        sy[k] += yv;
    }
    (defuzzifier::fold_lanes(sxy), defuzzifier::fold_lanes(sy))
}

impl FuzzyEngine {
    pub(super) fn defuzzify(&mut self, o: usize) {
        let var = &self.def.outputs[o];
        if !var.enabled {
            return;
        }
        let Some(defuzz) = var.defuzzifier else {
            return;
        };
        let raw = if defuzz.is_integral() {
            self.integrate(o, &defuzz)
        } else {
            self.weighted(o, &defuzz)
        };
        let var = &self.def.outputs[o];
        let previous = self.values[self.n_in + o];
        let mut v = raw;
        if var.lock_previous && v.is_nan() {
            v = previous;
        }
        if v.is_nan() && !var.default_value.is_nan() {
            v = var.default_value;
        }
        if var.lock_range {
            v = v.max(var.minimum).min(var.maximum);
        }
        self.values[self.n_in + o] = v;
    }

    fn group(&mut self, o: usize) {
        let aggregation = self.def.outputs[o].aggregation.as_ref();
        let st = &mut self.outputs[o];
        for &t in &st.group_order {
            st.group_seen[t] = false;
        }
        st.group_order.clear();
        for a in &st.activated {
            if !st.group_seen[a.term] {
                st.group_seen[a.term] = true;
                st.group_order.push(a.term);
                st.group_degree[a.term] = a.degree;
            } else {
                let prev = st.group_degree[a.term];
                st.group_degree[a.term] = aggregate(prev, a.degree, aggregation);
            }
        }
    }

    fn weighted(&mut self, o: usize, defuzz: &Defuzzifier) -> f64 {
        if self.outputs[o].activated.is_empty() {
            return f64::NAN;
        }
        self.group(o);
        let var = &self.def.outputs[o];
        let st = &self.outputs[o];
        let (mut ws, mut w) = (0.0, 0.0);
        for &t in &st.group_order {
            let d = st.group_degree[t];
            let term = &var.terms[t];
            let z = if st.tsukamoto[t] {
                term.tsukamoto(d)
            } else {
                term.membership(d, &self.values, self.n_in)
            };
            ws += d * z;
            w += d;
        }
        let avg = ws / w;
        match defuzz {
            Defuzzifier::WeightedSum { .. } => avg * w,
            _ => avg,
        }
    }

    fn integrate(&mut self, o: usize, defuzz: &Defuzzifier) -> f64 {
        if self.outputs[o].activated.is_empty() {
            return f64::NAN;
        }
        let builtin_agg = self.def.outputs[o]
            .aggregation
            .as_ref()
            .is_some_and(|s| !matches!(s, SNorm::Function(_) | SNorm::Lambda(_)));
        let fast = builtin_agg
            && self.outputs[o].table.is_some()
            && self.outputs[o]
                .implication
                .as_ref()
                .is_some_and(|t| !matches!(t, TNorm::Function(_) | TNorm::Lambda(_)));
        let max_agg = matches!(self.def.outputs[o].aggregation, Some(SNorm::Maximum));
        if fast && max_agg {
            self.group(o);
        }
        let Self {
            def,
            outputs,
            values,
            n_in,
            ..
        } = self;
        let var = &def.outputs[o];
        let st = &mut outputs[o];
        let Some(agg) = var.aggregation.as_ref() else {
            return f64::NAN;
        };
        if fast {
            let (Some(table), Some(implication)) = (st.table.as_ref(), st.implication.as_ref())
            else {
                return f64::NAN;
            };
            let res = st.x.len();
            // the range to integrate: the union of the fired terms' supports (or everything)
            let (mut lo, mut hi) = (res, 0);
            if !matches!(defuzz, Defuzzifier::Bisector { .. }) {
                for a in &st.activated {
                    let (l, h) = table.support[a.term];
                    if l < h {
                        lo = lo.min(l);
                        hi = hi.max(h);
                    }
                }
                if lo >= hi {
                    return f64::NAN;
                }
            } else {
                (lo, hi) = (0, res);
            }
            if max_agg && matches!(defuzz, Defuzzifier::Centroid { .. }) {
                let (groups, degree) = (&st.group_order[..], &st.group_degree[..]);
                let (x, y) = (&st.x[lo..hi], &mut st.y[lo..hi]);
                let (sxy, sy) = match implication {
                    TNorm::Minimum => max_centroid(x, y, table, res, lo, groups, degree, |d, m| {
                        if d < m { d } else { m }
                    }),
                    TNorm::AlgebraicProduct => {
                        max_centroid(x, y, table, res, lo, groups, degree, |d, m| d * m)
                    }
                    imp => max_centroid(x, y, table, res, lo, groups, degree, |d, m| {
                        imp.compute(d, m)
                    }),
                };
                return sxy / sy;
            }
            st.y[lo..hi].iter_mut().for_each(|v| *v = 0.0);
            let y = &mut st.y;
            if max_agg {
                // max_r T(d_r, m) = T(max_r d_r, m) for any t-norm (monotone): group first
                for &t in &st.group_order {
                    let d = st.group_degree[t];
                    let (l, h) = table.support[t];
                    let row = &table.samples[t * res + l..t * res + h];
                    let ys = &mut y[l..h];
                    match implication {
                        // plain comparisons compile to minpd/maxpd; samples are finite here
                        TNorm::Minimum => ys.iter_mut().zip(row).for_each(|(yv, m)| {
                            let t = if d < *m { d } else { *m };
                            *yv = if t > *yv { t } else { *yv };
                        }),
                        TNorm::AlgebraicProduct => ys.iter_mut().zip(row).for_each(|(yv, m)| {
                            let t = d * m;
                            *yv = if t > *yv { t } else { *yv };
                        }),
                        imp => ys
                            .iter_mut()
                            .zip(row)
                            .for_each(|(yv, m)| *yv = np_max(*yv, imp.compute(d, *m))),
                    }
                }
            } else {
                for a in &st.activated {
                    let (l, h) = table.support[a.term];
                    let row = &table.samples[a.term * res + l..a.term * res + h];
                    let d = a.degree;
                    y[l..h]
                        .iter_mut()
                        .zip(row)
                        .for_each(|(yv, m)| *yv = agg.compute(*yv, implication.compute(d, *m)));
                }
            }
            return defuzzifier::integral(defuzz, &st.x[lo..hi], &st.y[lo..hi]);
        }
        // General path: evaluate every fired term at every midpoint, in rule order.
        for (i, &xi) in st.x.iter().enumerate() {
            let mut yv = 0.0;
            for a in &st.activated {
                let m = var.terms[a.term].membership(xi, values, *n_in);
                let v = def.blocks[a.block]
                    .implication
                    .as_ref()
                    .map_or(f64::NAN, |t| t.compute(a.degree, m));
                yv = agg.compute(yv, v);
            }
            st.y[i] = yv;
        }
        defuzzifier::integral(defuzz, &st.x, &st.y)
    }
}
