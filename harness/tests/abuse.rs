//! The abuse suite: what a hostile but fair user tries on the command line, one line per
//! attempt with what is expected. Every attempt must end in a clear refusal (exit status 1, a
//! message naming the option, file or line and the limit, the cause once) or a correct result;
//! never an abort (rc 134), a hang, a panic, or a wrong answer reported as success. The
//! FMU-level attempts (through FMPy) are in `tests/python/test_fmu_abuse.py`.

use std::path::Path;
use std::process::Output;

mod common;
use common::{caev, fmu, tmp};

/// Run `caev` with `args` in `dir` (with `TMPDIR` there too, so its temporary folders can be
/// counted).
fn run_in(dir: &Path, args: &[&str]) -> Output {
    caev().args(args).current_dir(dir).env("TMPDIR", dir.join("tmp")).output().expect("running caev")
}

/// The attempt is refused: exit status 1 (not an abort, not success), `needle` in the message,
/// every cause printed once, no panic.
fn refused(what: &str, dir: &Path, args: &[&str], needle: &str) -> String {
    let _ = std::fs::create_dir_all(dir.join("tmp"));
    let o = run_in(dir, args);
    let err = String::from_utf8_lossy(&o.stderr).to_string();
    assert_eq!(o.status.code(), Some(1), "{what}: `caev {}` exited {:?}: {err}", args.join(" "), o.status);
    assert!(err.contains(needle), "{what}: `{needle}` not in: {err}");
    assert!(!err.contains("panicked"), "{what}: {err}");
    let line = err.lines().next().unwrap_or("");
    assert!(line.matches("(os error 2)").count() <= 1, "{what}: the cause twice: {line}");
    err
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Attempts that need no FMU: sizes, steps, times and windows refused before anything is
/// opened or allocated.
#[test]
fn sizes_steps_times_and_windows_are_refused_by_name() {
    let d = tmp("abuse-cli");
    let cur = write(&d, "c.csv", "time,current\n0,1\n10,1\n");
    let train = write(&d, "t.toml", "[ppo]\nn_envs = 3\nn_steps = 6148914691236518906\n");
    let empty =
        write(&d, "e.toml", "[run]\nstop_time = 5.0\n[axes]\nonset = [3.0]\nend = [1.0]\ndelta_a = [16.0]\n");
    let zero = write(&d, "z.toml", "[run]\nstop_time = 5.0\n[axes]\nduration = [0.0]\ndelta_a = [16.0]\n");
    let late = write(&d, "l.toml", "[run]\nstop_time = 5.0\n[axes]\nonset = [30.0]\ndelta_a = [16.0]\n");
    #[rustfmt::skip]
    let attempts: &[(&str, &[&str], &str)] = &[
        // (what, arguments, expected in the message)
        ("a 20000² map (28.8 GB)", &["sweep", "x.fmu", "--stop-time", "1", "--map", "--grid", "20000"], "--grid 20000: must be in 2..=1000"),
        ("a platoon of 10⁹ (48 GB)", &["platoon", "-n", "1000000000", "--write-only"], "--followers 1000000000: at most 10000"),
        ("a platoon step of 1e-300 s", &["platoon", "--step", "1e-300", "--write-only"], "--step = 1e-300: must be finite and >= 1e-6"),
        ("platoon --every 0", &["platoon", "--every", "0", "--write-only"], "--every 0: must be >= 1"),
        ("10⁵ campaign threads", &["campaign", "run", "x.toml", "--threads", "100000"], "--threads 100000: must be in 1..="),
        ("campaign --threads 0", &["campaign", "run", "x.toml", "--threads", "0"], "--threads 0: must be in 1..="),
        ("n_envs·n_steps past 2⁶⁴", &["train", "--config", &train], "n_envs·n_steps = 3·6148914691236518906 is above the limit"),
        ("battery --until NaN", &["battery", "--current", &cur, "--until", "NaN"], "--until NaN: must be finite and > 0"),
        ("battery --until inf", &["battery", "--current", &cur, "--until", "inf"], "--until inf: must be finite and > 0"),
        ("battery --until -5", &["battery", "--current", &cur, "--until=-5"], "--until -5.0: must be finite and > 0"),
        ("battery --every 0", &["battery", "--current", &cur, "--every", "0"], "--every 0: must be >= 1"),
        ("battery --dt 1e-300 (544 MB in 20 s)", &["battery", "--current", &cur, "--dt", "1e-300"], "--dt = 1e-300: must be finite and >= 1e-6"),
        ("battery --until 1e300", &["battery", "--current", &cur, "--until", "1e300"], "steps; at most 1e9"),
        ("battery 2·10⁵ s written every step", &["battery", "--current", &cur, "--until", "2e5", "--dt", "0.01", "--every", "1"], "rows; at most 1e7"),
        ("sweep attack after the run", &["sweep", "x.fmu", "--onset", "30", "--stop-time", "20"], "--onset = 30: must be < --stop-time (20): no attack would be applied"),
        ("sweep attack ending after the run", &["sweep", "x.fmu", "--onset", "1", "--end", "30", "--stop-time", "20"], "--end = 30: must be in (--onset, --stop-time]"),
        ("sweep run shorter than a step", &["sweep", "x.fmu", "--stop-time", "1e-300"], "--stop-time = 1e-300: must be >= the communication step"),
        ("campaign window [3, 1)", &["campaign", "plan", &empty], "`axes.end`: 1 is not after every axes.onset"),
        ("campaign duration 0", &["campaign", "plan", &zero], "`axes.duration`: 0: must be > 0"),
        ("campaign onset after the run", &["campaign", "plan", &late], "`axes.onset`: 30 is not before run.stop_time"),
        ("a missing FMU: the cause once", &["sweep", "/nope.fmu", "--stop-time", "1"], "/nope.fmu: cannot read: No such file or directory (os error 2)"),
        ("a missing spec: the cause once", &["campaign", "plan", "/nope.toml"], "/nope.toml"),
        ("a missing current profile", &["battery", "--current", "/nope.csv"], "/nope.csv: cannot read"),
    ];
    for (what, args, needle) in attempts {
        refused(what, &d, args, needle);
    }
}

/// A small campaign: 2 scenarios of 1 s.
const SPEC: &str = "[run]\nstop_time = 1.0\n[axes]\ndelta_a = [0.0, 5.0]\ndefender = [\"off\"]\n";

fn campaign_run(d: &Path, spec: &str, out: &str, shard: Option<&str>) -> Output {
    let f = fmu().display().to_string();
    let mut args = vec!["campaign", "run", spec, "--out", out, "--fmu", &f, "--threads", "1"];
    if let Some(s) = shard {
        args.extend(["--shard", s]);
    }
    run_in(d, &args)
}

/// Result files are verified on resume and merge, not trusted; the model's identity is kept
/// beside them; parameter values the FMU's type cannot hold are refused.
#[test]
fn campaign_results_are_verified_on_resume_and_merge() {
    let d = tmp("abuse-campaign");
    std::fs::create_dir_all(d.join("tmp")).unwrap();
    let f = fmu().display().to_string();
    let spec = write(&d, "s.toml", SPEC);
    assert!(campaign_run(&d, &spec, "a", None).status.success());
    let log = d.join("a/results.log");
    let good = std::fs::read_to_string(&log).unwrap();
    assert!(d.join("a/results.fmu-id").is_file(), "the model's identity is kept");
    // A resume of the finished run with the same FMU: nothing rerun, the same table.
    let table = std::fs::read(d.join("a/results.csv")).unwrap();
    assert!(campaign_run(&d, &spec, "a", None).status.success());
    assert_eq!(std::fs::read(d.join("a/results.csv")).unwrap(), table);
    let last = good.lines().last().unwrap().to_string();
    let fields: Vec<&str> = last.split(',').collect();
    let (idx, key) = (fields[0], fields[1]);
    #[rustfmt::skip]
    let tampered: &[(&str, String, &str)] = &[
        ("a row truncated after its status", format!("{idx},{key},off"), "fields, the header has"),
        ("a status edited", last.replacen(",safe,1,", ",great,1,", 1).replacen(",unsafe,0,", ",great,0,", 1), "status `great` is not one of"),
        ("safe disagreeing with the status", last.replacen(",safe,1,", ",safe,0,", 1).replacen(",unsafe,0,", ",unsafe,1,", 1), "disagrees with status"),
        ("a number replaced by junk", { let mut g = fields.clone(); let n = g.len(); g[n - 1] = "JUNK"; g.join(",") }, "is not a number"),
        ("an axis value edited", { let mut g = fields.clone(); g[fields.len() - 7] = "99"; g.join(",") }, "the scenario's fields are not"),
    ];
    for (what, row, needle) in tampered {
        assert_ne!(*row, last, "{what}: the tampering changed nothing");
        std::fs::write(&log, good.replace(&last, row)).unwrap();
        let f = d.join("a/results.csv");
        let _ = std::fs::remove_file(&f);
        let o = campaign_run(&d, &spec, "a", None);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{what}: resumed: {err}");
        assert!(err.contains("results.log:3: scenario 1:") && err.contains(needle), "{what}: {err}");
    }
    std::fs::write(&log, &good).unwrap();
    // Another model's results: refused, naming both identities.
    let id = d.join("a/results.fmu-id");
    let mine = std::fs::read_to_string(&id).unwrap();
    std::fs::write(&id, mine.replacen("guid ", "guid other-", 1)).unwrap();
    let o = campaign_run(&d, &spec, "a", None);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("come from another model (guid other-") && err.contains(&f), "{err}");
    std::fs::write(&id, &mine).unwrap();

    // Merge: a shard's row replaced by junk, shards from two models.
    for s in ["0/2", "1/2"] {
        assert!(campaign_run(&d, &spec, "b", Some(s)).status.success());
    }
    let merge = |d: &Path| run_in(d, &["campaign", "merge", &spec, "--out", "b", "--shards", "2"]);
    assert!(merge(&d).status.success());
    let shard = d.join("b/shard-1-of-2.csv");
    let text = std::fs::read_to_string(&shard).unwrap();
    let row = text.lines().nth(1).unwrap();
    let (i, rest) = row.split_once(',').unwrap();
    let k = rest.split(',').next().unwrap();
    std::fs::write(&shard, text.replace(row, &format!("{i},{k},JUNK"))).unwrap();
    let o = merge(&d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("shard-1-of-2.csv:2: scenario 1: "), "{err}");
    std::fs::write(&shard, &text).unwrap();
    let id1 = d.join("b/shard-1-of-2.fmu-id");
    std::fs::write(&id1, std::fs::read_to_string(&id1).unwrap().replacen("fnv1a64 ", "fnv1a64 0", 1))
        .unwrap();
    let o = merge(&d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("shards from two models"), "{err}");

    // An Integer parameter given 3.7 would run with 3 and be labelled 3.7.
    let shells = write(&d, "m.toml", &format!("{SPEC}[axes.params]\n\"battery.shells\" = [3.7]\n"));
    refused(
        "battery.shells = [3.7]",
        &d,
        &["campaign", "run", &shells, "--out", "c", "--fmu", &f],
        "`axes.params.\"battery.shells\"` = 3.7: the variable is Integer, give whole numbers",
    );
}

