//! Campaigns end to end (spec errors, plan and keys, sharded runs merged bitwise, resume,
//! attack shapes, parameter axes) and boundary-traced maps against the exhaustive grid.

use caev_core::enumeration::Enumeration;
use caev_core::DefenderMode;
use caev_harness::campaign::plan::{fnv1a64, Plan, Shard};
use caev_harness::campaign::runner::{self, Status};
use caev_harness::campaign::spec::{Kind, Spec};
use caev_harness::importer::Fmu;
use caev_harness::run::Criterion;
use caev_harness::sweep::boundary;
use caev_harness::sweep::{self, Settings};
use std::collections::HashSet;
use std::path::{Path, PathBuf};

mod common;
use common::{caev, fmu, tmp};

fn spec_file(dir: &Path, text: &str) -> PathBuf {
    let p = dir.join("spec.toml");
    std::fs::write(&p, text).unwrap();
    p
}

const SMALL: &str = r#"
[run]
stop_time = 3.0
criterion = "collision"
[attack]
ramp_time = 1.0
period = 1.0
[axes]
delta_a = { from = 0.0, to = 15.0, count = 4 }
delta_i = [0.0, -30.0]
kind = ["step", "ramp", "sine", "pulse"]
defender = ["off", "oracle"]
[record]
metrics = ["min:d", "max:current", "final:soc"]
"#;

