//! `caev pack`: build the release cdylib and write the FMU.

use anyhow::Result;
use caev_harness::package::pack;
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output .fmu file (FMI 2.0; the FMI 3.0 archive goes beside it as NAME-fmi3.fmu), or a
    /// folder that receives SecureCaev.fmu and SecureCaev-fmi3.fmu.
    #[arg(long, default_value = "dist/SecureCaev.fmu")]
    pub out: PathBuf,
    /// Workspace root (default: the one this binary was built from).
    #[arg(long)]
    pub root: Option<PathBuf>,
    /// Platforms to pack, comma-separated: linux64, win64, darwin64; `auto` packs every
    /// one whose toolchain is present and names the skipped ones with the reason.
    #[arg(long, value_delimiter = ',', default_value = "auto")]
    pub platforms: Vec<String>,
}

pub fn run(args: &Args) -> Result<ExitCode> {
    let root = args.root.clone().unwrap_or_else(super::workspace_root);
    let packed = pack::pack(&root, &args.out, &pack::Selection::parse(&args.platforms)?)?;
    print!(
        "wrote {} (FMI 2.0) and {} (FMI 3.0)\n{}",
        packed.path.display(),
        packed.path3.display(),
        packed.summary()
    );
    Ok(ExitCode::SUCCESS)
}
