//! The two ABIs over one glue: every golden case, every defender mode, every attack input, the
//! external leader and defender, tunable changes, variable step sizes and FMU-state replays give
//! the same outputs bit for bit through FMI 2.0 and FMI 3.0; and what both versions promise (a
//! restored state replays bit for bit, reset gives a fresh instance, instances share nothing)
//! holds for each.

mod common;

use common::fmi3::Fmu3;
use common::*;
use std::path::{Path, PathBuf};

/// One run: parameters, inputs as a function of time, step size, steps; outputs at every
/// `every`-th communication point.
struct Run<'a> {
    params: Vec<(String, f64)>,
    inputs: &'a dyn Fn(f64) -> Vec<(&'static str, f64)>,
    h: f64,
    steps: usize,
    every: usize,
}

fn run<H: Host>(r: &Run) -> Vec<Vec<f64>> {
    let f = H::new("run");
    for (n, v) in &r.params {
        assert_eq!(f.set(n, *v), OK, "{} {n} = {v}: {:?}", H::NAME, f.messages());
    }
    f.init_with(&(r.inputs)(0.0));
    let mut rows = vec![f.outputs()];
    for k in 0..r.steps {
        let t = k as f64 * r.h;
        for (n, v) in (r.inputs)(t) {
            assert_eq!(f.set(n, v), OK);
        }
        assert_eq!(f.step(t, r.h), OK, "{} at t = {t}: {:?}", H::NAME, f.messages());
        if (k + 1) % r.every == 0 {
            rows.push(f.outputs());
        }
    }
    rows
}

fn same_in_both(r: &Run, what: &str) {
    let a = run::<Fmu>(r);
    let b = run::<Fmu3>(r);
    assert_eq!(a.len(), b.len());
    for (k, (x, y)) in a.iter().zip(&b).enumerate() {
        assert_bits_eq(x, y, &format!("{what}, row {k}: FMI 2.0 vs FMI 3.0"));
    }
}

/// A golden case's start values and inputs (linear between the rows of `_in.csv`; at a
/// repeated time the later row applies), as `caev verify` and the FMI cross-check read them.
struct Golden {
    params: Vec<(String, f64)>,
    times: Vec<f64>,
    rows: Vec<[f64; 2]>,
    h: f64,
    stop: f64,
}

fn golden(dir: &Path) -> Golden {
    let read = |f: &str| std::fs::read_to_string(dir.join(f)).unwrap_or_default();
    let opt: Vec<(String, f64)> = read("SecureCaev_ref.opt")
        .lines()
        .filter_map(|l| l.split_once(','))
        .map(|(k, v)| (k.trim().to_string(), v.trim().parse().unwrap()))
        .collect();
    let get = |k: &str| opt.iter().find(|(n, _)| n == k).unwrap().1;
    let params = match serde_json::from_str::<serde_json::Value>(&read("start_values.json")) {
        Ok(serde_json::Value::Object(m)) => m.into_iter().map(|(k, v)| (k, v.as_f64().unwrap())).collect(),
        _ => Vec::new(),
    };
    let text = read("SecureCaev_in.csv");
    let mut lines = text.lines();
    let header: Vec<String> =
        lines.next().unwrap().split(',').map(|s| s.trim_matches('"').to_string()).collect();
    assert_eq!(header, ["time", "attack.delta_a", "attack.delta_i"], "{}", dir.display());
    let (mut times, mut rows) = (Vec::new(), Vec::new());
    for l in lines {
        let x: Vec<f64> = l.split(',').map(|s| s.trim().parse().unwrap()).collect();
        times.push(x[0]);
        rows.push([x[1], x[2]]);
    }
    Golden { params, times, rows, h: get("StepSize"), stop: get("StopTime") }
}

impl Golden {
    fn at(&self, t: f64) -> [f64; 2] {
        let k = self.times.iter().rposition(|&s| s <= t).unwrap_or(0);
        if k + 1 >= self.times.len() {
            return self.rows[k];
        }
        let (t0, t1) = (self.times[k], self.times[k + 1]);
        let w = (t - t0) / (t1 - t0);
        [0, 1].map(|j| self.rows[k][j] + w * (self.rows[k + 1][j] - self.rows[k][j]))
    }
}

fn golden_dirs() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/golden");
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(&root)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.join("SecureCaev_ref.csv").is_file())
        .collect();
    dirs.sort();
    dirs
}

