//! Planning: the scenario behind each index (mixed-radix over the axes, the last axis fastest),
//! its stable key, and the shards (index mod n, so every shard samples every axis evenly).

use super::spec::{Scenario, Spec, AXES};
use super::{CampaignError, Result};

/// `--shard i/n`: shard i (0-based) of n.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Shard {
    pub index: u64,
    pub count: u64,
}

impl Shard {
    pub const ALL: Shard = Shard { index: 0, count: 1 };

    pub fn parse(s: &str) -> Result<Shard> {
        let bad = || CampaignError::Plan(format!("--shard `{s}`: expected I/N with 0 ≤ I < N (e.g. 0/8)"));
        let (i, n) = s.split_once('/').ok_or_else(bad)?;
        let (i, n): (u64, u64) = (i.trim().parse().map_err(|_| bad())?, n.trim().parse().map_err(|_| bad())?);
        if n == 0 || i >= n {
            return Err(bad());
        }
        Ok(Shard { index: i, count: n })
    }
    /// `results` for the whole campaign, `shard-I-of-N` for a shard.
    pub fn file_stem(&self) -> String {
        if self.count == 1 {
            "results".into()
        } else {
            format!("shard-{}-of-{}", self.index, self.count)
        }
    }
}

/// FNV-1a, 64 bit: small, fixed forever (unlike std's hasher), easy to re-implement elsewhere.
pub fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= b as u64;
        h = h.wrapping_mul(0x0100_0000_01b3);
    }
    h
}

pub struct Plan<'a> {
    pub spec: &'a Spec,
    lengths: Vec<usize>,
    pub total: u64,
    settings: String,
}

impl<'a> Plan<'a> {
    pub fn new(spec: &'a Spec) -> Plan<'a> {
        let lengths = spec.axis_lengths();
        let total = lengths.iter().map(|&l| l as u64).product();
        Plan { spec, lengths, total, settings: spec.settings_key() }
    }

    /// Scenarios in shard `s`.
    pub fn shard_len(&self, s: Shard) -> u64 {
        if s.index >= self.total {
            0
        } else {
            (self.total - s.index).div_ceil(s.count)
        }
    }

    pub fn shard_indices(&self, s: Shard) -> impl Iterator<Item = u64> + '_ {
        (s.index..self.total).step_by(s.count.min(usize::MAX as u64) as usize)
    }

    pub fn scenario(&self, index: u64) -> Result<Scenario> {
        if index >= self.total {
            return Err(CampaignError::Plan(format!(
                "scenario index {index} outside the plan's {} scenarios",
                self.total
            )));
        }
        let mut digits = vec![0usize; self.lengths.len()];
        let mut rest = index;
        for (d, &l) in digits.iter_mut().zip(&self.lengths).rev() {
            *d = (rest % l as u64) as usize;
            rest /= l as u64;
        }
        let sp = self.spec;
        let mut s = Scenario { index, ..Scenario::default() };
        for (axis, &d) in AXES.iter().zip(&digits) {
            (axis.set)(sp, d, &mut s);
        }
        s.params = sp.params.iter().zip(&digits[AXES.len()..]).map(|(p, &d)| p.1[d]).collect();
        Ok(s)
    }

    /// The canonical text of a scenario's axis values and the spec's settings; its FNV-1a hash
    /// is the scenario's key. Floats are written shortest-round-trip, so equal values give
    /// equal text (and an `end` given as onset + duration gives the same key as the sum).
    pub fn canonical(&self, s: &Scenario) -> String {
        let fields: Vec<String> = AXES.iter().map(|a| format!("{}={}", a.name, (a.key)(s))).collect();
        let mut c = fields.join(";");
        for (p, v) in self.spec.params.iter().zip(&s.params) {
            c += &format!(";{}={v:?}", p.0);
        }
        c + "|" + &self.settings
    }

    pub fn key(&self, s: &Scenario) -> String {
        format!("{:016x}", fnv1a64(self.canonical(s).as_bytes()))
    }
}
