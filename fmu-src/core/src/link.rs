//! The V2V link from the predecessor [SPEC §17]: what the ego's controller receives of the
//! predecessor's speed and acceleration when the link is jammed, delayed or replayed.
//!
//! The attack-free link is ideal (the paper's model): the receiver has the sender's data at
//! every instant. The attacks on it are inputs of the model (`attack.loss`, `attack.delay`);
//! this module holds the link's parameters, its part of the model state (the loss generator,
//! the held packet, the coordinated attacker's accumulated speed offset, the external leader's
//! input history) and the pieces of the received stream.
//!
//! - **Jamming** (denial of service): packets are due every `link.packet_period` P from the
//!   start; the packet of slot t_k covers [t_k, t_k + P) and is lost with the probability
//!   `attack.loss` held at t_k (a uniform draw of the link's own xoshiro256** generator, seeded
//!   by `link.seed`; no draw while the probability is 0). While packets are lost the receiver
//!   holds the data it had when reception stopped (speed and acceleration, zero-order hold), or
//!   with `link.fallback = acc` the controller drops the link and runs ACC on its own sensors.
//! - **Delay** δ = `attack.delay` ≤ `link.max_delay`: the receiver gets the sender's data of
//!   t − δ. A **replay** of the recorded window [t_r, t_r + L) from t₁ is the delay t₁ − t_r on
//!   [t₁, t₁ + L). Before the start the sender is taken to have cruised at its initial speed
//!   (the equilibrium the run starts from). The built-in leaders are evaluated exactly at
//!   t − δ; the external leader's past inputs are kept in a bounded [`History`].

use crate::leader::Segment;
use crate::noise;
use serde::{Deserialize, Serialize};

crate::enumeration! {
    /// What the controller does while packets are lost. The codes are the FMU's
    /// `link.fallback` codes.
    pub enum Fallback: "link fallback" {
        #[default]
        Hold = "hold": "Hold the last data received (speed and acceleration) until packets arrive again.",
        Acc = "acc": "ACC from the ego's own sensors while packets are lost: radar gap and closing speed, no a_c feed-forward.",
    }
}

/// Link parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct LinkParams {
    /// Period P of the packet slots [s] (where packets can be lost).
    pub packet_period: f64,
    /// What the controller does while packets are lost.
    pub fallback: Fallback,
    /// Seed of the packet-loss generator (0 … 2³¹ − 1, the FMI Integer range).
    pub seed: u64,
    /// Largest allowed `attack.delay` [s].
    pub max_delay: f64,
    /// Whether the attacker on the link integrates its Δa into the speed it sends
    /// (Δw_total = Δw + ∫Δa dt: a consistent speed/acceleration pair).
    pub coordinated: bool,
}

impl Default for LinkParams {
    fn default() -> Self {
        LinkParams {
            packet_period: 0.1,
            fallback: Fallback::Hold,
            seed: 1,
            max_delay: 2.0,
            coordinated: false,
        }
    }
}

/// A linear piece of the received stream: speed `w0 + w_rate·(t − t0)`, acceleration `a`, up
/// to the absolute time `end` (a kink of the received data).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Piece {
    pub t0: f64,
    pub w0: f64,
    pub w_rate: f64,
    pub a: f64,
    pub end: f64,
}

impl Piece {
    /// The live stream: a piece of the sender's speed, its slope the acceleration.
    pub fn live(s: Segment) -> Piece {
        Piece { t0: s.t0, w0: s.w0, w_rate: s.slope, a: s.slope, end: s.end }
    }

    /// A source piece received `delay` seconds late.
    pub fn delayed(s: Segment, delay: f64) -> Piece {
        Piece { t0: s.t0 + delay, w0: s.w0, w_rate: s.slope, a: s.slope, end: s.end + delay }
    }

    /// The held packet (w, a): constant until packets arrive again.
    pub fn held(t: f64, [w, a]: [f64; 2]) -> Piece {
        Piece { t0: t, w0: w, w_rate: 0.0, a, end: f64::INFINITY }
    }