/// Every golden case, whole, through both ABIs: the same outputs bit for bit (every second).
#[test]
fn every_golden_case_gives_the_same_bits_through_fmi2_and_fmi3() {
    let dirs = golden_dirs();
    assert!(dirs.len() >= 8, "{dirs:?}");
    for dir in dirs {
        let g = golden(&dir);
        let inputs = |t: f64| {
            let [a, i] = g.at(t);
            vec![("attack.delta_a", a), ("attack.delta_i", i)]
        };
        let steps = (g.stop / g.h).round() as usize;
        let r = Run { params: g.params.clone(), inputs: &inputs, h: g.h, steps, every: (1.0 / g.h) as usize };
        same_in_both(&r, &dir.file_name().unwrap().to_string_lossy());
    }
}

/// Every defender mode (the external one fed through `defender.u_rl`), the external leader,
/// a tunable change in the run, and variable step sizes.
#[test]
fn modes_inputs_tuning_and_step_sizes_give_the_same_bits() {
    for mode in 0..6 {
        let inputs = |t: f64| {
            vec![
                ("attack.delta_a", if t >= 5.0 { 8.0 } else { 0.0 }),
                ("attack.delta_i", -2.0),
                ("defender.u_rl", (0.3 * t).sin() * 3.0),
            ]
        };
        let r = Run {
            params: vec![("defender.mode".into(), mode as f64)],
            inputs: &inputs,
            h: 0.05,
            steps: 600,
            every: 20,
        };
        same_in_both(&r, &format!("defender.mode = {mode}"));
    }
    let leader = |t: f64| vec![("leader.w_c", 10.0 + (0.2 * t).sin()), ("leader.a_c", 0.2 * (0.2 * t).cos())];
    let r = Run {
        params: vec![
            ("leader.profile".into(), 4.0),
            ("vehicle.brake_hold".into(), 0.0),
            ("battery.shells".into(), 8.0),
        ],
        inputs: &leader,
        h: 0.1,
        steps: 300,
        every: 10,
    };
    same_in_both(&r, "external leader, linear brakes, 8 shells");

    fn tuned<H: Host>() -> Vec<f64> {
        let f = start::<H>("tuned", &[("defender.mode", 2.0)], &[("attack.delta_a", 10.0)]);
        let mut t = 0.0;
        for (k, h) in [0.01, 0.02, 0.005, 0.1, 0.013].iter().cycle().take(200).enumerate() {
            if k == 100 {
                assert_eq!(f.set("defender.a_min", -4.0), OK);
                assert_eq!(f.set("defender.mode", 1.0), OK);
            }
            assert_eq!(f.step(t, *h), OK, "{:?}", f.messages());
            t += h;
        }
        f.outputs()
    }
    assert_bits_eq(&tuned::<Fmu>(), &tuned::<Fmu3>(), "tunable change and variable steps");
}

/// Every attack input of the core's table (the communicated speed, the voltage sensor, the
/// controller's gains and headway, jamming, delay), each switched on at its own time inside its
/// range, gives the same bits through both ABIs.
#[test]
fn every_attack_input_gives_the_same_bits() {
    let inputs = |t: f64| {
        vec![
            ("attack.delta_a", if t >= 1.0 { 2.0 } else { 0.0 }),
            ("attack.delta_i", -1.0),
            ("attack.delta_w", if t >= 2.0 { 1.5 } else { 0.0 }),
            ("attack.delta_v", 0.05 * (0.5 * t).sin()),
            ("attack.delta_kp", if t >= 5.0 { 0.5 } else { 0.0 }),
            ("attack.delta_kd", if t >= 8.0 { -0.3 } else { 0.0 }),
            ("attack.delta_h", if t >= 11.0 { 0.2 } else { 0.0 }),
            ("attack.loss", if (14.0..18.0).contains(&t) { 0.5 } else { 0.0 }),
            ("attack.delay", if t >= 20.0 { 0.5 } else { 0.0 }),
        ]
    };
    let named: Vec<&str> = inputs(0.0).iter().map(|(n, _)| *n).collect();
    for d in caev_core::inputs::inputs().iter().filter(|d| d.name.starts_with("attack.")) {
        assert!(named.contains(&d.name), "the run does not set the attack input `{}`", d.name);
    }
    let r = Run { params: Vec::new(), inputs: &inputs, h: 0.01, steps: 3000, every: 10 };
    same_in_both(&r, "every attack input");
}

