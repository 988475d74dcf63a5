//! `caev reproduce`: pack the FMU for this platform into dist/, run Case 1 and the report's studies through it.

use anyhow::Result;
use caev_harness::package::{pack, platform::Platform};
use caev_harness::report::Study;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(long, default_value = "out/reproduce")]
    pub out: PathBuf,
    /// Grid points per axis of the 2-D safe-region maps (0: skip them).
    #[arg(long, default_value_t = 20)]
    pub map_grid: usize,
    /// Run only these studies (comma-separated; default: all), the report holding their sections.
    #[arg(long, value_delimiter = ',')]
    pub only: Vec<Study>,
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let root = super::workspace_root();
    // The host's binary only: the studies load nothing else, and cross builds would compile
    // every crate once more per platform before the first result (`caev pack` packs them all).
    let platforms = Platform::host().map_or(pack::Selection::Auto, |p| pack::Selection::Only(vec![p]));
    let packed = pack::pack(&root, &root.join("dist/SecureCaev.fmu"), &platforms)?;
    let fmu = packed.path.clone();
    print!("FMU written to {}\n{}", fmu.display(), packed.summary());
    if args.only.is_empty() || args.only.contains(&Study::Case1) {
        super::case1::run(&super::case1::Args { out: None })?;
    }
    let t0 = std::time::Instant::now();
    caev_harness::report::reproduce(&fmu, &args.out, args.map_grid, &args.only)?;
    println!(
        "\nfigures, sweeps and report written to {} ({:.1} s)",
        args.out.join("report.md").display(),
        t0.elapsed().as_secs_f64()
    );
    Ok(ExitCode::SUCCESS)
}
