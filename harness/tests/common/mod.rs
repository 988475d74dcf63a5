//! What the harness's integration tests share: the `caev` binary, one packed FMU per test
//! binary, and scratch folders.
#![allow(dead_code)] // each test binary uses its own part

use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

pub fn caev() -> Command {
    Command::new(env!("CARGO_BIN_EXE_caev"))
}

/// `$CAEV_FMU`, or one FMU (linux64, the binary these tests load) packed by this test binary.
pub fn fmu() -> &'static Path {
    static FMU: OnceLock<PathBuf> = OnceLock::new();
    FMU.get_or_init(|| {
        if let Some(p) = std::env::var_os("CAEV_FMU") {
            return PathBuf::from(p);
        }
        let out = std::env::temp_dir().join(format!("caev-test-fmu-{}", std::process::id()));
        let st = caev()
            .args(["pack", "--platforms", "linux64", "--out"])
            .arg(&out)
            .status()
            .expect("running caev pack");
        assert!(st.success(), "caev pack failed");
        out.join("SecureCaev.fmu")
    })
}

/// A fresh, empty scratch folder for this process and `name`.
pub fn tmp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("caev-t-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
