//! The append-only results file of a sweep, doubling as its resume cache: every run is appended
//! as it finishes, with the settings in its key, so an interrupted sweep resumes from it.

use super::{run_point, Point, Result, Settings, SweepError};
use crate::error::At;
use crate::importer::Fmu;
use crate::modes;
use caev_core::enumeration::Enumeration;
use caev_core::DefenderMode;
use std::collections::HashMap;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The append-only results file, doubling as the resume cache.
pub struct Cache {
    path: PathBuf,
    key: String,
    known: Mutex<HashMap<(DefenderMode, u64, u64), Point>>,
    file: Mutex<std::fs::File>,
}

const HEADER: &str = "settings,defender,delta_a,delta_i,safe,min_margin,min_gap,u_rl_min,t_end,model_stop";
const FIELDS: usize = 10;

impl Cache {
    pub fn open(path: &Path, s: &Settings) -> Result<Cache> {
        let key = s.key();
        let mut known = HashMap::new();
        if let Ok(mut text) = std::fs::read_to_string(path) {
            // A run interrupted mid-write leaves a torn last line: drop it (it is recomputed).
            if !text.is_empty() && !text.ends_with('\n') {
                let keep = text.rfind('\n').map_or(0, |k| k + 1);
                text.truncate(keep);
                std::fs::OpenOptions::new()
                    .write(true)
                    .open(path)
                    .and_then(|f| f.set_len(keep as u64))
                    .at(path, "cannot drop the torn last line")?;
            }
            for (ln, line) in text.lines().enumerate().skip(1) {
                let f: Vec<&str> = line.split(',').collect();
                let bad =
                    |message: String| SweepError::Results { path: path.to_path_buf(), line: ln + 1, message };
                if f.len() != FIELDS {
                    return Err(bad(format!("expected {FIELDS} fields, found {}", f.len())));
                }
                if f[0] != key {
                    continue;
                }
                let num = |k: usize| -> Result<f64> {
                    f[k].parse::<f64>().map_err(|e| bad(format!("field {} `{}`: {e}", k + 1, f[k])))
                };
                let defender = num(1)?;
                let Some(defender) =
                    DefenderMode::from_code(defender as i64).filter(|_| defender.fract() == 0.0)
                else {
                    return Err(bad(format!("field 2 `{}`: not a defender mode code", f[1])));
                };
                let p = Point {
                    defender,
                    delta_a: num(2)?,
                    delta_i: num(3)?,
                    safe: num(4)? != 0.0,
                    min_margin: num(5)?,
                    min_gap: num(6)?,
                    u_rl_min: num(7)?,
                    t_end: num(8)?,
                    model_stop: num(9)? != 0.0,
                };
                known.insert((p.defender, p.delta_a.to_bits(), p.delta_i.to_bits()), p);
            }
        }
        if let Some(d) = path.parent() {
            std::fs::create_dir_all(d).at(d, "cannot create")?;
        }
        let fresh = !path.exists() || std::fs::metadata(path).map(|m| m.len() == 0).unwrap_or(true);
        let mut file =
            std::fs::OpenOptions::new().create(true).append(true).open(path).at(path, "cannot open")?;
        if fresh {
            writeln!(file, "{HEADER}").at(path, "write failed")?;
        }
        Ok(Cache { path: path.to_path_buf(), key, known: Mutex::new(known), file: Mutex::new(file) })
    }

    pub fn cached(&self) -> usize {
        self.known.lock().map(|k| k.len()).unwrap_or(0)
    }

    /// The point's result, from the cache or by running it (and appending it at once).
    pub fn get(&self, fmu: &Fmu, defender: DefenderMode, da: f64, di: f64, s: &Settings) -> Result<Point> {
        let k = (defender, da.to_bits(), di.to_bits());
        if let Some(p) = self.known.lock().ok().and_then(|m| m.get(&k).copied()) {
            return Ok(p);
        }
        let p = run_point(fmu, defender, da, di, s)?;
        let line = format!(
            "{},{},{},{},{},{},{},{},{},{}\n",
            self.key,
            modes::key(p.defender),
            p.delta_a,
            p.delta_i,
            p.safe as u8,
            p.min_margin,
            p.min_gap,
            p.u_rl_min,
            p.t_end,
            p.model_stop as u8
        );
        let mut f = self.file.lock().map_err(|_| SweepError::Poisoned("results file"))?;
        f.write_all(line.as_bytes()).and_then(|_| f.flush()).at(&self.path, "write failed")?;
        drop(f);
        if let Ok(mut m) = self.known.lock() {
            m.insert(k, p);
        }
        Ok(p)
    }
}
