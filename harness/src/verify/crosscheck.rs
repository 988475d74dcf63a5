//! The FMI cross-check file conventions: `<Model>_in.csv`, `<Model>_ref.csv`, `<Model>_ref.opt`,
//! and the two ways a result is compared with a reference:
//!
//! - **strict**: per sample, `|y − y_ref| ≤ atol + rtol·|y_ref|` (the real regression test for a
//!   deterministic FMU);
//! - **band** (FMPy's `validate_signal`): the reference resampled to 1000 points, a band of ±10 %
//!   of its range (10 % of |value| for a constant, 0.5 around zero), widened in time by a
//!   20-sample min/max filter; a signal fails when more than 10 % of its samples leave the band.

use caev_core::inputs::{DELTA_A, DELTA_I};
use std::fmt;
use std::path::Path;
use thiserror::Error;

/// A malformed cross-check file: the message names the file and the line (and the column).
#[derive(Debug, Error)]
#[error("{path}:{line}: {message}")]
pub struct FileError {
    pub path: String,
    pub line: usize,
    pub message: String,
}

/// A cross-check file's text and its name for messages (line 0: the file could not be read).
fn read_text(path: &Path) -> Result<(String, String), FileError> {
    let p = path.display().to_string();
    match std::fs::read_to_string(path) {
        Ok(text) => Ok((text, p)),
        Err(e) => Err(FileError { path: p, line: 0, message: format!("cannot read: {e}") }),
    }
}

/// A CSV table: named columns of f64, the first one `time`.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    pub names: Vec<String>,
    pub cols: Vec<Vec<f64>>,
}

impl Table {
    pub fn new(names: Vec<String>) -> Table {
        let cols = vec![Vec::new(); names.len()];
        Table { names, cols }
    }
    pub fn rows(&self) -> usize {
        self.cols.first().map_or(0, Vec::len)
    }
    pub fn time(&self) -> &[f64] {
        &self.cols[0]
    }
    pub fn column(&self, name: &str) -> Option<&[f64]> {
        self.names.iter().position(|n| n == name).map(|k| self.cols[k].as_slice())
    }
    pub fn push(&mut self, row: &[f64]) {
        for (c, v) in self.cols.iter_mut().zip(row) {
            c.push(*v);
        }
    }

    /// An input table of the two attack inputs (Δa, ΔI) from rows `[time, Δa, ΔI]` (linearly
    /// interpolated by the master; a time given twice is a step).
    pub fn attack_inputs(rows: &[[f64; 3]]) -> Table {
        let mut t = Table::new(vec!["time".into(), DELTA_A.into(), DELTA_I.into()]);
        for r in rows {
            t.push(r);
        }
        t
    }

    /// The attack inputs `attack(t) = (Δa, ΔI)` sampled at t = k·dt, k = 0 … n.
    pub fn sampled_attack(attack: impl Fn(f64) -> (f64, f64), dt: f64, n: usize) -> Table {
        let mut t = Table::attack_inputs(&[]);
        for k in 0..=n {
            let time = k as f64 * dt;
            let (da, di) = attack(time);
            t.push(&[time, da, di]);
        }
        t
    }

    /// Read a cross-check CSV: a header of names with `time` first (double-quoted, the
    /// cross-check convention, or plain), then rows of numbers in any decimal or exponent form;
    /// time non-decreasing (repeated rows mark events). Every number must be finite.
    pub fn read(path: &Path) -> Result<Table, FileError> {
        let (text, p) = read_text(path)?;
        Table::parse(&text, &p)
    }