fn run(spec: &Path, out: &Path, shard: Option<&str>) -> String {
    let mut c = caev();
    c.args(["campaign", "run"]).arg(spec).arg("--out").arg(out).arg("--fmu").arg(fmu());
    if let Some(s) = shard {
        c.args(["--shard", s]);
    }
    let o = c.output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

#[test]
fn bad_specs_name_file_line_and_key() {
    let dir = tmp("bad");
    let cases = [
        ("[run]\nstop_time = -1.0\n", ":2: `run.stop_time`", "> 0"),
        ("[run]\nstop_time = 1.005\n", ":2: `run.stop_time`", "whole number of steps"),
        ("[run]\ncriterion = \"gap\"\n", ":2: `run.criterion`", "margin, collision"),
        ("[axes]\n\nkind = [\"step\", \"saw\"]\n", ":3: `axes.kind`", "step, ramp, sine, pulse"),
        ("[axes]\ndefender = [\"hero\"]\n", ":2: `axes.defender`", "off, baseline, oracle, ppo"),
        ("[axes]\nonset = [-1.0]\n", ":2: `axes.onset`", "allowed range [0,"),
        ("[axes]\ndelta_a = { from = 0, to = 1 }\n", ":2: `axes.delta_a`", "`count` or `step`"),
        ("[axes]\ndelta_a = { from = 0, to = 1, count = 0 }\n", ":2: `axes.delta_a`", "count = 0"),
        ("[axes]\nend = [5.0]\nduration = [1.0]\n", ":2: `axes.end`", "not both"),
        ("[axes.params]\n\"defender.mode\" = [1]\n", ":2: `axes.params.\"defender.mode\"`", "own axis"),
        ("[record]\nmetrics = [\"avg:d\"]\n", ":2: `record.metrics`", "min:VAR"),
        ("[run]\nstopp_time = 1.0\n", "line 2", "stopp_time"),
    ];
    for (text, at, why) in cases {
        let p = spec_file(&dir, text);
        let e = format!("{:#}", Spec::load(&p).unwrap_err());
        assert!(e.contains(&p.display().to_string()) && e.contains(at) && e.contains(why), "{text:?} → {e}");
    }
    // Names checked against the FMU at run time, still naming the spec line.
    let p = spec_file(&dir, "[axes.params]\n\"cacc.kp\" = [0.5]\n\"noise.sed\" = [1]\n[record]\nmetrics = [\"min:d\", \"max:nope\"]\n");
    let o = caev()
        .args(["campaign", "run"])
        .arg(&p)
        .arg("--fmu")
        .arg(fmu())
        .arg("--out")
        .arg(dir.join("o"))
        .output()
        .unwrap();
    assert!(!o.status.success());
    let e = String::from_utf8_lossy(&o.stderr);
    assert!(e.contains("spec.toml:3: `axes.params.\"noise.sed\"`"), "{e}");
}

#[test]
fn plan_keys_are_stable_unique_and_shards_partition() {
    // FNV-1a 64 reference values.
    assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
    assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    let dir = tmp("plan");
    let sp = Spec::load(&spec_file(&dir, SMALL)).unwrap();
    let plan = Plan::new(&sp);
    assert_eq!(plan.total, 2 * 4 * 4 * 2);
    let keys: HashSet<String> = (0..plan.total).map(|i| plan.key(&plan.scenario(i).unwrap())).collect();
    assert_eq!(keys.len() as u64, plan.total, "keys collide");
    // The last axis runs fastest; the key depends on values, not on the index or the spec text.
    let s = plan.scenario(1).unwrap();
    assert_eq!((s.defender, s.kind, s.delta_a, s.delta_i), (DefenderMode::Off, Kind::Step, 0.0, -30.0));
    let reordered = SMALL.replace("delta_i = [0.0, -30.0]", "delta_i = [-30.0, 0.0, -10.0]");
    let sp2 = Spec::load(&spec_file(&dir, &reordered)).unwrap();
    let plan2 = Plan::new(&sp2);
    assert_eq!(plan2.key(&plan2.scenario(0).unwrap()), plan.key(&s));
    // Settings are part of the key.
    let sp3 = Spec::load(&spec_file(&dir, &SMALL.replace("stop_time = 3.0", "stop_time = 4.0"))).unwrap();
    let plan3 = Plan::new(&sp3);
    assert_ne!(plan3.key(&plan3.scenario(1).unwrap()), plan.key(&s));
    for n in [1u64, 3, 7, 64, 100] {
        let mut all: Vec<u64> = (0..n)
            .flat_map(|i| plan.shard_indices(Shard { index: i, count: n }).collect::<Vec<_>>())
            .collect();
        let lens: u64 = (0..n).map(|i| plan.shard_len(Shard { index: i, count: n })).sum();
        all.sort();
        assert_eq!(all, (0..plan.total).collect::<Vec<_>>(), "n = {n}");
        assert_eq!(lens, plan.total);
    }
    assert!(Shard::parse("3/3").is_err() && Shard::parse("1/0").is_err() && Shard::parse("x").is_err());
    let o = caev()
        .args(["campaign", "plan", "--shards", "3", "--json"])
        .arg(dir.join("spec.toml"))
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(v["scenarios"], 64);
    assert_eq!(v["per_shard"], serde_json::json!([22, 21, 21]));
}

/// Shards merged are bitwise the unsharded result; a rerun skips what is done, and a torn,
/// half-finished log resumes to the same bytes.
#[test]
fn sharded_merge_and_resume_are_bitwise_the_single_run() {
    let dir = tmp("merge");
    let spec = spec_file(&dir, SMALL);
    let single = dir.join("single");
    run(&spec, &single, None);
    let whole = std::fs::read(single.join("results.csv")).unwrap();
    assert_eq!(whole.iter().filter(|&&b| b == b'\n').count(), 65);
    let sharded = dir.join("sharded");
    for i in 0..3 {
        run(&spec, &sharded, Some(&format!("{i}/3")));
    }
    let o = caev()
        .args(["campaign", "merge", "--shards", "3"])
        .arg(&spec)
        .arg("--out")
        .arg(&sharded)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert_eq!(std::fs::read(sharded.join("results.csv")).unwrap(), whole);
    // A rerun runs nothing.
    assert!(run(&spec, &single, None).contains("(64 already done, 0 run"));
    // Kill mid-write: keep half of the log plus a torn line.
    let log = single.join("results.log");
    let text = std::fs::read_to_string(&log).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    let keep = 1 + 30;
    let torn = format!("{}\n{}", lines[..keep].join("\n"), &lines[keep][..10]);
    std::fs::write(&log, torn).unwrap();
    std::fs::remove_file(single.join("results.csv")).unwrap();
    assert!(run(&spec, &single, None).contains("(30 already done, 34 run"));
    assert_eq!(std::fs::read(single.join("results.csv")).unwrap(), whole);
    // Merging refuses incomplete shard sets.
    std::fs::remove_file(sharded.join("shard-1-of-3.csv")).unwrap();
    let o = caev()
        .args(["campaign", "merge", "--shards", "3"])
        .arg(&spec)
        .arg("--out")
        .arg(&sharded)
        .output()
        .unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("shard-1-of-3.csv: missing"));
}

