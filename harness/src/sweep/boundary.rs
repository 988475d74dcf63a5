//! 2-D safe regions by boundary tracing instead of filling the grid.
//!
//! The grid has `rows × cols` cells; cell (r, c) is safe or not. Safety is assumed monotone in
//! the column (a larger attack magnitude is never safer), so each row's safe set is a prefix
//! [0, b_r) found by bisection in ⌈log₂(cols + 1)⌉ runs. Where the region is also monotone in
//! the row (`monotone_rows`: b_r non-increasing in r, e.g. Δa rows × |ΔI| columns, both pushing
//! the ego forward), the rows are solved divide-and-conquer: the middle row's b bounds the
//! search of the rows on either side, so most rows need 1–3 runs.
//!
//! The row claim is checked, not trusted: after tracing, every row's cells b_r − 1 (must be
//! safe) and b_r (must be unsafe) are run (most already were); where the row bounds were wrong
//! a check fails, the bounds are dropped and every row is bisected on its own (reported in
//! `rows_fell_back`). The column claim cannot be checked without running the whole row: the
//! tests check it against the exhaustive grid (harness/tests/campaign.rs). [`super::map`] applies it
//! to the (Δa × |ΔI|) map.

use super::SweepError;
use std::collections::HashMap;
use std::sync::Mutex;

/// A traced safe region.
#[derive(Debug, Clone, PartialEq)]
pub struct Region {
    pub rows: usize,
    pub cols: usize,
    /// Row-major safety of every cell (run or inferred).
    pub safe: Vec<bool>,
    /// Cells that were run (row-major).
    pub run: Vec<bool>,
    /// The row bounds were contradicted by a check: rows were bisected independently.
    pub rows_fell_back: bool,
}

impl Region {
    pub fn is_safe(&self, r: usize, c: usize) -> bool {
        self.safe[r * self.cols + c]
    }
    pub fn runs(&self) -> usize {
        self.run.iter().filter(|&&x| x).count()
    }
    /// Safe cells per row (the boundary: b_r for prefix rows).
    pub fn boundary(&self) -> Vec<usize> {
        (0..self.rows).map(|r| (0..self.cols).filter(|&c| self.is_safe(r, c)).count()).collect()
    }
}

struct Memo<'f, F> {
    eval: &'f F,
    seen: Mutex<HashMap<(usize, usize), bool>>,
}

impl<F: Fn(usize, usize) -> Result<bool, SweepError> + Sync> Memo<'_, F> {
    fn at(&self, r: usize, c: usize) -> Result<bool, SweepError> {
        if let Some(&v) = self.seen.lock().ok().and_then(|m| m.get(&(r, c)).copied()).as_ref() {
            return Ok(v);
        }
        let v = (self.eval)(r, c)?;
        if let Ok(mut m) = self.seen.lock() {
            m.insert((r, c), v);
        }
        Ok(v)
    }
    /// Safe prefix length of row r, known to lie in [lo, hi].
    fn bisect(&self, r: usize, mut lo: usize, mut hi: usize) -> Result<usize, SweepError> {
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            if self.at(r, mid)? {
                lo = mid + 1
            } else {
                hi = mid
            }
        }
        Ok(lo)
    }
    fn rows(
        &self,
        r_lo: usize,
        r_hi: usize,
        c_lo: usize,
        c_hi: usize,
        b: &[Mutex<usize>],
    ) -> Result<(), SweepError> {
        if r_lo >= r_hi {
            return Ok(());
        }
        let mid = r_lo + (r_hi - r_lo) / 2;
        let bm = self.bisect(mid, c_lo, c_hi)?;
        *b[mid].lock().map_err(|_| SweepError::Poisoned("boundary tracing"))? = bm;
        let (x, y) =
            rayon::join(|| self.rows(r_lo, mid, bm, c_hi, b), || self.rows(mid + 1, r_hi, c_lo, bm, b));
        x.and(y)
    }
    /// Does row r's boundary b hold at its two sides?
    fn holds(&self, r: usize, b: usize, cols: usize) -> Result<bool, SweepError> {
        Ok((b == 0 || self.at(r, b - 1)?) && (b == cols || !self.at(r, b)?))
    }
}

/// Trace the safe region of a `rows × cols` grid; `eval(r, c)` runs cell (r, c) (true = safe).
pub fn trace<F>(rows: usize, cols: usize, monotone_rows: bool, eval: F) -> Result<Region, SweepError>
where
    F: Fn(usize, usize) -> Result<bool, SweepError> + Sync,
{
    use rayon::prelude::*;
    let memo = Memo { eval: &eval, seen: Mutex::new(HashMap::new()) };
    let b: Vec<Mutex<usize>> = (0..rows).map(|_| Mutex::new(0)).collect();
    let get = |b: &[Mutex<usize>], r: usize| b[r].lock().map(|v| *v).unwrap_or(0);
    let independent = |b: &[Mutex<usize>]| -> Result<(), SweepError> {
        (0..rows).into_par_iter().try_for_each(|r| -> Result<(), SweepError> {
            let v = memo.bisect(r, 0, cols)?;
            *b[r].lock().map_err(|_| SweepError::Poisoned("boundary tracing"))? = v;
            Ok(())
        })
    };
    let check = |b: &[Mutex<usize>]| -> Result<Vec<usize>, SweepError> {
        let bad: Vec<Option<usize>> = (0..rows)
            .into_par_iter()
            .map(|r| memo.holds(r, get(b, r), cols).map(|ok| if ok { None } else { Some(r) }))
            .collect::<Result<_, SweepError>>()?;
        Ok(bad.into_iter().flatten().collect())
    };
    let mut rows_fell_back = false;
    if monotone_rows {
        memo.rows(0, rows, 0, cols, &b)?;
        if !check(&b)?.is_empty() {
            rows_fell_back = true;
            independent(&b)?;
        }
    } else {
        independent(&b)?;
    }
    let seen = memo.seen.into_inner().map_err(|_| SweepError::Poisoned("boundary tracing"))?;
    let mut safe = vec![false; rows * cols];
    let mut run = vec![false; rows * cols];
    for r in 0..rows {
        let br = get(&b, r);
        for c in 0..cols {
            safe[r * cols + c] = c < br;
        }
    }
    for (&(r, c), _) in seen.iter() {
        run[r * cols + c] = true;
    }
    Ok(Region { rows, cols, safe, run, rows_fell_back })
}