    pub fn parse(text: &str, path: &str) -> Result<Table, FileError> {
        let err = |line: usize, message: String| FileError { path: path.to_string(), line, message };
        let mut lines = text.lines().enumerate().filter(|(_, l)| !l.trim().is_empty());
        let (hl, header) = lines.next().ok_or_else(|| err(1, "empty file: expected a header line".into()))?;
        let mut names = Vec::new();
        for field in split_csv(header) {
            let f = field.trim();
            let quoted = f.len() >= 2 && f.starts_with('"') && f.ends_with('"');
            let name = if quoted { &f[1..f.len() - 1] } else { f };
            if name.is_empty() || name.contains('"') {
                return Err(err(
                    hl + 1,
                    format!("header field `{f}` must be a variable name, double-quoted (cross-check convention) or plain"),
                ));
            }
            names.push(name.to_string());
        }
        if names.first().map(String::as_str) != Some("time") {
            return Err(err(hl + 1, format!("the first column must be \"time\", found {:?}", names.first())));
        }
        let mut t = Table::new(names);
        for (ln, line) in lines {
            let fields: Vec<&str> = split_csv(line).collect();
            if fields.len() != t.names.len() {
                return Err(err(
                    ln + 1,
                    format!("{} fields, the header has {}", fields.len(), t.names.len()),
                ));
            }
            let mut row = Vec::with_capacity(fields.len());
            for (k, f) in fields.iter().enumerate() {
                let v: f64 = f.trim().parse().map_err(|_| {
                    err(ln + 1, format!("column \"{}\": `{}` is not a number", t.names[k], f.trim()))
                })?;
                if !v.is_finite() {
                    return Err(err(
                        ln + 1,
                        format!("column \"{}\": `{}` is not finite", t.names[k], f.trim()),
                    ));
                }
                row.push(v);
            }
            if let Some(&prev) = t.cols[0].last() {
                if row[0] < prev {
                    return Err(err(
                        ln + 1,
                        format!("time {} goes back from {prev} (time must not decrease)", row[0]),
                    ));
                }
            }
            t.push(&row);
        }
        if t.rows() == 0 {
            return Err(err(hl + 1, "no data rows".into()));
        }
        Ok(t)
    }

    /// Write in the cross-check format (quoted header, shortest round-trip floats).
    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        use std::io::Write;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)?;
        }
        let mut w = std::io::BufWriter::new(std::fs::File::create(path)?);
        let h: Vec<String> = self.names.iter().map(|n| format!("\"{n}\"")).collect();
        writeln!(w, "{}", h.join(","))?;
        for r in 0..self.rows() {
            let mut first = true;
            for c in &self.cols {
                if !first {
                    w.write_all(b",")?;
                }
                first = false;
                write!(w, "{:?}", c[r])?;
            }
            w.write_all(b"\n")?;
        }
        w.flush()
    }

    /// Linear interpolation of every non-time column at `t` (held beyond the ends; at a
    /// repeated time the value after the event).
    pub fn interpolate(&self, t: f64, out: &mut [f64]) {
        let time = self.time();
        let n = time.len();
        let k = time.partition_point(|&x| x <= t);
        for (c, o) in self.cols[1..].iter().zip(out.iter_mut()) {
            *o = if k == 0 {
                c[0]
            } else if k >= n {
                c[n - 1]
            } else {
                let (t0, t1) = (time[k - 1], time[k]);
                if t1 == t0 {
                    c[k]
                } else {
                    c[k - 1] + (c[k] - c[k - 1]) * (t - t0) / (t1 - t0)
                }
            };
        }
    }
}

fn split_csv(line: &str) -> impl Iterator<Item = &str> {
    line.split(',')
}

/// `<Model>_ref.opt`: experiment settings and tolerances.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Opt {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub output_interval: f64,
}

impl Opt {
    pub fn read(path: &Path) -> Result<Opt, FileError> {
        let (text, p) = read_text(path)?;
        Opt::parse(&text, &p)
    }

