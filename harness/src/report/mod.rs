//! `caev reproduce`: the paper's case studies run through the FMU, with figures in the spirit of
//! the paper's and a `report.md` linking them with the metrics tables. One module per section
//! of the report, each section its own function; [`reproduce`] runs them in order and writes
//! the report. The recorded runs they share are in [`traces`].

pub mod case1;
pub mod case2;
pub mod claims;
pub mod generalisation;
pub mod onset_map;
pub mod robustness;
pub mod safe_maps;
pub mod stages;
pub mod traces;

pub use case2::case2_figure;
pub use stages::{Stages, Study};

use crate::error::{At, IoError};
use crate::importer::{Fmu, ImportError};
use crate::plots;
use caev_core::DefenderMode;
use std::fmt::Write as _;
use std::path::Path;

/// Why `caev reproduce` could not write its report: the study that failed.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error(transparent)]
    Sweep(#[from] crate::sweep::SweepError),
    #[error(transparent)]
    NoCode(#[from] crate::modes::NoCode),
    #[error(transparent)]
    Robustness(#[from] robustness::RobustnessError),
    #[error(transparent)]
    Campaign(#[from] crate::campaign::CampaignError),
    #[error(transparent)]
    Platoon(#[from] crate::platoon::PlatoonError),
    #[error(transparent)]
    Reference(#[from] crate::verify::reference::ReferenceError),
    #[error(transparent)]
    Plot(#[from] plots::PlotError),
    #[error(transparent)]
    Io(#[from] IoError),
    /// Output the report expected and did not find (the message says what).
    #[error("{0}")]
    Missing(String),
    #[error("{0}")]
    Number(#[from] std::num::ParseFloatError),
    #[error("writing the report: {0}")]
    Format(#[from] std::fmt::Error),
}

type Result<T, E = ReportError> = std::result::Result<T, E>;

/// Every defender the FMU embeds, the oracle (the bound) last.
pub const DEFENDERS: [DefenderMode; 5] = [
    DefenderMode::Off,
    DefenderMode::Baseline,
    DefenderMode::Ppo,
    DefenderMode::PpoPaper,
    DefenderMode::Oracle,
];

/// Everything `caev reproduce` writes into `out`: each selected study's runs, figures and
/// tables, then `report.md` with their sections (maps on a `map_grid` × `map_grid` grid; 0
/// skips them).
pub fn reproduce(fmu_path: &Path, out: &Path, map_grid: usize, only: &[Study]) -> Result<()> {
    std::fs::create_dir_all(out).at(out, "cannot create")?;
    let fmu = Fmu::open(fmu_path)?;
    let selected: Vec<Study> =
        Study::ALL.into_iter().filter(|s| only.is_empty() || only.contains(s)).collect();
    let mut stages = Stages::new(&selected);
    let mut sections = Vec::new();
    for &s in &selected {
        stages.begin(s);
        sections.push(study(s, fmu_path, &fmu, out, map_grid, &stages)?);
        stages.end(s);
    }
    stages.finish();
    let mut md = String::from("# Secure CAEV — reproduction of the paper's case studies through the FMU\n\n");
    writeln!(
        md,
        "FMU: `{}`. Every run below went through the FMU file (the harness's Rust importer, over `libloading`).\n",
        fmu_path.canonicalize().unwrap_or_else(|_| fmu_path.to_path_buf()).display()
    )?;
    for section in &sections {
        md += section;
    }
    std::fs::write(out.join("report.md"), md).at(out, "write failed")?;
    Ok(())
}

/// One study's section of the report (its runs, figures and files written into `out`).
fn study(
    s: Study,
    fmu_path: &Path,
    fmu: &Fmu,
    out: &Path,
    map_grid: usize,
    stages: &Stages,
) -> Result<String> {
    let defenders = &DEFENDERS;
    Ok(match s {
        Study::Case1 => case1::section(fmu, out, defenders, stages)?,
        Study::Case2 => case2::section(fmu_path, fmu, out, defenders, stages)?,
        Study::Generalisation => {
            let mut md = String::from("## Generalisation: whole 600-s runs\n\n");
            md += "UDDS, HWFET and sine attacks are in the training distribution; these whole 600-s runs are not in any training \
                   or validation set (those are 30-s windows at random points of the cycles); the held-out test set is \
                   docs/results/defenders/report.md. Regret is the paper reward's shortfall from the oracle on the same run (0 = as good as the oracle).\n\n";
            md += &generalisation::table(fmu, defenders, stages)?;
            md + "\n"
        }
        Study::Robustness => robustness::section(fmu, defenders, &case2::variants(), stages)?,
        Study::OnsetMap => {
            "## Where in the drive cycle an attack hurts (campaign: onset × Δa)\n\n".to_string()
                + &onset_map::section(fmu_path, out, defenders)?
        }
        Study::SafeMaps => safe_maps::section(fmu_path, out, defenders, map_grid)?,
        Study::Platoon => crate::platoon::string_stability::section(fmu_path, out)?,
        Study::Claims => {
            let references = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/reference");
            claims::claims_markdown(fmu, &references)?
        }
    })
}
