//! FQL's own fuzzy partition of the input space (kept apart from the full engine in
//! `crate::fuzzy` so the learner has no dependency on it).
//!
//! Each input has `k >= 1` terms given by their peaks `c_0 < c_1 < ... < c_{k-1}`: a left
//! shoulder (1 below `c_0`, down to 0 at `c_1`), triangles `(c_{j-1}, c_j, c_{j+1})` and a
//! right shoulder. They form a *strong* partition (degrees sum to 1 at every x), so at most
//! two adjacent terms per input are nonzero. A rule takes one term per input; its
//! strength is the product t-norm of the terms' degrees, and only the (at most `2^n`)
//! rules with a nonzero strength are enumerated, into a [`Firing`] allocated once.
//!
//! To feed FQL from the fuzzy engine later, build a [`Firing`] from the engine's rule
//! activations with [`Firing::set_strengths`]: FQL only sees `(rule index, phi)` pairs.

use thiserror::Error;

/// Most inputs a partition takes (2^16 nonzero rules at worst).
pub const MAX_INPUTS: usize = 16;

/// Bad partition set-up or input.
#[derive(Debug, Error, PartialEq)]
pub enum PartitionError {
    /// The terms of an input are not strictly increasing finite peaks.
    #[error("fuzzy partition, input '{input}': {reason}")]
    Terms {
        /// Input name.
        input: String,
        /// What is wrong and how to fix it.
        reason: String,
    },
    /// The partition has no input or too many.
    #[error("fuzzy partition: {0} inputs given; use 1..={MAX_INPUTS}")]
    InputCount(usize),
    /// Wrong input length.
    #[error("fuzzy partition: got {got} input values, the partition has {want} inputs")]
    Arity {
        /// Values given.
        got: usize,
        /// Inputs expected.
        want: usize,
    },
    /// An input value is NaN or infinite.
    #[error("fuzzy partition: input '{input}' = {value} is not finite")]
    NotFinite {
        /// Input name.
        input: String,
        /// The value.
        value: f64,
    },
    /// A rule index is outside the rule base, or strengths do not sum to > 0.
    #[error("firing: {0}")]
    Firing(String),
}

/// One input's terms, by their peaks (in the input's unit).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct InputTerms {
    /// Input name, e.g. `"theta"`.
    pub name: String,
    /// Term peaks, strictly increasing.
    pub peaks: Vec<f64>,
}

impl InputTerms {
    /// Named input with the given peaks.
    pub fn new(name: impl Into<String>, peaks: Vec<f64>) -> Self {
        Self {
            name: name.into(),
            peaks,
        }
    }

    /// `k` evenly spaced peaks from `low` to `high` (`k = 1` puts one term at the middle).
    pub fn uniform(name: impl Into<String>, low: f64, high: f64, k: usize) -> Self {
        let peaks = if k <= 1 {
            vec![0.5 * (low + high)]
        } else {
            (0..k)
                .map(|j| low + (high - low) * j as f64 / (k - 1) as f64)
                .collect()
        };
        Self::new(name, peaks)
    }

    /// The (at most two) nonzero terms at `x`: `[(term, degree); 2]` and how many.
    #[inline]
    fn degrees(&self, x: f64) -> ([(usize, f64); 2], usize) {
        let p = &self.peaks;
        let k = p.len();
        if k == 1 || x <= p[0] {
            return ([(0, 1.0), (0, 0.0)], 1);
        }
        if x >= p[k - 1] {
            return ([(k - 1, 1.0), (0, 0.0)], 1);
        }
        // Largest j with p[j] <= x (peaks are few: a linear scan beats bisection).
        let mut j = 0;
        while j + 1 < k && p[j + 1] <= x {
            j += 1;
        }
        let hi = (x - p[j]) / (p[j + 1] - p[j]);
        if hi == 0.0 {
            ([(j, 1.0), (0, 0.0)], 1)
        } else {
            ([(j, 1.0 - hi), (j + 1, hi)], 2)
        }
    }

    /// Membership degree of term `t` at `x` (for inspection and tests).
    pub fn degree(&self, t: usize, x: f64) -> f64 {
        let (d, n) = self.degrees(x);
        d[..n]
            .iter()
            .find(|(j, _)| *j == t)
            .map_or(0.0, |(_, m)| *m)
    }
}

/// A grid partition: rule index = mixed radix of the term indices, first input slowest.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FuzzyPartition {
    inputs: Vec<InputTerms>,
}