    pub fn parse(text: &str, path: &str) -> Result<Opt, FileError> {
        let err = |line: usize, message: String| FileError { path: path.to_string(), line, message };
        let mut o = Opt {
            start_time: 0.0,
            stop_time: f64::NAN,
            step_size: 0.0,
            rel_tol: 1e-6,
            abs_tol: 0.0,
            output_interval: 0.0,
        };
        for (ln, line) in text.lines().enumerate() {
            if line.trim().is_empty() {
                continue;
            }
            let (k, v) = line
                .split_once(',')
                .ok_or_else(|| err(ln + 1, format!("`{line}` is not a `Key, value` line")))?;
            let v: f64 = v
                .trim()
                .parse()
                .map_err(|_| err(ln + 1, format!("{}: `{}` is not a number", k.trim(), v.trim())))?;
            if !v.is_finite() {
                return Err(err(ln + 1, format!("{}: not finite", k.trim())));
            }
            match k.trim() {
                "StartTime" => o.start_time = v,
                "StopTime" => o.stop_time = v,
                "StepSize" => o.step_size = v,
                "RelTol" => o.rel_tol = v,
                "AbsTol" => o.abs_tol = v,
                "OutputIntervalLength" => o.output_interval = v,
                other => return Err(err(ln + 1, format!("unknown key `{other}` (StartTime, StopTime, StepSize, RelTol, AbsTol, OutputIntervalLength)"))),
            }
        }
        if !o.stop_time.is_finite() || o.stop_time <= o.start_time {
            return Err(err(0, "StopTime missing or not after StartTime".into()));
        }
        Ok(o)
    }

    pub fn write(&self, path: &Path) -> std::io::Result<()> {
        let s = format!(
            "StartTime, {:?}\nStopTime, {:?}\nStepSize, {:?}\nRelTol, {:e}\nAbsTol, {:e}\nOutputIntervalLength, {:?}\n",
            self.start_time, self.stop_time, self.step_size, self.rel_tol, self.abs_tol, self.output_interval
        );
        std::fs::write(path, s)
    }
}

/// Comparison of one signal.
#[derive(Debug, Clone, PartialEq)]
pub struct SignalCheck {
    pub name: String,
    pub max_abs: f64,
    pub max_rel: f64,
    /// Strict rule: every sample within atol + rtol·|ref|.
    pub strict_ok: bool,
    /// FMPy band rule: fraction of samples outside the band (fails above 0.1).
    pub band_out: f64,
}

impl SignalCheck {
    pub fn band_ok(&self) -> bool {
        self.band_out <= 0.1
    }
    pub fn ok(&self) -> bool {
        self.strict_ok && self.band_ok()
    }
}

impl fmt::Display for SignalCheck {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{:<14} max abs {:>10.3e}  max rel {:>10.3e}  strict {}  band {:>5.1} % out {}",
            self.name,
            self.max_abs,
            self.max_rel,
            if self.strict_ok { "ok  " } else { "FAIL" },
            100.0 * self.band_out,
            if self.band_ok() { "ok" } else { "FAIL" }
        )
    }
}

/// Compare `result` with `reference` signal by signal (every reference column but time).
/// Missing signals or mismatched sample times are failures with a message.
pub fn compare(result: &Table, reference: &Table, rtol: f64, atol: f64) -> Result<Vec<SignalCheck>, String> {
    let (tr, tf) = (result.time(), reference.time());
    if tr.len() != tf.len() || tr.iter().zip(tf).any(|(a, b)| (a - b).abs() > 1e-9 * (1.0 + b.abs())) {
        return Err(format!(
            "sample times differ: result has {} samples on [{}, {}], reference {} on [{}, {}]",
            tr.len(),
            tr.first().unwrap_or(&f64::NAN),
            tr.last().unwrap_or(&f64::NAN),
            tf.len(),
            tf.first().unwrap_or(&f64::NAN),
            tf.last().unwrap_or(&f64::NAN)
        ));
    }
    let mut out = Vec::new();
    for (k, name) in reference.names.iter().enumerate().skip(1) {
        let y_ref = &reference.cols[k];
        let y = result.column(name).ok_or_else(|| format!("the result has no signal \"{name}\""))?;
        let (mut max_abs, mut max_rel, mut strict_ok) = (0.0f64, 0.0f64, true);
        for (a, b) in y.iter().zip(y_ref) {
            let d = (a - b).abs();
            max_abs = max_abs.max(d);
            if *b != 0.0 {
                max_rel = max_rel.max(d / b.abs());
            }
            if !(d <= atol + rtol * b.abs()) {
                strict_ok = false;
            }
        }
        let band_out = band_outliers(tr, y, tf, y_ref);
        out.push(SignalCheck { name: name.clone(), max_abs, max_rel, strict_ok, band_out });
    }
    Ok(out)
}

