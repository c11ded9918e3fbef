//! A token-bucket rate limiter: the context middleware's "up to 1000 messages per
//! second" (paper, Fig. 10), configurable and possibly off.
//!
//! Policy for the excess: a message that finds the bucket empty is rejected at once
//! (never queued, so accepted messages keep their latency) and counted; the ingress
//! answers it with an error frame `{"error":"throttled",...}`. A producer sending at
//! or below the rate never sees a rejection, since the bucket refills continuously and
//! holds a burst of `burst` messages for jitter.

use core::fmt;
use serde::de::{self, Deserializer, Visitor};
use serde::{Deserialize, Serialize, Serializer};

/// A rate in messages per second, or no limit. TOML/JSON: a number, or `"off"`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Rate {
    /// No limit.
    Off,
    /// At most this many messages per second (> 0).
    PerSecond(f64),
}

impl Default for Rate {
    /// 1000 msg/s, the paper's throttle.
    fn default() -> Self {
        Rate::PerSecond(1000.0)
    }
}

impl<'de> Deserialize<'de> for Rate {
    fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl Visitor<'_> for V {
            type Value = Rate;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a rate in messages per second (> 0), or \"off\"")
            }
            fn visit_f64<E: de::Error>(self, v: f64) -> Result<Rate, E> {
                if v.is_finite() && v > 0.0 {
                    Ok(Rate::PerSecond(v))
                } else {
                    Err(E::invalid_value(de::Unexpected::Float(v), &self))
                }
            }
            fn visit_u64<E: de::Error>(self, v: u64) -> Result<Rate, E> {
                self.visit_f64(v as f64)
            }
            fn visit_i64<E: de::Error>(self, v: i64) -> Result<Rate, E> {
                self.visit_f64(v as f64)
            }
            fn visit_str<E: de::Error>(self, v: &str) -> Result<Rate, E> {
                if v == "off" {
                    Ok(Rate::Off)
                } else {
                    Err(E::invalid_value(de::Unexpected::Str(v), &self))
                }
            }
        }
        d.deserialize_any(V)
    }
}

impl Serialize for Rate {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        match self {
            Rate::Off => s.serialize_str("off"),
            Rate::PerSecond(r) => s.serialize_f64(*r),
        }
    }
}

/// The token bucket. Time is passed in (ns on any monotonic clock), so it is pure and
/// testable.
#[derive(Debug, Clone)]
pub struct TokenBucket {
    rate: Rate,
    burst: f64,
    tokens: f64,
    last_ns: Option<u64>,
    accepted: u64,
    rejected: u64,
}

impl TokenBucket {
    /// A full bucket of `burst` tokens (at least 1) refilled at `rate`.
    pub fn new(rate: Rate, burst: f64) -> Self {
        let burst = burst.max(1.0);
        Self {
            rate,
            burst,
            tokens: burst,
            last_ns: None,
            accepted: 0,
            rejected: 0,
        }
    }

    /// The default: 1000 msg/s with a burst of 50 (50 ms of traffic).
    pub fn paper_default() -> Self {
        Self::new(Rate::default(), 50.0)
    }

    /// Takes one token at `now_ns`; `false` means reject the message.
    pub fn try_acquire(&mut self, now_ns: u64) -> bool {
        let Rate::PerSecond(rate) = self.rate else {
            self.accepted += 1;
            return true;
        };
        if let Some(last) = self.last_ns {
            let dt = now_ns.saturating_sub(last) as f64 * 1e-9;
            self.tokens = (self.tokens + dt * rate).min(self.burst);
        }
        self.last_ns = Some(self.last_ns.map_or(now_ns, |l| l.max(now_ns)));
        if self.tokens >= 1.0 {
            self.tokens -= 1.0;
            self.accepted += 1;
            true
        } else {
            self.rejected += 1;
            false
        }
    }

    /// Messages let through so far.
    pub fn accepted(&self) -> u64 {
        self.accepted
    }

    /// Messages rejected so far.
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// The configured rate.
    pub fn rate(&self) -> Rate {
        self.rate
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn burst_then_rate() {
        let mut b = TokenBucket::new(Rate::PerSecond(1000.0), 50.0);
        // A full bucket lets 50 through at t = 0, then refuses.
        assert!((0..50).all(|_| b.try_acquire(0)));
        assert!(!b.try_acquire(0));
        // 1 ms later exactly one token has come back.
        assert!(b.try_acquire(1_000_000));
        assert!(!b.try_acquire(1_000_000));
        // Half a millisecond is half a token: refused; another half completes it.
        assert!(!b.try_acquire(1_500_000));
        assert!(b.try_acquire(2_000_000));
        assert_eq!((b.accepted(), b.rejected()), (52, 3));
    }

    #[test]
    fn a_flood_gets_the_rate_plus_the_burst() {
        let mut b = TokenBucket::new(Rate::PerSecond(1000.0), 50.0);
        // 10,000 msg/s for 2 s: 50 + 2000 accepted (to within one token of rounding).
        let n = (0..20_000u64)
            .filter(|i| b.try_acquire(i * 100_000))
            .count();
        assert!((2049..=2051).contains(&n), "{n}");
    }

    #[test]
    fn a_producer_at_the_rate_is_never_refused() {
        let mut b = TokenBucket::paper_default();
        // 1000 msg/s with +-0.4 ms of jitter for 5 s.
        let jitter = |i: u64| if i.is_multiple_of(2) { 400_000 } else { 0 };
        assert!((0..5000u64).all(|i| b.try_acquire(i * 1_000_000 + jitter(i))));
    }

    #[test]
    fn off_lets_everything_through() {
        let mut b = TokenBucket::new(Rate::Off, 1.0);
        assert!((0..10_000).all(|_| b.try_acquire(0)));
    }

    #[test]
    fn rate_from_config() {
        assert_eq!(serde_json::from_str::<Rate>("\"off\"").unwrap(), Rate::Off);
        assert_eq!(
            serde_json::from_str::<Rate>("250").unwrap(),
            Rate::PerSecond(250.0)
        );
        assert!(
            serde_json::from_str::<Rate>("0")
                .unwrap_err()
                .to_string()
                .contains("or \"off\"")
        );
        assert!(serde_json::from_str::<Rate>("\"fast\"").is_err());
    }
}