/// Restore then step again is bit-identical, in memory and through the serialized form into a
/// fresh instance; re-serializing gives the same bytes; reset gives a fresh instance.
fn replays_and_resets<H: Host>() {
    let f =
        start::<H>("state", &[("defender.mode", 1.0)], &[("attack.delta_a", 10.0), ("attack.delta_i", -2.0)]);
    let h = 0.01;
    for n in 0..500 {
        assert_eq!(f.step(n as f64 * h, h), OK);
    }
    let s = f.get_state();
    let blob = f.serialize(s);
    let mut first = Vec::new();
    for n in 500..1000 {
        assert_eq!(f.step(n as f64 * h, h), OK);
        first.push(f.outputs());
    }
    assert_eq!(f.set_state(s), OK, "{:?}", f.messages());
    for (k, n) in (500..1000).enumerate() {
        assert_eq!(f.step(n as f64 * h, h), OK);
        assert_bits_eq(&f.outputs(), &first[k], &format!("{}: after SetFMUState", H::NAME));
    }
    let g = H::new("other");
    assert_eq!(g.set("cacc.kp", 0.3), OK);
    let (st, s2) = g.deserialize(&blob);
    assert_eq!(st, OK, "{:?}", g.messages());
    assert_eq!(g.set_state(s2), OK, "{:?}", g.messages());
    assert_eq!(g.get_real("cacc.kp"), (OK, 0.7), "the state carries the parameters");
    for (k, n) in (500..1000).enumerate() {
        assert_eq!(g.step(n as f64 * h, h), OK);
        assert_bits_eq(&g.outputs(), &first[k], &format!("{}: after DeserializeFMUState", H::NAME));
    }
    assert_eq!(g.serialize(s2), blob);
    f.free_state(s);
    g.free_state(s2);
    // Reset: back to a fresh instance.
    let fresh = start::<H>("fresh", &[], &[]);
    let want = fresh.outputs();
    assert_eq!(f.reset(), OK);
    f.init(0.0);
    assert_eq!(f.get_real("attack.delta_a"), (OK, 0.0));
    assert_bits_eq(&f.outputs(), &want, &format!("{}: after reset", H::NAME));
}

#[test]
fn restored_states_replay_and_reset_starts_afresh_in_both_versions() {
    replays_and_resets::<Fmu>();
    replays_and_resets::<Fmu3>();
}

/// Tampered blobs are refused with the reason in both versions.
fn rejects_tampered<H: Host>() {
    let f = start::<H>("blob", &[], &[]);
    let s = f.get_state();
    let blob = f.serialize(s);
    f.free_state(s);
    let mut cases: Vec<(Vec<u8>, &str)> =
        vec![(Vec::new(), "shorter than"), (blob[..blob.len() - 1].to_vec(), "length field")];
    let mut b = blob.clone();
    b[0] = b'X';
    cases.push((b, "format tag"));
    let mut b = blob.clone();
    b[8] = 9;
    cases.push((b, "version 9"));
    let mut b = blob.clone();
    let last = b.len() - 1;
    b[last] ^= 1;
    cases.push((b, "checksum"));
    for (bytes, why) in cases {
        let g = H::new("dst");
        let (st, p) = g.deserialize(&bytes);
        assert_eq!(st, ERROR, "{}: {why}", H::NAME);
        assert!(p.is_null());
        let m = g.last_message();
        assert!(m.contains("rejected serialized FMU state") && m.contains(why), "{}: {why}: {m}", H::NAME);
    }
}

#[test]
fn tampered_state_blobs_are_refused_in_both_versions() {
    rejects_tampered::<Fmu>();
    rejects_tampered::<Fmu3>();
}

#[test]
fn fmi3_instances_share_nothing_and_step_from_different_threads() {
    fn one(delta_a: f64, mode: f64) -> Vec<f64> {
        let f = start::<Fmu3>("thread", &[("defender.mode", mode)], &[("attack.delta_a", delta_a)]);
        for n in 0..1000 {
            assert_eq!(f.step(n as f64 * 0.01, 0.01), OK);
        }
        f.outputs()
    }
    let cases = [(0.0, 0.0), (10.0, 0.0), (5.0, 1.0), (10.0, 2.0)];
    let serial: Vec<Vec<f64>> = cases.iter().map(|(a, m)| one(*a, *m)).collect();
    let threads: Vec<_> = cases.iter().map(|&(a, m)| std::thread::spawn(move || one(a, m))).collect();
    for (t, want) in threads.into_iter().zip(&serial) {
        assert_bits_eq(&t.join().unwrap(), want, "threaded FMI 3.0 run");
    }
    assert_ne!(serial[0], serial[1]);
}
