//! Firing strengths of a fuzzy rule base, one evaluation.

use crate::Header;
use crate::validate::{Validate, ValidationError, in_range};
use iceoryx2_bb_derive_macros::ZeroCopySend;
use iceoryx2_bb_elementary_traits::zero_copy_send::ZeroCopySend;
use serde::de::Error as _;
use serde::{Deserialize, Deserializer, Serialize, Serializer};

/// Largest rule base a [`FuzzyActivation`] carries (e.g. 3 inputs x 5 terms = 125).
pub const MAX_RULES: usize = 128;

/// Rule firing strengths `alpha_i` in `[0, 1]` of one fuzzy inference, rule order of
/// the engine; the first `count` entries are meaningful, the rest 0. FQL's
/// `phi_i = alpha_i / sum(alpha)` follows from them.
///
/// C layout (1056 bytes, align 8):
/// ```c
/// struct ambit_FuzzyActivation { ambit_Header header; uint32_t count; uint32_t reserved;
///                                double strengths[128]; };
/// ```
/// JSON form: `{"header":{..},"strengths":[first count values]}`.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend)]
#[type_name("ambit::FuzzyActivation")]
pub struct FuzzyActivation {
    /// Common header.
    pub header: Header,
    /// Meaningful entries of `strengths` (at most 128).
    pub count: u32,
    /// Explicit padding, always 0.
    pub reserved: u32,
    /// Firing strengths, `[0, 1]`.
    pub strengths: [f64; MAX_RULES],
}

crate::impl_message!(FuzzyActivation, "ambit::FuzzyActivation");

impl Default for FuzzyActivation {
    fn default() -> Self {
        Self {
            header: Header::default(),
            count: 0,
            reserved: 0,
            strengths: [0.0; MAX_RULES],
        }
    }
}

impl FuzzyActivation {
    /// The meaningful strengths (`strengths[..count]`, clamped to 128).
    pub fn active(&self) -> &[f64] {
        &self.strengths[..(self.count as usize).min(MAX_RULES)]
    }

    /// Sets the strengths from a slice; `Err` (and nothing changed) if it is longer than
    /// [`MAX_RULES`].
    pub fn set(&mut self, strengths: &[f64]) -> Result<(), ValidationError> {
        if strengths.len() > MAX_RULES {
            return Err(ValidationError::OutOfRange {
                field: "strengths.len()".into(),
                value: strengths.len() as f64,
                min: 0.0,
                max: MAX_RULES as f64,
                unit: "rules",
            });
        }
        self.strengths[..strengths.len()].copy_from_slice(strengths);
        self.strengths[strengths.len()..].fill(0.0);
        self.count = strengths.len() as u32;
        Ok(())
    }
}

impl Validate for FuzzyActivation {
    fn validate(&self) -> Result<(), ValidationError> {
        in_range(
            f64::from(self.count),
            0.0,
            MAX_RULES as f64,
            "rules",
            || "count".into(),
        )?;
        for (i, &a) in self.active().iter().enumerate() {
            in_range(a, 0.0, 1.0, "(degree)", || format!("strengths[{i}]"))?;
        }
        Ok(())
    }
}

#[derive(Serialize)]
struct Ref<'a> {
    header: Header,
    strengths: &'a [f64],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct Owned {
    header: Header,
    strengths: Vec<f64>,
}

impl Serialize for FuzzyActivation {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        Ref {
            header: self.header,
            strengths: self.active(),
        }
        .serialize(s)
    }
}

impl<'de> Deserialize<'de> for FuzzyActivation {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        let o = Owned::deserialize(d)?;
        let mut m = Self {
            header: o.header,
            ..Self::default()
        };
        m.set(&o.strengths).map_err(D::Error::custom)?;
        Ok(m)
    }
}
