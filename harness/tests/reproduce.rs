//! `caev reproduce --only`: a study runs alone and the report holds its section only.

use caev_harness::report::{self, Study};

mod common;
use common::{fmu, tmp};

#[test]
fn only_the_selected_study_runs_and_the_report_holds_its_section_alone() {
    let out = tmp("reproduce-only");
    report::reproduce(fmu(), &out, 0, &[Study::Claims]).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    let claims = report::claims::claims_markdown(
        &caev_harness::importer::Fmu::open(fmu()).unwrap(),
        &std::path::PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/reference")),
    )
    .unwrap();
    assert!(md.ends_with(&claims), "the claims section, last and whole:\n{md}");
    for other in ["## Case 1", "## Case 2", "## Generalisation", "## Robustness", "## Safe regions"] {
        assert!(!md.contains(other), "{other} ran although not selected:\n{md}");
    }
    // Nothing of the other studies was written.
    let written: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().into()).collect();
    assert_eq!(written, ["report.md"], "{written:?}");
}

#[test]
fn every_study_has_a_command_line_name_and_they_come_in_the_reports_order() {
    use clap::ValueEnum;
    let names: Vec<&str> = Study::ALL.iter().map(|s| s.name()).collect();
    assert_eq!(
        names,
        ["case1", "case2", "generalisation", "robustness", "onset-map", "safe-maps", "platoon", "claims"]
    );
    for s in Study::ALL {
        assert_eq!(Study::from_str(s.name(), false), Ok(s), "{}", s.name());
    }
    assert_eq!(Study::value_variants(), Study::ALL);
}
