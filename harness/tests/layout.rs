//! docs/ARCHITECTURE.md's "What is where" names every source file of the four crates, so the
//! table cannot fall behind the tree (`lib.rs`, `mod.rs` and `main.rs` are implied by their folder).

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

#[test]
fn what_is_where_names_every_source_file() {
    let readme = std::fs::read_to_string(root().join("docs/ARCHITECTURE.md")).unwrap();
    let start = readme.find("## What is where").expect("docs/ARCHITECTURE.md has a 'What is where' section");
    let end = readme[start..].find("\n## ").map_or(readme.len(), |k| start + k);
    let section = &readme[start..end];
    let named: Vec<&str> = section.split('`').skip(1).step_by(2).collect();
    let mut files = Vec::new();
    for src in ["fmu-src/core/src", "fmu-src/fmi/src", "harness/src", "harness/train/src"] {
        rust_files(&root().join(src), &mut files);
    }
    assert!(files.len() > 50, "found only {} source files", files.len());
    let missing: Vec<String> = files
        .iter()
        .filter(|p| !matches!(p.file_name().and_then(|n| n.to_str()), Some("lib.rs" | "mod.rs" | "main.rs")))
        .filter(|p| {
            let name = p.file_name().unwrap().to_str().unwrap();
            let stem = name.trim_end_matches(".rs");
            !named.iter().any(|n| n.rsplit('/').next() == Some(name) || *n == stem)
        })
        .map(|p| p.strip_prefix(root()).unwrap_or(p).display().to_string())
        .collect();
    assert!(missing.is_empty(), "docs/ARCHITECTURE.md 'What is where' does not name: {missing:?}");
}
