//! `docs/ARCHITECTURE.md` names every source file of the four crates, so the file map cannot fall
//! behind the tree: each crate's section (its heading names the crate's source folder) lists
//! the crate's files by their path in that folder; a folder's `mod.rs` is named by the folder
//! (`sweep/`), `lib.rs` and `main.rs` by the crate.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/.."))
}

fn rust_files(dir: &Path, out: &mut Vec<PathBuf>) {
    for entry in std::fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
        let path = entry.unwrap().path();
        if path.is_dir() {
            rust_files(&path, out);
        } else if path.extension().is_some_and(|x| x == "rs") {
            out.push(path);
        }
    }
}

/// The names in backticks of the section whose heading names `src` (`## … (`src/`)`).
fn section<'a>(doc: &'a str, src: &str) -> Vec<&'a str> {
    let heading = format!("(`{src}/`)");
    let start = doc
        .match_indices("\n## ")
        .map(|(k, _)| k + 1)
        .find(|&k| doc[k..].lines().next().is_some_and(|l| l.contains(&heading)))
        .unwrap_or_else(|| panic!("docs/ARCHITECTURE.md has no section headed with {heading}"));
    let end = doc[start + 1..].find("\n## ").map_or(doc.len(), |k| start + 1 + k);
    doc[start..end].split('`').skip(1).step_by(2).collect()
}

/// The name a file must be listed under: its path in `src` (`mod.rs`: its folder with a `/`).
fn listed_as(file: &Path, src: &Path) -> Option<String> {
    let rel = file.strip_prefix(src).ok()?.to_string_lossy().replace('\\', "/");
    match file.file_name()?.to_str()? {
        "lib.rs" | "main.rs" if !rel.contains('/') => None,
        "mod.rs" => Some(rel.trim_end_matches("mod.rs").to_string()),
        _ => Some(rel),
    }
}

#[test]
fn architecture_names_every_source_file() {
    let doc = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let mut missing = Vec::new();
    let mut count = 0;
    for src in ["fmu-src/core/src", "fmu-src/fmi/src", "harness/src", "harness/train/src"] {
        let named = section(&doc, src);
        let dir = root().join(src);
        let mut files = Vec::new();
        rust_files(&dir, &mut files);
        count += files.len();
        for f in &files {
            if let Some(name) = listed_as(f, &dir) {
                if !named.contains(&name.as_str()) {
                    missing.push(format!("{src}/{name}"));
                }
            }
        }
    }
    assert!(count > 100, "found only {count} source files");
    assert!(missing.is_empty(), "docs/ARCHITECTURE.md does not name: {missing:?}");
}