/// FMPy's `validate_signal` (num = 1000, dx = 20, dy = 0.1): the fraction of result samples
/// strictly inside the reference's time span that leave the band.
pub fn band_outliers(t: &[f64], y: &[f64], t_ref: &[f64], y_ref: &[f64]) -> f64 {
    const NUM: usize = 1000;
    const DX: usize = 20;
    const DY: f64 = 0.1;
    if t_ref.len() < 2 || t.is_empty() {
        return 1.0;
    }
    // Strictly monotonic reference time (FMPy adds 1e-13 to duplicates).
    let mut tr = t_ref.to_vec();
    for i in 1..tr.len() {
        while tr[i - 1] >= tr[i] {
            tr[i] += 1e-13;
        }
    }
    let (t0, t1) = (tr[0], tr[tr.len() - 1]);
    let t_band: Vec<f64> = (0..NUM).map(|k| t0 + (t1 - t0) * k as f64 / (NUM - 1) as f64).collect();
    let y_band: Vec<f64> = t_band.iter().map(|&x| interp(&tr, y_ref, x)).collect();
    let lo = y_band.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = y_band.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let w = if lo == hi {
        if lo == 0.0 {
            0.5
        } else {
            lo.abs() * DY
        }
    } else {
        (hi - lo) * DY
    };
    // scipy's minimum/maximum_filter1d, size 20, origin 0: window [i − 10, i + 9] (reflected
    // edges only repeat values already inside the clamped window).
    let (before, after) = (DX / 2, DX - DX / 2 - 1);
    let mut y_min = vec![0.0; NUM];
    let mut y_max = vec![0.0; NUM];
    for i in 0..NUM {
        let (a, b) = (i.saturating_sub(before), (i + after).min(NUM - 1));
        let win = &y_band[a..=b];
        y_min[i] = win.iter().cloned().fold(f64::INFINITY, f64::min) - w;
        y_max[i] = win.iter().cloned().fold(f64::NEG_INFINITY, f64::max) + w;
    }
    let mut out = 0usize;
    for (&ti, &yi) in t.iter().zip(y) {
        if ti > t_band[0] && ti < t_band[NUM - 1] {
            let (mn, mx) = (interp(&t_band, &y_min, ti), interp(&t_band, &y_max, ti));
            if yi < mn || yi > mx {
                out += 1;
            }
        }
    }
    out as f64 / t.len() as f64
}