/// A package whose step would never end, and one whose FMU is unusable (which leaves no
/// temporary folder behind).
#[test]
fn platoon_packages_with_a_tiny_step_or_a_broken_fmu_are_refused() {
    use caev_harness::platoon::system::{Follower, Platoon, FMU_SOURCE};
    let d = tmp("abuse-platoon");
    std::fs::create_dir_all(d.join("tmp")).unwrap();
    let p = Platoon {
        cycle: caev_core::leader::LeaderProfile::Us06,
        followers: vec![Follower::default(); 2],
        stop_time: 60.0,
        step: 1e-300,
        stop_and_go: None,
    };
    let ssp = d.join("tiny.ssp");
    caev_harness::ssp::write_package(&ssp, &p.system().unwrap(), &[(FMU_SOURCE.to_string(), fmu())]).unwrap();
    let s = ssp.display().to_string();
    refused(
        "baseStepSize = 1e-300",
        &d,
        &["platoon", "--run", &s, "--out", "o"],
        "step = 1e-300: must be finite and >= 1e-6",
    );
    let junk = d.join("junk.fmu");
    std::fs::write(&junk, "not a zip").unwrap();
    let broken = d.join("broken.ssp");
    let p = Platoon { step: 0.01, ..p };
    caev_harness::ssp::write_package(&broken, &p.system().unwrap(), &[(FMU_SOURCE.to_string(), &junk)])
        .unwrap();
    let b = broken.display().to_string();
    refused("a component's FMU unusable", &d, &["platoon", "--run", &b, "--out", "o"], "is not a usable FMU");
    let left: Vec<_> = std::fs::read_dir(d.join("tmp")).unwrap().flatten().map(|e| e.file_name()).collect();
    assert!(left.is_empty(), "temporary folders left behind: {left:?}");
}

