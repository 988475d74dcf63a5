//! Result files: one CSV row per scenario (all axes, status, metrics).
//!
//! A shard appends each row to `<stem>.log` as it finishes (the resume cache: a rerun skips the
//! keys found there, a torn last line from a killed run is dropped and recomputed) and, when
//! every scenario of the shard is done, writes `<stem>.csv` sorted by scenario index. Merging
//! sorts the rows of all shards by index into `results.csv`; since a row's text depends only on
//! its scenario, the merge is bitwise the unsharded `results.csv`.

use super::plan::{Plan, Shard};
use super::runner::Outcome;
use super::spec::{Scenario, AXES};
use super::{CampaignError, Result};
use crate::error::At;
use std::collections::HashMap;
use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::Mutex;

/// The columns: index, key, the axes, the parameters, the outcome, the metrics.
pub fn header(plan: &Plan) -> String {
    let mut h: Vec<String> =
        ["index", "key"].into_iter().chain(AXES.iter().map(|a| a.name)).map(String::from).collect();
    h.extend(plan.spec.params.iter().map(|p| p.0.clone()));
    h.extend(["status", "safe", "t_end", "t_unsafe", "min_margin", "min_gap"].map(String::from));
    h.extend(plan.spec.metrics.iter().map(|m| m.column()));
    h.join(",")
}

/// A row (no newline). Floats shortest-round-trip (`inf` for +∞). A metric the FMU reported
/// as NaN is written `NaN` (the row records it; the campaign goes on); NaN anywhere else is an
/// error.
pub fn row(key: &str, s: &Scenario, o: &Outcome) -> Result<String> {
    let mut r = scenario_fields(key, s);
    r += &format!(
        ",{},{},{:?},{:?},{:?},{:?}",
        o.status.name(),
        (o.status == super::runner::Status::Safe) as u8,
        o.t_end,
        o.t_unsafe,
        o.min_margin,
        o.min_gap
    );
    if r.contains("NaN") {
        return Err(CampaignError::Results(format!(
            "scenario {} ({key}): the FMU reported NaN: {r}",
            s.index
        )));
    }
    for v in &o.metrics {
        r += &format!(",{v:?}");
    }
    Ok(r)
}

/// The fields a row's scenario fixes: index, key, the axes, the parameters.
fn scenario_fields(key: &str, s: &Scenario) -> String {
    let mut r = format!("{},{key}", s.index);
    for a in &AXES {
        r += ",";
        r += &(a.column)(s);
    }
    for v in &s.params {
        r += &format!(",{v:?}");
    }
    r
}

/// The outcome's columns after the scenario's: status, safe, t_end, t_unsafe, min_margin,
/// min_gap (then the metrics).
const OUTCOME_FIELDS: usize = 6;

/// Check a row read back (a resumed log, a shard being merged) against the one its scenario
/// would be written as: the scenario's fields exactly, the field count, the status vocabulary,
/// `safe` agreeing with it, every other field a number (NaN only in a metric).
fn check_row(line: &str, plan: &Plan, idx: u64, key: &str, path: &Path, ln: usize) -> Result<()> {
    let bad = |why: String| {
        CampaignError::Results(format!(
            "{}:{ln}: scenario {idx}: {why} (the file was edited or written by another version; \
             delete the line to run it again)",
            path.display()
        ))
    };
    let s = plan.scenario(idx)?;
    let want = scenario_fields(key, &s);
    let n_scenario = want.split(',').count();
    let fields: Vec<&str> = line.split(',').collect();
    let n = n_scenario + OUTCOME_FIELDS + plan.spec.metrics.len();
    if fields.len() != n {
        return Err(bad(format!("{} fields, the header has {n}", fields.len())));
    }
    if fields[..n_scenario].join(",") != want {
        return Err(bad(format!("the scenario's fields are not `{want}`")));
    }
    let out = &fields[n_scenario..];
    let status = out[0];
    if !["safe", "unsafe", "model_stop"].contains(&status) {
        return Err(bad(format!("status `{status}` is not one of safe, unsafe, model_stop")));
    }
    if out[1] != if status == "safe" { "1" } else { "0" } {
        return Err(bad(format!("safe = `{}` disagrees with status `{status}`", out[1])));
    }
    for (k, v) in out[2..].iter().enumerate() {
        match v.parse::<f64>() {
            Ok(x) if !x.is_nan() || k >= OUTCOME_FIELDS - 2 => {}
            _ => return Err(bad(format!("field {} `{v}` is not a number", n_scenario + 3 + k))),
        }
    }
    Ok(())
}

/// Index and key of a row.
fn index_key<'l>(line: &'l str, path: &Path, ln: usize) -> Result<(u64, &'l str)> {
    let mut f = line.splitn(3, ',');
    let idx = f.next().unwrap_or("");
    let key = f.next().unwrap_or("");
    let idx: u64 = idx.parse().map_err(|e| {
        CampaignError::Results(format!(
            "{}:{}: field `index` `{idx}` is not an integer: {e}",
            path.display(),
            ln
        ))
    })?;
    if key.len() != 16 {
        return Err(CampaignError::Results(format!(
            "{}:{}: field `key` `{key}` is not a 16-digit hex key",
            path.display(),
            ln
        )));
    }
    Ok((idx, key))
}

/// The append-only log of one shard, doubling as its resume cache.
pub struct Log {
    pub path: PathBuf,
    /// Finished rows by index (only rows whose key matches the plan's scenario at that index).
    pub done: Mutex<HashMap<u64, String>>,
    file: Mutex<File>,
}