    /// (speed, acceleration) received at `t`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64) {
        (self.w0 + self.w_rate * (t - self.t0), self.a)
    }
}

/// Input intervals of the external leader the history keeps.
pub const HISTORY: usize = 256;

/// The external leader's past inputs: interval k started at `t[k]` with speed `w[k]` and
/// acceleration `a[k]` (extrapolated linearly to the next interval's start), in a ring of
/// [`HISTORY`] intervals, oldest first from `head`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct History {
    pub(crate) t: [f64; HISTORY],
    pub(crate) w: [f64; HISTORY],
    pub(crate) a: [f64; HISTORY],
    /// Ring position of the oldest kept interval.
    pub(crate) head: u64,
    /// Intervals kept (≤ [`HISTORY`]).
    pub(crate) len: u64,
    /// Whether an interval has been dropped (the oldest kept one is not the run's first).
    pub(crate) dropped: bool,
}

impl Default for History {
    fn default() -> Self {
        History { t: [0.0; HISTORY], w: [0.0; HISTORY], a: [0.0; HISTORY], head: 0, len: 0, dropped: false }
    }
}

impl History {
    fn slot(&self, k: u64) -> usize {
        ((self.head + k) % HISTORY as u64) as usize
    }

    /// Record the interval starting at `t` (replacing the newest when it starts at the same time).
    pub fn push(&mut self, t: f64, w: f64, a: f64) {
        if self.len > 0 {
            let newest = self.slot(self.len - 1);
            if self.t[newest] == t {
                (self.w[newest], self.a[newest]) = (w, a);
                return;
            }
        }
        if self.len == HISTORY as u64 {
            self.head = (self.head + 1) % HISTORY as u64;
            self.len -= 1;
            self.dropped = true;
        }
        let k = self.slot(self.len);
        (self.t[k], self.w[k], self.a[k]) = (t, w, a);
        self.len += 1;
    }

    /// Start time of the oldest kept interval.
    pub fn oldest(&self) -> Option<f64> {
        (self.len > 0).then(|| self.t[self.slot(0)])
    }

    /// The speed of the oldest kept interval at its start.
    pub fn oldest_speed(&self) -> Option<f64> {
        (self.len > 0).then(|| self.w[self.slot(0)])
    }

    /// Whether an interval has been dropped (the oldest kept one is not the run's first).
    pub fn dropped(&self) -> bool {
        self.dropped
    }

    /// The sender's piece at source time `tau`: the newest interval starting at or before it
    /// (with the 1e-9 s guard of [`crate::leader::Leader::segment`], so a step starting on a
    /// shifted breakpoint is on the piece after it); `None` before the oldest kept interval.
    pub fn segment(&self, tau: f64) -> Option<Segment> {
        let x = tau + 1e-9;
        // Binary search for the last k with t[k] ≤ x (times increase with k).
        let (mut lo, mut hi) = (0u64, self.len);
        while lo < hi {
            let mid = (lo + hi) / 2;
            if self.t[self.slot(mid)] <= x {
                lo = mid + 1;
            } else {
                hi = mid;
            }
        }
        let k = lo.checked_sub(1)?;
        let j = self.slot(k);
        let end = if k + 1 < self.len { self.t[self.slot(k + 1)] } else { f64::INFINITY };
        Some(Segment { t0: self.t[j], w0: self.w[j], slope: self.a[j], end })
    }

    /// Whether the kept intervals are a valid ring: bounded counters, finite data, start
    /// times increasing.
    pub fn valid(&self) -> Result<(), String> {
        if self.len > HISTORY as u64 || self.head >= HISTORY as u64 {
            return Err(format!("link history counters {} / {} exceed {HISTORY}", self.head, self.len));
        }
        let mut last = f64::NEG_INFINITY;
        for k in 0..self.len {
            let j = self.slot(k);
            let (t, w, a) = (self.t[j], self.w[j], self.a[j]);
            if !(t.is_finite() && w.is_finite() && a.is_finite() && t > last) {
                return Err(format!(
                    "link history interval {k} ({t} s, {w} m/s, {a} m/s2) is not finite and increasing"
                ));
            }
            last = t;
        }
        Ok(())
    }
}

