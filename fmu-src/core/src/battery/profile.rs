//! Piecewise-linear current profiles read from CSV (a cell test's current vs time).

/// A piecewise-linear current-vs-time profile [A] (> 0 discharge), e.g. from a cell test.
#[derive(Debug, Clone, PartialEq)]
pub struct CurrentProfile {
    pub time: Vec<f64>,
    pub current: Vec<f64>,
}

/// Why a current profile file could not be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{path}:{line}: {message}")]
pub struct ProfileError {
    pub path: String,
    pub line: usize,
    pub message: String,
}

impl CurrentProfile {
    /// A constant current from t = 0 on.
    pub fn constant(i: f64) -> CurrentProfile {
        CurrentProfile { time: vec![0.0], current: vec![i] }
    }

    /// Parse CSV text with a header naming a time column (`time`, `time_s`, `t`) and a
    /// current column (`current`, `current_a`, `i`, `I`), in either order; extra columns are
    /// ignored. Time starts at ≥ 0 and does not decrease; a time stamp given twice is an
    /// instantaneous step (the value before, then after it — PyBaMM's drive cycles, FMPy's
    /// input signals), a third row at that time is an error.
    pub fn parse(text: &str, path: &str) -> Result<CurrentProfile, ProfileError> {
        let err = |line: usize, message: String| ProfileError { path: path.into(), line, message };
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty() && !l.starts_with('#'));
        let (hl, header) =
            lines.next().ok_or_else(|| err(1, "empty file: expected a header `time,current`".into()))?;
        let cols: Vec<String> =
            header.split(',').map(|c| c.trim().trim_matches('"').to_ascii_lowercase()).collect();
        let find = |names: &[&str]| cols.iter().position(|c| names.contains(&c.as_str()));
        let ti = find(&["time", "time_s", "t"]);
        let ii = find(&["current", "current_a", "i"]);
        let (Some(ti), Some(ii)) = (ti, ii) else {
            return Err(err(hl + 1, format!("header `{header}` must name a time column (time, time_s, t) and a current column (current, current_a, i)")));
        };
        let mut p = CurrentProfile { time: vec![], current: vec![] };
        for (ln, l) in lines {
            let f: Vec<&str> = l.split(',').map(str::trim).collect();
            let get = |k: usize, what: &str| -> Result<f64, ProfileError> {
                let s = f.get(k).ok_or_else(|| err(ln + 1, format!("missing {what} column")))?;
                let v: f64 = s.parse().map_err(|_| err(ln + 1, format!("{what} `{s}` is not a number")))?;
                if !v.is_finite() {
                    return Err(err(ln + 1, format!("{what} `{s}` is not finite")));
                }
                Ok(v)
            };
            let t = get(ti, "time")?;
            let i = get(ii, "current")?;
            if let Some(&prev) = p.time.last() {
                let n = p.time.len();
                if t < prev {
                    return Err(err(
                        ln + 1,
                        format!("time {t} is before the previous time {prev} (time must not decrease)"),
                    ));
                }
                if t == prev && n >= 2 && p.time[n - 2] == t {
                    return Err(err(
                        ln + 1,
                        format!(
                            "time {t} appears a third time (a repeated time is one step: the value before, then after)"
                        ),
                    ));
                }
            } else if t < 0.0 {
                return Err(err(ln + 1, format!("time {t} must be >= 0")));
            }
            p.time.push(t);
            p.current.push(i);
        }
        if p.time.is_empty() {
            return Err(err(hl + 1, "no data rows after the header".into()));
        }
        Ok(p)
    }

    /// Index of the piece containing t (the last breakpoint ≤ t).
    pub(super) fn piece(&self, t: f64) -> usize {
        self.time.partition_point(|&x| x <= t + 1e-12).saturating_sub(1)
    }

    /// Current at t: linear between samples, held before the first and after the last.
    pub fn at(&self, t: f64) -> f64 {
        self.on_piece(self.piece(t), t)
    }

    pub(super) fn on_piece(&self, k: usize, t: f64) -> f64 {
        let n = self.time.len();
        if n == 1 || t <= self.time[0] {
            return self.current[0];
        }
        if k + 1 >= n {
            return self.current[n - 1];
        }
        let (t0, t1) = (self.time[k], self.time[k + 1]);
        let (i0, i1) = (self.current[k], self.current[k + 1]);
        i0 + (i1 - i0) * (t - t0) / (t1 - t0)
    }

    /// The next breakpoint strictly after t (or +inf).
    pub(super) fn next_break(&self, t: f64) -> f64 {
        let k = self.time.partition_point(|&x| x <= t + 1e-12);
        self.time.get(k).copied().unwrap_or(f64::INFINITY)
    }

    /// Last sample time.
    pub fn end(&self) -> f64 {
        *self.time.last().unwrap_or(&0.0)
    }
}