/// numpy.interp: linear, clamped at the ends; `x` increasing.
fn interp(x: &[f64], y: &[f64], at: f64) -> f64 {
    let n = x.len();
    if at <= x[0] {
        return y[0];
    }
    if at >= x[n - 1] {
        return y[n - 1];
    }
    let k = x.partition_point(|&v| v <= at);
    let (x0, x1) = (x[k - 1], x[k]);
    y[k - 1] + (y[k] - y[k - 1]) * (at - x0) / (x1 - x0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn band_rule_accepts_identical_and_rejects_offset() {
        let t: Vec<f64> = (0..2001).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|x| x.sin()).collect();
        assert_eq!(band_outliers(&t, &y, &t, &y), 0.0);
        // +5 % of the range stays inside the ±10 % band; +25 % leaves it everywhere.
        let up: Vec<f64> = y.iter().map(|v| v + 0.1).collect();
        assert_eq!(band_outliers(&t, &up, &t, &y), 0.0);
        let far: Vec<f64> = y.iter().map(|v| v + 0.5).collect();
        assert!(band_outliers(&t, &far, &t, &y) > 0.9);
        // A constant zero reference gets a ±0.5 band.
        let z = vec![0.0; t.len()];
        let small: Vec<f64> = z.iter().map(|v| v + 0.4).collect();
        assert_eq!(band_outliers(&t, &small, &t, &z), 0.0);
    }

    #[test]
    fn csv_errors_name_line_and_column() {
        let e = Table::parse("time,\"\"\n0,1\n", "a.csv").unwrap_err();
        assert!(e.line == 1 && e.to_string().contains("variable name"), "{e}");
        // Plain and quoted headers, decimal and exponent numbers read the same.
        let plain = Table::parse("time,x\n0,27.715659388807616\n0.1,0.0000001\n", "a.csv").unwrap();
        let quoted = Table::parse("\"time\",\"x\"\n0e0,2.7715659388807616e1\n1e-1,1e-7\n", "b.csv").unwrap();
        assert_eq!(plain, quoted);
        let e = Table::parse("\"time\",\"x\"\n0,1\n1,nan\n", "a.csv").unwrap_err();
        assert!(
            e.line == 3 && e.to_string().contains("\"x\"") && e.to_string().contains("not finite"),
            "{e}"
        );
        let e = Table::parse("\"time\",\"x\"\n0,1\n2,1\n1,1\n", "a.csv").unwrap_err();
        assert!(e.line == 4 && e.to_string().contains("time"), "{e}");
        let e = Table::parse("\"t\",\"x\"\n0,1\n", "a.csv").unwrap_err();
        assert!(e.to_string().contains("\"time\""), "{e}");
        let e = Table::parse("\"time\",\"x\"\n0,1,2\n", "a.csv").unwrap_err();
        assert!(e.line == 2, "{e}");
        // Repeated time rows (events) are allowed.
        let t = Table::parse("\"time\",\"x\"\n0,0\n1,0\n1,5\n2,5\n", "a.csv").unwrap();
        let mut o = [0.0];
        t.interpolate(1.0, &mut o);
        assert_eq!(o[0], 5.0);
        t.interpolate(0.5, &mut o);
        assert_eq!(o[0], 0.0);
        t.interpolate(9.0, &mut o);
        assert_eq!(o[0], 5.0);
    }

    #[test]
    fn attack_input_tables() {
        let t = Table::attack_inputs(&[[0.0, 1.0, -2.0], [5.0, 1.0, -2.0]]);
        assert_eq!(t.names, ["time", "attack.delta_a", "attack.delta_i"]);
        let mut o = [0.0; 2];
        t.interpolate(2.5, &mut o);
        assert_eq!(o, [1.0, -2.0]);
        let s = Table::sampled_attack(|t| (t, -t * t), 0.5, 4);
        assert_eq!(s.time(), [0.0, 0.5, 1.0, 1.5, 2.0]);
        assert_eq!(s.column("attack.delta_i").unwrap(), [0.0, -0.25, -1.0, -2.25, -4.0]);
    }

    #[test]
    fn opt_round_trip_and_errors() {
        let o = Opt {
            start_time: 0.0,
            stop_time: 600.0,
            step_size: 0.01,
            rel_tol: 1e-9,
            abs_tol: 1e-9,
            output_interval: 0.2,
        };
        let dir = std::env::temp_dir().join(format!("opt-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("x_ref.opt");
        o.write(&p).unwrap();
        assert_eq!(Opt::read(&p).unwrap(), o);
        let e = Opt::parse("StartTime, 0\nStopTme, 5\n", "y.opt").unwrap_err();
        assert!(e.line == 2 && e.to_string().contains("StopTme"), "{e}");
    }
}