impl FuzzyPartition {
    /// Check and build a partition.
    pub fn new(inputs: Vec<InputTerms>) -> Result<Self, PartitionError> {
        if inputs.is_empty() || inputs.len() > MAX_INPUTS {
            return Err(PartitionError::InputCount(inputs.len()));
        }
        for inp in &inputs {
            let bad = |reason: String| {
                Err(PartitionError::Terms {
                    input: inp.name.clone(),
                    reason,
                })
            };
            if inp.peaks.is_empty() {
                return bad("no terms; give at least one peak".into());
            }
            if inp.peaks.iter().any(|p| !p.is_finite()) {
                return bad(format!("peaks {:?} must be finite", inp.peaks));
            }
            if inp.peaks.windows(2).any(|w| w[1] <= w[0]) {
                return bad(format!("peaks {:?} must be strictly increasing", inp.peaks));
            }
        }
        Ok(Self { inputs })
    }

    /// The inputs and their terms.
    pub fn inputs(&self) -> &[InputTerms] {
        &self.inputs
    }

    /// Number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.inputs.len()
    }

    /// Number of rules (product of the term counts).
    pub fn n_rules(&self) -> usize {
        self.inputs.iter().map(|i| i.peaks.len()).product()
    }

    /// The term index of each input in rule `rule` (written into `out`).
    pub fn rule_terms(&self, mut rule: usize, out: &mut [usize]) {
        for (d, inp) in self.inputs.iter().enumerate().rev() {
            let k = inp.peaks.len();
            if d < out.len() {
                out[d] = rule % k;
            }
            rule /= k;
        }
    }

    /// A firing buffer sized for this partition (allocate once, reuse every step).
    pub fn firing_buffer(&self) -> Firing {
        let cap = 1usize << self.inputs.len().min(MAX_INPUTS);
        Firing {
            rules: Vec::with_capacity(cap),
            phi: Vec::with_capacity(cap),
            n_rules: self.n_rules(),
        }
    }

    /// Fire the rule base at `x`: the nonzero rules and their normalised strengths phi.
    /// Allocates nothing when `out` came from [`Self::firing_buffer`].
    pub fn fire(&self, x: &[f64], out: &mut Firing) -> Result<(), PartitionError> {
        let n = self.inputs.len();
        if x.len() != n {
            return Err(PartitionError::Arity {
                got: x.len(),
                want: n,
            });
        }
        let mut terms = [[(0usize, 0.0f64); 2]; MAX_INPUTS];
        let mut counts = [0usize; MAX_INPUTS];
        for (d, (inp, &v)) in self.inputs.iter().zip(x).enumerate() {
            if !v.is_finite() {
                return Err(PartitionError::NotFinite {
                    input: inp.name.clone(),
                    value: v,
                });
            }
            (terms[d], counts[d]) = self.inputs[d].degrees(v);
        }
        out.rules.clear();
        out.phi.clear();
        out.n_rules = self.n_rules();
        // Odometer over the chosen terms of each input.
        let mut pick = [0usize; MAX_INPUTS];
        let mut total = 0.0;
        loop {
            let mut rule = 0usize;
            let mut alpha = 1.0;
            for d in 0..n {
                let (t, m) = terms[d][pick[d]];
                rule = rule * self.inputs[d].peaks.len() + t;
                alpha *= m;
            }
            if alpha > 0.0 {
                out.rules.push(rule);
                out.phi.push(alpha);
                total += alpha;
            }
            let mut d = n;
            loop {
                if d == 0 {
                    return out.normalise(total);
                }
                d -= 1;
                pick[d] += 1;
                if pick[d] < counts[d] {
                    break;
                }
                pick[d] = 0;
            }
        }
    }
}

/// The nonzero rules of one evaluation and their normalised strengths phi (sum 1).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Firing {
    rules: Vec<usize>,
    phi: Vec<f64>,
    n_rules: usize,
}

impl Firing {
    /// An empty firing over `n_rules` rules with room for `capacity` nonzero ones.
    pub fn with_capacity(n_rules: usize, capacity: usize) -> Self {
        Self {
            rules: Vec::with_capacity(capacity),
            phi: Vec::with_capacity(capacity),
            n_rules,
        }
    }

    /// Set from raw rule strengths alpha (e.g. the fuzzy engine's activation degrees);
    /// zeros are dropped and the rest normalised. Allocates only past the capacity.
    pub fn set_strengths(
        &mut self,
        strengths: impl IntoIterator<Item = (usize, f64)>,
    ) -> Result<(), PartitionError> {
        self.rules.clear();
        self.phi.clear();
        let mut total = 0.0;
        for (r, a) in strengths {
            if r >= self.n_rules {
                return Err(PartitionError::Firing(format!(
                    "rule {r} is outside 0..{}",
                    self.n_rules
                )));
            }
            if !a.is_finite() || a < 0.0 {
                return Err(PartitionError::Firing(format!(
                    "rule {r} strength {a} must be finite and >= 0"
                )));
            }
            if a > 0.0 {
                self.rules.push(r);
                self.phi.push(a);
                total += a;
            }
        }
        self.normalise(total)
    }

