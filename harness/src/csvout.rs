//! Plain CSV output (`caev simulate`, `caev battery`): an unquoted header of names, then rows of
//! shortest round-trip decimals (Rust's `{}` for f64: `27.715659388807616`, never `2.77e1`), no
//! units row — what pandas, FMPy's `read_csv` and spreadsheets read as is. Time columns are
//! written on their exact grid k·Δt ([`on_grid`]). The FMI cross-check files (goldens) keep their
//! own convention: `crate::verify::crosscheck::Table::write`.

use crate::error::{At, IoError};
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

pub struct Writer {
    path: PathBuf,
    out: BufWriter<File>,
}

impl Writer {
    pub fn create<'a>(path: &Path, header: impl IntoIterator<Item = &'a str>) -> Result<Writer, IoError> {
        if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
            std::fs::create_dir_all(dir).at(dir, "cannot create folder")?;
        }
        let f = File::create(path).at(path, "cannot create")?;
        let mut w = Writer { path: path.to_path_buf(), out: BufWriter::new(f) };
        let h: Vec<&str> = header.into_iter().collect();
        writeln!(w.out, "{}", h.join(",")).at(path, "write failed")?;
        Ok(w)
    }

    /// One row; values are written with Rust's shortest round-trip representation.
    pub fn row(&mut self, values: impl IntoIterator<Item = f64>) -> Result<(), IoError> {
        let mut first = true;
        for v in values {
            if !first {
                self.out.write_all(b",").at(&self.path, "write failed")?;
            }
            first = false;
            write!(self.out, "{v}").at(&self.path, "write failed")?;
        }
        self.out.write_all(b"\n").at(&self.path, "write failed")
    }

    pub fn finish(mut self) -> Result<(), IoError> {
        self.out.flush().at(&self.path, "write failed")
    }
}

/// `t` on the grid k·`dt` when it is within round-off (10⁻⁶·dt) of a grid point (a time accumulated by
/// adding steps, e.g. 0.9999999999999999 for 10 × 0.1, is written as k·dt = 1), else `t` itself
/// (an event located between grid points, such as the voltage cut-off).
pub fn on_grid(t: f64, dt: f64) -> f64 {
    if dt <= 0.0 || dt.is_nan() || !t.is_finite() {
        return t;
    }
    let k = (t / dt).round();
    let g = k * dt;
    // A millionth of a step: far above accumulated round-off, far below the 1e-6 s to which
    // the cut-off is located (for dt ≤ 1 s).
    if (t - g).abs() <= 1e-6 * dt {
        g
    } else {
        t
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn plain_decimals_unquoted_header() {
        let path = std::env::temp_dir().join(format!("caev-csvout-{}.csv", std::process::id()));
        let mut w = Writer::create(&path, ["time", "x"]).unwrap();
        w.row([on_grid((0..10).map(|_| 0.1).sum::<f64>(), 0.1), 27.715659388807616]).unwrap();
        w.row([1e-7, -3.0e20]).unwrap();
        w.finish().unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::remove_file(&path).unwrap();
        assert_eq!(text, "time,x\n1,27.715659388807616\n0.0000001,-300000000000000000000\n");
        // Shortest round trip: every value reads back to the same bits.
        for (v, s) in [(27.715659388807616, "27.715659388807616"), (1e-7, "0.0000001")] {
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), f64::to_bits(v));
        }
    }

    #[test]
    fn grid_snapping_only_within_round_off() {
        let mut t = 0.0;
        for k in 1..=100_000u32 {
            t += 0.01;
            assert_eq!(on_grid(t, 0.01), k as f64 * 0.01, "k = {k}, t = {t}");
        }
        // A located event between grid points stays where it is.
        assert_eq!(on_grid(2.718_281_7, 0.01), 2.718_281_7);
        assert_eq!(on_grid(1.000_001, 0.01), 1.000_001);
    }
}
