//! A checked JSON-LD context document held inline (no allocation between a producer's
//! socket and the bus side).

/// The IRI under which Ambit's JSON-LD `@context` is known; documents say
/// `"@context": AMBIT_CONTEXT_IRI` (the same IRI the bus's context messages use).
pub const AMBIT_CONTEXT_IRI: &str = "https://ambit.invalid/context/ambit.jsonld";

/// Largest document held, bytes (what one context message on the bus carries).
pub const CONTEXT_CAPACITY: usize = 4096;

/// A UTF-8 JSON-LD document of at most [`CONTEXT_CAPACITY`] bytes, as the producer sent
/// it, and when it arrived.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ContextDocument {
    /// Arrival time on the receiver's clock, ns (0 until set).
    pub stamp_ns: u64,
    len: usize,
    data: [u8; CONTEXT_CAPACITY],
}

impl Default for ContextDocument {
    /// An empty document.
    fn default() -> Self {
        Self {
            stamp_ns: 0,
            len: 0,
            data: [0; CONTEXT_CAPACITY],
        }
    }
}

impl ContextDocument {
    /// The document's text.
    pub fn as_str(&self) -> &str {
        // Only whole `&str`s are stored, so this is always valid UTF-8.
        core::str::from_utf8(&self.data[..self.len]).unwrap_or_default()
    }

    /// Replaces the text (zeroing the unused tail); `false`, leaving `self` unchanged,
    /// if it exceeds [`CONTEXT_CAPACITY`] bytes.
    pub fn set(&mut self, text: &str) -> bool {
        let n = text.len();
        if n > CONTEXT_CAPACITY {
            return false;
        }
        self.data[..n].copy_from_slice(text.as_bytes());
        self.data[n..].fill(0);
        self.len = n;
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn holds_text_up_to_capacity() {
        let mut d = ContextDocument::default();
        assert_eq!(d.as_str(), "");
        assert!(d.set("{\"a\":\"é\"}"));
        assert_eq!(d.as_str(), "{\"a\":\"é\"}");
        assert!(d.set("{}"));
        assert_eq!(d.as_str(), "{}");
        assert!(!d.set(&"x".repeat(CONTEXT_CAPACITY + 1)));
        assert_eq!(d.as_str(), "{}");
        assert!(d.set(&"x".repeat(CONTEXT_CAPACITY)));
        assert_eq!(d.as_str().len(), CONTEXT_CAPACITY);
    }
}