/// A metric the FMU reports as NaN is recorded as `NaN` in its row (never aborting the
/// campaign, never skipped), `min`/`max` and `final:` alike, and such a row resumes; NaN
/// elsewhere in a row is still refused.
#[test]
fn nan_metrics_are_recorded_in_the_row_and_resume() {
    use caev_harness::campaign::plan::Plan;
    use caev_harness::campaign::results::{row, Log};
    use caev_harness::campaign::runner::{Outcome, Status};
    use caev_harness::campaign::spec::Spec;
    let d = tmp("abuse-nan");
    let p = d.join("s.toml");
    std::fs::write(&p, format!("{SPEC}[record]\nmetrics = [\"min:r_v\", \"max:r_v\", \"final:r_v\"]\n"))
        .unwrap();
    let spec = Spec::load(&p).unwrap();
    let plan = Plan::new(&spec);
    let shard = caev_harness::campaign::plan::Shard { index: 0, count: 1 };
    let outcome = |metrics: Vec<f64>, t_end: f64| Outcome {
        status: Status::Unsafe,
        t_end,
        t_unsafe: 0.5,
        min_margin: -1.0,
        min_gap: 2.0,
        metrics,
    };
    let s0 = plan.scenario(0).unwrap();
    let r = row(&plan.key(&s0), &s0, &outcome(vec![f64::NAN, 1.0, f64::NAN], 1.0)).unwrap();
    assert!(r.ends_with(",unsafe,0,1.0,0.5,-1.0,2.0,NaN,1.0,NaN"), "{r}");
    assert!(row(&plan.key(&s0), &s0, &outcome(vec![1.0; 3], f64::NAN)).is_err(), "NaN outside the metrics");
    {
        let log = Log::open(&d.join("o"), &plan, shard).unwrap();
        log.append(0, r.clone()).unwrap();
    }
    let log = Log::open(&d.join("o"), &plan, shard).unwrap();
    assert!(log.is_done(0), "the row with NaN metrics resumes");
}