#[test]
fn attack_shapes_follow_their_closed_forms() {
    let dir = tmp("shape");
    let sp = Spec::load(&spec_file(&dir, &(SMALL.to_string() + "\n"))).unwrap();
    let plan = Plan::new(&sp);
    let mut s = plan.scenario(0).unwrap();
    s.onset = 2.0;
    s.end = 10.0;
    // The campaign's shapes are the core's profiles, of amplitude 1 here.
    let f = |k: Kind, t: f64| {
        let mut x = s.clone();
        x.kind = k;
        runner::profile(&sp, &x, 1.0).value(t)
    };
    for k in Kind::ALL {
        assert_eq!(f(k, 1.99), 0.0);
        assert_eq!(f(k, 10.0), 0.0);
    }
    assert_eq!(f(Kind::Step, 2.0), 1.0);
    assert!((f(Kind::Ramp, 2.25) - 0.25).abs() < 1e-12 && f(Kind::Ramp, 5.0) == 1.0);
    assert!((f(Kind::Sine, 2.25) - 1.0).abs() < 1e-12 && (f(Kind::Sine, 2.75) + 1.0).abs() < 1e-12);
    assert_eq!((f(Kind::Pulse, 2.4), f(Kind::Pulse, 2.6), f(Kind::Pulse, 3.1)), (1.0, 0.0, 1.0));
}

/// The campaign runner agrees with the sweep's runner on step attacks (both criteria), and a
/// parameter axis reaches the FMU.
#[test]
fn campaign_runs_agree_with_the_sweep_and_parameters_reach_the_fmu() {
    let f = Fmu::open(fmu()).unwrap();
    let dir = tmp("agree");
    for (crit, c) in [("margin", Criterion::Margin), ("collision", Criterion::Collision)] {
        let text = format!(
            "[run]\nstop_time = 60.0\ncriterion = \"{crit}\"\n[axes]\ndelta_a = [0.0, 9.0, 14.0]\ndelta_i = [0.0, -35.0]\nonset = [0.0, 20.0]\ndefender = [\"off\", \"oracle\"]\n"
        );
        let sp = Spec::load(&spec_file(&dir, &text)).unwrap();
        let plan = Plan::new(&sp);
        let mut statuses = HashSet::new();
        for i in 0..plan.total {
            let s = plan.scenario(i).unwrap();
            let o = runner::run(&f, &sp, &s).unwrap();
            let set = Settings { stop_time: 60.0, onset: s.onset, criterion: c, ..Settings::default() };
            let p = sweep::run_point(&f, s.defender, s.delta_a, s.delta_i, &set).unwrap();
            assert_eq!(o.status == Status::Safe, p.safe, "{crit} {s:?}");
            assert_eq!((o.t_end, o.min_gap.to_bits()), (p.t_end, p.min_gap.to_bits()), "{crit} {s:?}");
            statuses.insert(o.status);
        }
        assert!(statuses.contains(&Status::Safe) && statuses.len() >= 2, "{crit}: {statuses:?}");
    }
    // A parameter axis reaches the FMU: a stiffer spacing controller changes the attacked gap.
    let sp = Spec::load(&spec_file(&dir, "[run]\nstop_time = 5.0\nstop_on_unsafe = false\n[axes]\ndelta_a = [5.0]\ndefender = [\"off\"]\n[axes.params]\n\"cacc.kp\" = [0.45, 0.9]\n[record]\nmetrics=[\"final:d\"]\n")).unwrap();
    let plan = Plan::new(&sp);
    let o: Vec<_> = (0..2).map(|i| runner::run(&f, &sp, &plan.scenario(i).unwrap()).unwrap()).collect();
    assert!(o[0].metrics[0] < o[1].metrics[0] && o[0].min_gap != o[1].min_gap, "{o:?}");
}