/// The link's part of the model state (plain data).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct LinkState {
    /// xoshiro256** state of the packet-loss draws.
    pub(crate) rng: [u64; 4],
    /// Index k of the next packet slot t₀ + k·P to process.
    pub(crate) next_packet: u64,
    /// Whether the packet of the current slot is lost.
    pub(crate) lost: bool,
    /// Packets lost so far.
    pub(crate) lost_packets: u64,
    /// The data the receiver holds while packets are lost: (w, a) as received when reception
    /// stopped, before the additive attacks.
    pub(crate) held: [f64; 2],
    /// The coordinated attacker's accumulated ∫Δa dt up to the start of the input interval [m/s].
    pub(crate) drift: f64,
    /// The external leader's past inputs (empty for the built-in leaders).
    pub(crate) history: History,
}

impl LinkState {
    /// The state at the start of a run: the generator seeded, nothing lost or accumulated.
    pub fn new(p: &LinkParams) -> LinkState {
        LinkState { rng: noise::seeded(p.seed), ..Default::default() }
    }

    /// Whether the packet of a slot with loss probability `p` is lost (one uniform draw on
    /// [0, 1) when p > 0, none otherwise).
    pub fn draw_lost(&mut self, p: f64) -> bool {
        if !(p > 0.0) {
            return false;
        }
        let u = (noise::next_u64(&mut self.rng) >> 11) as f64 * (1.0 / (1u64 << 53) as f64);
        u < p
    }

    /// Packets lost so far.
    pub fn lost_packets(&self) -> u64 {
        self.lost_packets
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn history_finds_the_interval_of_a_time_and_keeps_the_last_ones() {
        let mut h = History::default();
        assert_eq!(h.segment(0.0), None);
        for k in 0..(HISTORY + 10) {
            h.push(k as f64 * 0.5, k as f64, -(k as f64));
        }
        h.push((HISTORY + 9) as f64 * 0.5, 7.0, 8.0); // same start: replaces the newest
        assert_eq!(h.len, HISTORY as u64);
        assert!(h.dropped);
        assert_eq!(h.oldest(), Some(5.0));
        assert_eq!(h.segment(4.9), None);
        let s = h.segment(6.2).unwrap();
        assert_eq!((s.t0, s.w0, s.slope, s.end), (6.0, 12.0, -12.0, 6.5));
        // On a breakpoint up to round-off: the piece after it.
        assert_eq!(h.segment(6.5 - 1e-12).unwrap().t0, 6.5);
        let last = h.segment(1e9).unwrap();
        assert_eq!((last.w0, last.slope, last.end), (7.0, 8.0, f64::INFINITY));
        h.valid().unwrap();
        h.t[h.slot(3)] = h.t[h.slot(2)];
        assert!(h.valid().unwrap_err().contains("interval 3"));
    }

    #[test]
    fn losses_follow_the_probability_and_the_seed() {
        let p = LinkParams::default();
        let mut a = LinkState::new(&p);
        let mut b = LinkState::new(&LinkParams { seed: 2, ..p });
        assert!(!(0..1000).any(|_| a.draw_lost(0.0)), "never lost at p = 0");
        assert_eq!(a.rng, LinkState::new(&p).rng, "no draw at p = 0");
        assert!((0..1000).all(|_| a.draw_lost(1.0)), "always lost at p = 1");
        let n = 20_000;
        let (la, lb): (Vec<bool>, Vec<bool>) = (0..n).map(|_| (a.draw_lost(0.3), b.draw_lost(0.3))).unzip();
        let rate = la.iter().filter(|x| **x).count() as f64 / n as f64;
        // Standard error √(0.21/n) ≈ 0.0032.
        assert!((rate - 0.3).abs() < 0.015, "loss rate {rate}");
        assert_ne!(la, lb, "another seed, other losses");
    }
}
