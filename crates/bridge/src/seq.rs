//! Loss and restart detection from the header sequence numbers that cross the bridge.

/// Senders (bridge origins) tracked at once; a new one replaces the least recent.
const SLOTS: usize = 8;

/// What one observed sample says.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Observation {
    /// Samples missing between the previous one of this origin and this one.
    pub lost: u64,
    /// The first sample of an origin not seen before (a peer joined or rejoined).
    pub joined: bool,
    /// The origin's sequence went backwards (its publisher restarted).
    pub restarted: bool,
}

/// Per origin, the last sequence number seen. Allocation-free.
#[derive(Debug, Clone, Default)]
pub struct SeqTracker {
    slots: [(u64, u64, u64); SLOTS], // (origin, last seq, last use)
    clock: u64,
}

impl SeqTracker {
    /// Accounts one sample of `origin` (non-zero) with header `seq`.
    pub fn observe(&mut self, origin: u64, seq: u64) -> Observation {
        self.clock += 1;
        if let Some(s) = self.slots.iter_mut().find(|s| s.0 == origin) {
            let prev = s.1;
            s.1 = seq;
            s.2 = self.clock;
            return if seq > prev {
                Observation {
                    lost: seq - prev - 1,
                    ..Default::default()
                }
            } else {
                Observation {
                    restarted: true,
                    ..Default::default()
                }
            };
        }
        // A late join is not a loss: count from the first sample seen.
        let slot = self
            .slots
            .iter_mut()
            .min_by_key(|s| if s.0 == 0 { 0 } else { s.2 })
            .expect("SLOTS > 0");
        *slot = (origin, seq, self.clock);
        Observation {
            joined: true,
            ..Default::default()
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gaps_restarts_and_joins() {
        let mut t = SeqTracker::default();
        assert!(t.observe(9, 5).joined);
        assert_eq!(t.observe(9, 6).lost, 0);
        assert_eq!(t.observe(9, 10).lost, 3); // 7, 8, 9 missing
        assert!(t.observe(9, 1).restarted);
        assert_eq!(t.observe(9, 2).lost, 0);
        // A second origin is tracked independently.
        assert!(t.observe(4, 100).joined);
        assert_eq!(t.observe(4, 102).lost, 1);
        assert_eq!(t.observe(9, 3).lost, 0);
    }

    #[test]
    fn the_least_recent_origin_is_replaced() {
        let mut t = SeqTracker::default();
        for o in 1..=SLOTS as u64 {
            t.observe(o, 1);
        }
        for o in 2..=SLOTS as u64 {
            t.observe(o, 2);
        }
        assert!(t.observe(100, 1).joined); // replaces origin 1
        assert!(t.observe(1, 3).joined);
        assert_eq!(t.observe(3, 3).lost, 0);
    }
}