/// Synthetic regions: the trace is exact on a monotone staircase with far fewer runs, and a
/// region breaking row monotonicity is caught by the checks and still traced exactly.
#[test]
fn boundary_trace_is_exact_and_checks_its_claims() {
    let b_true = |r: usize| 40usize.saturating_sub(r * r / 30);
    let region = boundary::trace(50, 41, true, |r, c| Ok(c < b_true(r))).unwrap();
    assert_eq!(region.boundary(), (0..50).map(b_true).collect::<Vec<_>>());
    assert!(!region.rows_fell_back);
    assert!(region.runs() < 50 * 41 / 8, "{} runs", region.runs());
    // Row 30 is wider than the rows above it: row monotonicity does not hold there.
    let odd = |r: usize| if r == 30 { 35 } else { b_true(r) };
    let region = boundary::trace(50, 41, true, |r, c| Ok(c < odd(r))).unwrap();
    assert!(region.rows_fell_back);
    assert_eq!(region.boundary(), (0..50).map(odd).collect::<Vec<_>>());
    // Without the row claim every row is bisected on its own.
    let region = boundary::trace(50, 41, false, |r, c| Ok(c < odd(r))).unwrap();
    assert_eq!(region.boundary(), (0..50).map(odd).collect::<Vec<_>>());
    assert!(region.runs() <= 50 * 6);
}

/// The traced map equals the exhaustive grid through the FMU, on both criteria
/// (`CAEV_MAP_CHECK_GRID`, default 9; the README's 100 × 100 check sets it to 100).
#[test]
fn traced_map_equals_the_exhaustive_grid() {
    let n: usize = std::env::var("CAEV_MAP_CHECK_GRID").ok().and_then(|v| v.parse().ok()).unwrap_or(9);
    // `CAEV_MAP_CHECK_ONLY=collision` (or `margin`) and `CAEV_MAP_CHECK_DEFENDERS=2` narrow a
    // large check to one criterion and the listed defenders (codes or names).
    let only = std::env::var("CAEV_MAP_CHECK_ONLY").unwrap_or_default();
    let defender = |d: &str| {
        let d = d.trim();
        d.parse().ok().and_then(DefenderMode::from_code).or_else(|| DefenderMode::from_name(d))
    };
    let defs: Vec<DefenderMode> = std::env::var("CAEV_MAP_CHECK_DEFENDERS")
        .map(|v| {
            v.split(',').map(|d| defender(d).expect("CAEV_MAP_CHECK_DEFENDERS: codes or names")).collect()
        })
        .unwrap_or_else(|_| vec![DefenderMode::Off, DefenderMode::Oracle]);
    let dir = tmp("map");
    for (k, c) in [Criterion::Margin, Criterion::Collision].into_iter().enumerate() {
        if !only.is_empty() && only != ["margin", "collision"][k] {
            continue;
        }
        let s = Settings { criterion: c, onset: if k == 0 { 120.0 } else { 0.0 }, ..Settings::default() };
        let traced = sweep::sweep_map(fmu(), &dir.join(format!("t{k}")), &defs, n, &s).unwrap();
        let grid = sweep::sweep_map_grid(fmu(), &dir.join(format!("g{k}")), &defs, n, &s).unwrap();
        assert_eq!(traced.len(), grid.len());
        for (t, g) in traced.iter().zip(&grid) {
            assert_eq!((t.defender, t.delta_a, t.delta_i), (g.defender, g.delta_a, g.delta_i));
            assert_eq!(t.safe, g.safe, "{c:?}: {t:?} vs {g:?}");
        }
        let safe = grid.iter().filter(|p| p.safe).count();
        assert!(safe > 0 && safe < grid.len(), "{c:?}: a map that is all one colour checks nothing");
        assert!(traced.iter().filter(|t| t.run).count() < grid.len());
    }
}
