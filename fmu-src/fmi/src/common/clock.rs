//! The communication clock of an instance and the tolerance on the host's time.

/// Drift-free communication time: `t = base + n·h` while the step size stays the same; a new
/// step size starts a new run of steps at the current time.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Clock {
    pub base: f64,
    pub h: f64,
    pub n: u64,
}

impl Clock {
    pub fn new(t: f64) -> Clock {
        Clock { base: t, h: 0.0, n: 0 }
    }
    #[inline]
    pub fn now(&self) -> f64 {
        if self.n == 0 {
            self.base
        } else {
            self.base + self.n as f64 * self.h
        }
    }
    /// The clock after one more step of `h`.
    #[inline]
    pub fn advanced(&self, h: f64) -> Clock {
        if h == self.h {
            Clock { n: self.n + 1, ..*self }
        } else {
            Clock { base: self.now(), h, n: 1 }
        }
    }
}

/// How far `currentCommunicationPoint` may be from the FMU's own time: importers compute time
/// as `t₀ + n·h` or as `t += h`, which differ by round-off only.
#[inline]
pub fn time_tolerance(t: f64, h: f64) -> f64 {
    1e-6 * h.min(1.0) + 1e-9 * (1.0 + t.abs())
}
