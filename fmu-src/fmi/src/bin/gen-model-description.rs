//! Regenerate the checked-in `modelDescription/modelDescription.xml` (FMI 2.0),
//! `modelDescription/fmi3/modelDescription.xml` (FMI 3.0) and `fmu-src/fmi/VARIABLES.md` from
//! the variable table.
//!
//! `cargo run -p caev-fmu --bin gen-model-description [WORKSPACE_ROOT]`
//! (`--check` only compares and exits 1 on a difference).

use secure_caev::Version;
use std::path::PathBuf;
use std::process::ExitCode;

fn main() -> ExitCode {
    let mut check = false;
    let mut root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../..");
    for a in std::env::args().skip(1) {
        if a == "--check" {
            check = true;
        } else {
            root = PathBuf::from(a);
        }
    }
    let files = [
        (root.join("modelDescription/modelDescription.xml"), secure_caev::model_description(Version::Fmi2)),
        (
            root.join("modelDescription/fmi3/modelDescription.xml"),
            secure_caev::model_description(Version::Fmi3),
        ),
        (root.join("fmu-src/fmi/VARIABLES.md"), secure_caev::docs::variables_markdown()),
    ];
    let mut stale = false;
    for (path, text) in &files {
        let same = std::fs::read_to_string(path).is_ok_and(|old| old == *text);
        if check {
            if !same {
                eprintln!("{} is out of date", path.display());
                stale = true;
            }
            continue;
        }
        if same {
            println!("{} unchanged", path.display());
            continue;
        }
        if let Some(dir) = path.parent() {
            if let Err(e) = std::fs::create_dir_all(dir) {
                eprintln!("cannot create {}: {e}", dir.display());
                return ExitCode::FAILURE;
            }
        }
        if let Err(e) = std::fs::write(path, text) {
            eprintln!("cannot write {}: {e}", path.display());
            return ExitCode::FAILURE;
        }
        println!("wrote {}", path.display());
    }
    if stale {
        ExitCode::FAILURE
    } else {
        ExitCode::SUCCESS
    }
}
