//! The largest safe attack magnitude by bisection: one bisection for the sweep's thresholds and
//! the robustness study's (which differ only in tolerance and in where the midpoints lie).

use super::{Cache, Channel, Result, Settings};
use crate::importer::Fmu;
use caev_core::DefenderMode;
use indicatif::ProgressBar;

/// What a bisection on [0, upper] found.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bracket {
    /// Largest safe magnitude found (lo); NaN when unsafe at 0.
    pub value: f64,
    /// Smallest unsafe magnitude found (hi); 0 when unsafe at 0, +inf when the upper end is safe.
    pub unsafe_at: f64,
}

/// Bisection of `safe_at` on [0, upper] until hi − lo ≤ `tol` (lo safe, hi unsafe). With
/// `mid_grid = Some(g)` the midpoints are rounded to multiples of 1/g (so cached points are
/// found again exactly on resume), otherwise they are plain midpoints.
pub fn bisect<E>(
    upper: f64,
    tol: f64,
    mid_grid: Option<f64>,
    mut safe_at: impl FnMut(f64) -> Result<bool, E>,
) -> Result<Bracket, E> {
    let (mut lo, mut hi) = (0.0, upper);
    if !safe_at(lo)? {
        return Ok(Bracket { value: f64::NAN, unsafe_at: 0.0 });
    }
    if safe_at(hi)? {
        return Ok(Bracket { value: hi, unsafe_at: f64::INFINITY });
    }
    while hi - lo > tol {
        let mid = match mid_grid {
            Some(g) => (0.5 * (lo + hi) * g).round() / g,
            None => 0.5 * (lo + hi),
        };
        if safe_at(mid)? {
            lo = mid
        } else {
            hi = mid
        }
    }
    Ok(Bracket { value: lo, unsafe_at: hi })
}

/// A threshold found by bisection.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Threshold {
    pub defender: DefenderMode,
    pub channel: Channel,
    /// Largest safe magnitude found (lo).
    pub value: f64,
    /// Smallest unsafe magnitude found (hi); +inf when the upper end is safe.
    pub unsafe_at: f64,
}

/// The sweep's bisection to `tol` on [0, channel.upper()], midpoints on a 1e-4 grid, every run
/// through the cache.
pub fn threshold(
    cache: &Cache,
    fmu: &Fmu,
    defender: DefenderMode,
    ch: Channel,
    s: &Settings,
    tol: f64,
    pb: &ProgressBar,
) -> Result<Threshold> {
    let b = bisect(ch.upper(), tol, Some(1e4), |m| -> Result<bool> {
        let (da, di) = ch.inputs(m);
        let p = cache.get(fmu, defender, da, di, s)?;
        pb.inc(1);
        Ok(p.safe)
    })?;
    Ok(Threshold { defender, channel: ch, value: b.value, unsafe_at: b.unsafe_at })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bisection_brackets_the_limit() {
        let limit = 3.217;
        let b = bisect(16.0, 0.01, Some(1e4), |m| Ok::<_, ()>(m <= limit)).unwrap();
        assert!(b.value <= limit && b.unsafe_at > limit && b.unsafe_at - b.value <= 0.01, "{b:?}");
        assert_eq!((b.value * 1e4).fract(), 0.0, "midpoints on the 1e-4 grid");
        let b = bisect(16.0, 0.02, None, |m| Ok::<_, ()>(m <= limit)).unwrap();
        assert!(b.value <= limit && b.unsafe_at - b.value <= 0.02);
        let none = bisect(16.0, 0.01, None, |_| Ok::<_, ()>(false)).unwrap();
        assert!(none.value.is_nan() && none.unsafe_at == 0.0);
        assert_eq!(
            bisect(16.0, 0.01, None, |_| Ok::<_, ()>(true)),
            Ok(Bracket { value: 16.0, unsafe_at: f64::INFINITY })
        );
    }
}
