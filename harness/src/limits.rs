//! The bounds on every size and count a command allocates or runs before it starts: a request
//! beyond one is refused with a message naming the option and the limit, instead of an
//! allocation the machine cannot make (an abort) or a run that cannot end.

/// The smallest time step any option may ask for [s]: the FMU's lower bound on its internal
/// step (`solver.internal_step`).
pub const MIN_STEP: f64 = 1e-6;
/// The most steps one run may take (communication steps of a co-simulation, the cell's steps).
pub const MAX_STEPS: f64 = 1e9;
/// The most rows one output file may get.
pub const MAX_ROWS: f64 = 1e7;
/// The most grid points per axis of a safe-region map (3 defenders × 1000² cells ≈ 72 MB).
pub const MAX_GRID: usize = 1000;
/// The most followers a platoon may have (one FMU instance each).
pub const MAX_FOLLOWERS: usize = 10_000;

/// The most worker threads an option may ask for: the cores this machine has.
pub fn max_threads() -> usize {
    std::thread::available_parallelism().map(|n| n.get()).unwrap_or(1)
}

/// `what = value` is a finite time step of at least [`MIN_STEP`].
pub fn check_step(what: &str, value: f64) -> Result<(), String> {
    if value.is_finite() && value >= MIN_STEP {
        Ok(())
    } else {
        Err(format!("{what} = {value:?}: must be finite and >= {MIN_STEP:e} s"))
    }
}

/// A run of `span` seconds in steps of `step`, writing every `every`-th: at most
/// [`MAX_STEPS`] steps and [`MAX_ROWS`] rows, or a message naming `what` and the limit.
pub fn check_run(what: &str, span: f64, step: f64, every: usize) -> Result<(), String> {
    let steps = span / step;
    if !(steps <= MAX_STEPS) {
        return Err(format!(
            "{what}: {span} s in steps of {step} s is {steps:.3e} steps; at most {MAX_STEPS:e}"
        ));
    }
    let rows = steps / every.max(1) as f64 + 1.0;
    if !(rows <= MAX_ROWS) {
        return Err(format!(
            "{what}: {span:?} s in steps of {step:?} s written every {every} is {rows:.3e} rows; at most {MAX_ROWS:e}"
        ));
    }
    Ok(())
}

/// `option = n` threads: between 1 and the cores this machine has.
pub fn check_threads(option: &str, n: usize) -> Result<(), String> {
    let max = max_threads();
    if (1..=max).contains(&n) {
        Ok(())
    } else {
        Err(format!("{option} {n}: must be in 1..={max} (the cores this machine has)"))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn steps_rows_and_threads_are_bounded_with_the_limit_named() {
        assert!(check_step("--dt", 1e-300).unwrap_err().contains(">= 1e-6"));
        assert!(check_step("--dt", f64::NAN).is_err());
        assert!(check_step("--dt", MIN_STEP).is_ok());
        assert!(check_run("x", 600.0, 0.01, 1).is_ok());
        assert!(check_run("x", 1e300, 0.01, usize::MAX).unwrap_err().contains("steps; at most 1e9"));
        assert!(check_run("x", 1e6, 1e-3, 1).unwrap_err().contains("rows; at most 1e7"));
        assert!(check_run("x", f64::INFINITY, 0.1, 1).is_err());
        assert!(check_threads("--threads", 0).is_err());
        assert!(check_threads("--threads", 100_000).unwrap_err().contains("1..="));
        assert!(check_threads("--threads", 1).is_ok());
    }
}
