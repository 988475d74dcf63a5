//! The model a shard's results came from: the FMU's GUID and a hash of its platform binary,
//! written beside the shard's log as `<stem>.fmu-id` on its first run. A resume with another model
//! (a rebuilt binary keeps its GUID when the interface is unchanged) or a merge of shards from
//! two models is refused, naming both, instead of mixing two model versions in one table.

use super::plan::{fnv1a64, Shard};
use super::{CampaignError, Result};
use crate::error::At;
use crate::importer::Fmu;
use std::path::{Path, PathBuf};

/// The identity text of `fmu`: `guid <GUID>` and `binary <path in the archive> fnv1a64 <hash>`.
pub fn of(fmu: &Fmu) -> Result<String> {
    let hash = fnv1a64(&fmu.binary_bytes()?);
    Ok(format!("guid {}\nbinary {} fnv1a64 {hash:016x}\n", fmu.guid, fmu.binary))
}

/// Where a shard's identity is kept.
pub fn path(dir: &Path, shard: Shard) -> PathBuf {
    dir.join(format!("{}.fmu-id", shard.file_stem()))
}

/// Write the shard's identity, or check the one written by an earlier run against `fmu`'s.
pub fn check_or_write(dir: &Path, shard: Shard, fmu: &Fmu) -> Result<()> {
    let p = path(dir, shard);
    let mine = of(fmu)?;
    match std::fs::read_to_string(&p) {
        Ok(old) if old == mine => Ok(()),
        Ok(old) => Err(CampaignError::Results(format!(
            "{}: the results there come from another model ({}); {} is {} (use that FMU, or another --out)",
            p.display(),
            one_line(&old),
            fmu.name,
            one_line(&mine)
        ))),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            Ok(std::fs::write(&p, mine).at(&p, "cannot write")?)
        }
        Err(e) => Err(CampaignError::Results(format!("{}: cannot read: {e}", p.display()))),
    }
}

/// Check that the shards about to be merged come from one model (shards without an identity,
/// written before it was kept, are not compared).
pub fn check_merge(dir: &Path, count: u64) -> Result<()> {
    let mut first: Option<(PathBuf, String)> = None;
    for index in 0..count {
        let p = path(dir, Shard { index, count });
        let Ok(id) = std::fs::read_to_string(&p) else { continue };
        match &first {
            None => first = Some((p, id)),
            Some((q, other)) if *other != id => {
                return Err(CampaignError::Results(format!(
                    "{}: shards from two models: {} ({}) and {} ({})",
                    dir.display(),
                    q.display(),
                    one_line(other),
                    p.display(),
                    one_line(&id)
                )))
            }
            Some(_) => {}
        }
    }
    Ok(())
}

fn one_line(id: &str) -> String {
    id.trim().replace('\n', ", ")
}
