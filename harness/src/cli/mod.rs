//! The `caev` subcommands that live in the binary: each module holds one subcommand's options
//! (a `clap::Args` struct) and its `run`. Platoon, campaign and train keep theirs beside their
//! library code (`caev_harness::platoon::cli`, `caev_harness::campaign::cli`, `caev_train`).

pub mod battery;
pub mod case1;
pub mod pack;
pub mod reproduce;
pub mod simulate;
pub mod sweep;
pub mod verify;

use std::path::PathBuf;
use std::process::ExitCode;

/// The workspace this binary was built from.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

/// Success or failure as the process's exit status.
pub fn exit(ok: bool) -> ExitCode {
    if ok {
        ExitCode::SUCCESS
    } else {
        ExitCode::FAILURE
    }
}

/// An error and its causes on one line, each cause once: an error whose own text already
/// quotes its source (`path: cannot read: <io error>`) is not followed by that source again.
pub fn message(e: &anyhow::Error) -> String {
    let mut text = String::new();
    for cause in e.chain() {
        let c = cause.to_string();
        if text.is_empty() {
            text = c;
        } else if !text.contains(&c) {
            text = format!("{text}: {c}");
        }
    }
    text
}
