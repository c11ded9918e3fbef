//! A fixed-capacity delay line: samples come out `latency` seconds after they went in.

/// Holds up to `N` time-stamped samples (no allocation). A sample pushed at time `t`
/// with latency `L` becomes ready at the first query time `>= t + L` (within 1e-9 s,
/// so that 20 ms steps do not lose a tick to rounding).
#[derive(Debug, Clone)]
pub struct DelayLine<T: Copy, const N: usize> {
    slots: [Option<(f64, T)>; N],
    head: usize,
    len: usize,
    latency: f64,
    overflows: u64,
}

impl<T: Copy, const N: usize> DelayLine<T, N> {
    /// An empty line with the given latency, s.
    pub fn new(latency_s: f64) -> Self {
        Self {
            slots: [None; N],
            head: 0,
            len: 0,
            latency: latency_s,
            overflows: 0,
        }
    }

    /// Empties the line (keeps the latency).
    pub fn clear(&mut self) {
        self.slots = [None; N];
        self.head = 0;
        self.len = 0;
        self.overflows = 0;
    }

    /// Pushes a sample captured at `t_s`. A full line drops its oldest sample (counted in
    /// [`DelayLine::overflows`]) rather than the newest.
    pub fn push(&mut self, t_s: f64, sample: T) {
        if self.len == N {
            self.head = (self.head + 1) % N;
            self.len -= 1;
            self.overflows += 1;
        }
        let tail = (self.head + self.len) % N;
        self.slots[tail] = Some((t_s + self.latency, sample));
        self.len += 1;
    }

    /// Takes out every sample ready at `now_s`, oldest first, calling `f` on each.
    /// Returns how many came out.
    pub fn drain_ready(&mut self, now_s: f64, mut f: impl FnMut(T)) -> usize {
        let mut n = 0;
        while self.len > 0 {
            match self.slots[self.head] {
                Some((ready, sample)) if ready <= now_s + 1e-9 => {
                    self.slots[self.head] = None;
                    self.head = (self.head + 1) % N;
                    self.len -= 1;
                    n += 1;
                    f(sample);
                }
                _ => break,
            }
        }
        n
    }

    /// Samples in flight.
    pub fn len(&self) -> usize {
        self.len
    }
    /// Whether nothing is in flight.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }
    /// Samples dropped because the line was full.
    pub fn overflows(&self) -> u64 {
        self.overflows
    }
    /// The latency, s.
    pub fn latency_s(&self) -> f64 {
        self.latency
    }
}