impl Log {
    pub fn open(dir: &Path, plan: &Plan, shard: Shard) -> Result<Log> {
        std::fs::create_dir_all(dir).at(dir, "cannot create")?;
        let path = dir.join(format!("{}.log", shard.file_stem()));
        let header = header(plan);
        let mut done = HashMap::new();
        let file = std::fs::OpenOptions::new()
            .create(true)
            .read(true)
            .append(true)
            .open(&path)
            .at(&path, "cannot open")?;
        // One writer per shard: a second run on the same shard (a retried task whose first
        // attempt still runs) is refused rather than interleaved.
        file.try_lock().map_err(|_| {
            CampaignError::Results(format!(
                "{}: locked by another `caev campaign run` on this shard",
                path.display()
            ))
        })?;
        let mut text = std::fs::read_to_string(&path).at(&path, "cannot read")?;
        if !text.is_empty() && !text.ends_with('\n') {
            let keep = text.rfind('\n').map_or(0, |k| k + 1);
            text.truncate(keep);
            file.set_len(keep as u64).at(&path, "cannot drop the torn last line")?;
        }
        let mut lines = text.lines();
        match lines.next() {
            None => {
                let mut f = &file;
                writeln!(f, "{header}").at(&path, "write failed")?;
            }
            Some(h) if h == header => {}
            Some(h) => return Err(CampaignError::Results(format!(
                "{}:1: the columns `{h}` are not this spec's `{header}` (another spec's results? use another --out)",
                path.display()
            ))),
        }
        for (ln, line) in lines.enumerate() {
            let (idx, key) = index_key(line, &path, ln + 2)?;
            if idx < plan.total && idx % shard.count == shard.index && plan.key(&plan.scenario(idx)?) == key {
                check_row(line, plan, idx, key, &path, ln + 2)?;
                done.insert(idx, line.to_string());
            }
        }
        Ok(Log { path, done: Mutex::new(done), file: Mutex::new(file) })
    }

    pub fn is_done(&self, index: u64) -> bool {
        self.done.lock().map(|d| d.contains_key(&index)).unwrap_or(false)
    }

    pub fn append(&self, index: u64, line: String) -> Result<()> {
        {
            let mut f = self.file.lock().map_err(|_| CampaignError::Poisoned("results log"))?;
            f.write_all(format!("{line}\n").as_bytes()).at(&self.path, "write failed")?;
        }
        self.done.lock().map_err(|_| CampaignError::Poisoned("results log"))?.insert(index, line);
        Ok(())
    }
}

/// Write `rows` (index → line), which must hold every index in `indices`, sorted, to `path`
/// through a temporary file and a rename (a reader never sees a partial file).
pub fn write_sorted(
    path: &Path,
    header: &str,
    rows: &HashMap<u64, String>,
    indices: impl Iterator<Item = u64>,
) -> Result<()> {
    let tmp = path.with_extension("csv.tmp");
    let mut out = std::io::BufWriter::new(File::create(&tmp).at(&tmp, "cannot create")?);
    writeln!(out, "{header}").at(&tmp, "write failed")?;
    for i in indices {
        let line =
            rows.get(&i).ok_or_else(|| CampaignError::Results(format!("scenario {i} has no result")))?;
        writeln!(out, "{line}").at(&tmp, "write failed")?;
    }
    out.flush().at(&tmp, "write failed")?;
    drop(out);
    Ok(std::fs::rename(&tmp, path).at(path, "cannot write")?)
}

/// Read a finished shard file: its rows by index, checked against the plan.
pub fn read_shard(path: &Path, plan: &Plan, header: &str, rows: &mut HashMap<u64, String>) -> Result<()> {
    let text = std::fs::read_to_string(path).at(path, "cannot read")?;
    let mut lines = text.lines();
    if lines.next() != Some(header) {
        return Err(CampaignError::Results(format!(
            "{}:1: the columns are not this spec's `{header}`",
            path.display()
        )));
    }
    for (ln, line) in lines.enumerate() {
        let (idx, key) = index_key(line, path, ln + 2)?;
        if idx >= plan.total || plan.key(&plan.scenario(idx)?) != key {
            return Err(CampaignError::Results(format!(
                "{}:{}: scenario {idx} with key {key} is not in this spec's plan",
                path.display(),
                ln + 2
            )));
        }
        check_row(line, plan, idx, key, path, ln + 2)?;
        if rows.insert(idx, line.to_string()).is_some() {
            return Err(CampaignError::Results(format!(
                "{}:{}: scenario {idx} appears twice among the shards",
                path.display(),
                ln + 2
            )));
        }
    }
    Ok(())
}

/// Merge the finished shard files `shard-*-of-N.csv` in `dir` into `dir/results.csv`.
pub fn merge(dir: &Path, plan: &Plan, count: u64) -> Result<PathBuf> {
    super::identity::check_merge(dir, count)?;
    let header = header(plan);
    let mut rows = HashMap::new();
    for i in 0..count {
        let p = dir.join(format!("{}.csv", Shard { index: i, count }.file_stem()));
        if !p.exists() {
            return Err(CampaignError::Results(format!(
                "{}: missing (run `caev campaign run --shard {i}/{count}` first)",
                p.display()
            )));
        }
        read_shard(&p, plan, &header, &mut rows)?;
    }
    if rows.len() as u64 != plan.total {
        return Err(CampaignError::Results(format!(
            "{}: the shards hold {} of the plan's {} scenarios",
            dir.display(),
            rows.len(),
            plan.total
        )));
    }
    let out = dir.join("results.csv");
    write_sorted(&out, &header, &rows, 0..plan.total)?;
    Ok(out)
}