    fn normalise(&mut self, total: f64) -> Result<(), PartitionError> {
        if total <= 0.0 {
            return Err(PartitionError::Firing(
                "no rule fires (all strengths are 0)".into(),
            ));
        }
        let inv = 1.0 / total;
        for p in &mut self.phi {
            *p *= inv;
        }
        Ok(())
    }

    /// Copy another firing into this one, reusing this one's buffers (no allocation
    /// within capacity; derived `clone_from` would reallocate).
    pub fn copy_from(&mut self, other: &Firing) {
        self.rules.clear();
        self.rules.extend_from_slice(&other.rules);
        self.phi.clear();
        self.phi.extend_from_slice(&other.phi);
        self.n_rules = other.n_rules;
    }

    /// Indices of the rules that fire.
    pub fn rules(&self) -> &[usize] {
        &self.rules
    }

    /// Their normalised strengths, same order.
    pub fn phi(&self) -> &[f64] {
        &self.phi
    }

    /// Size of the rule base.
    pub fn n_rules(&self) -> usize {
        self.n_rules
    }

    /// `(rule, phi)` pairs.
    pub fn iter(&self) -> impl Iterator<Item = (usize, f64)> + '_ {
        self.rules.iter().copied().zip(self.phi.iter().copied())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    /// Textbook triangle / shoulder membership, written independently of `degrees`.
    fn naive(peaks: &[f64], j: usize, x: f64) -> f64 {
        let k = peaks.len();
        if k == 1 {
            return 1.0;
        }
        let left = if j == 0 {
            1.0
        } else {
            ((x - peaks[j - 1]) / (peaks[j] - peaks[j - 1])).clamp(0.0, 1.0)
        };
        let right = if j == k - 1 {
            1.0
        } else {
            ((peaks[j + 1] - x) / (peaks[j + 1] - peaks[j])).clamp(0.0, 1.0)
        };
        left.min(right)
    }

    fn input() -> impl Strategy<Value = Vec<f64>> {
        prop::collection::vec(0.1f64..2.0, 1..6).prop_map(|gaps| {
            let mut c = -2.0;
            gaps.iter()
                .map(|g| {
                    c += g;
                    c
                })
                .collect()
        })
    }

    proptest! {
        #[test]
        fn strong_partition_product_tnorm(
            peaks in prop::collection::vec(input(), 1..5),
            xs in prop::collection::vec(-4.0f64..4.0, 4),
        ) {
            let inputs: Vec<InputTerms> = peaks.iter().enumerate()
                .map(|(d, p)| InputTerms::new(format!("x{d}"), p.clone())).collect();
            let part = FuzzyPartition::new(inputs).unwrap();
            let x = &xs[..part.n_inputs()];
            let mut f = part.firing_buffer();
            part.fire(x, &mut f).unwrap();
            prop_assert!(f.rules().len() <= 1 << part.n_inputs());
            prop_assert!((f.phi().iter().sum::<f64>() - 1.0).abs() < 1e-12);
            // Each nonzero rule's phi is the product of its terms' naive degrees, and
            // every rule left out has a zero product.
            let mut terms = vec![0; part.n_inputs()];
            let mut listed = 0;
            for rule in 0..part.n_rules() {
                part.rule_terms(rule, &mut terms);
                let alpha: f64 = terms.iter().enumerate().map(|(d, &t)| naive(&peaks[d], t, x[d])).product();
                match f.rules().iter().position(|&r| r == rule) {
                    Some(k) => { prop_assert!((f.phi()[k] - alpha).abs() < 1e-12); listed += 1; }
                    None => prop_assert!(alpha == 0.0, "rule {rule} alpha {alpha} missing"),
                }
            }
            prop_assert_eq!(listed, f.rules().len());
        }
    }

    #[test]
    fn bad_partitions_and_inputs_are_refused() {
        assert!(FuzzyPartition::new(vec![]).is_err());
        assert!(FuzzyPartition::new(vec![InputTerms::new("a", vec![1.0, 1.0])]).is_err());
        assert!(FuzzyPartition::new(vec![InputTerms::new("a", vec![f64::NAN])]).is_err());
        let p = FuzzyPartition::new(vec![InputTerms::new("a", vec![0.0, 1.0])]).unwrap();
        let mut f = p.firing_buffer();
        assert!(matches!(
            p.fire(&[0.5, 0.5], &mut f),
            Err(PartitionError::Arity { .. })
        ));
        let e = p.fire(&[f64::INFINITY], &mut f).unwrap_err();
        assert!(e.to_string().contains("'a'"), "{e}");
        assert!(f.set_strengths([(2, 0.5)]).is_err());
        assert!(f.set_strengths([(0, 0.0), (1, 0.0)]).is_err());
        f.set_strengths([(0, 0.2), (1, 0.6)]).unwrap();
        assert_eq!(f.rules(), &[0, 1]);
        assert!((f.phi()[1] - 0.75).abs() < 1e-12);
    }
}
