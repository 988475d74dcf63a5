//! Several followers attacked at once (coordinated: the same onset; staggered: later onsets fed
//! by the master), on any attack input, and the congestion scenario (a stop-and-go leader).

use super::common::{fmu, tmp};
use super::open;
use caev_core::inputs::{DELTA_A, DELTA_W};
use caev_harness::platoon::study::{self, PlatoonRun};
use caev_harness::platoon::system::{Follower, Platoon, StopAndGo};
use caev_harness::platoon::theory::Gains;
use caev_harness::ssp::master::{Options, Source};
use caev_harness::ssp::Value;

/// N followers behind a constant-speed leader at 20 m/s (a platoon at cruise).
fn cruise(n: usize, stop: f64) -> Platoon {
    let mut followers = vec![Follower::default(); n];
    followers[0].params.push(("leader.initial_speed".into(), Value::Real(20.0)));
    Platoon {
        cycle: caev_core::leader::LeaderProfile::Constant,
        followers,
        stop_time: stop,
        step: 0.01,
        stop_and_go: None,
    }
}

fn run(p: &Platoon, name: &str) -> PlatoonRun {
    let loaded = open(&p.system().unwrap(), name).unwrap();
    let opts = Options { start: 0.0, stop: p.stop_time, step: p.step, parallel: true };
    let r = study::run_driven(&loaded, &opts, &p.sources(), None, 1).unwrap();
    assert!(r.outcome.error.is_none(), "{name}: {:?}", r.outcome.error);
    r
}

/// Samples of follower `i` (0-based) before time `t`.
fn before(r: &PlatoonRun, i: usize, t: f64) -> &[f64] {
    &r.e[i][..r.t.iter().position(|&x| x >= t).unwrap()]
}

/// A source holding a value from the start is the binding of that value: the same run bitwise.
#[test]
fn a_source_from_the_start_is_the_binding() {
    let mut bound = cruise(3, 10.0);
    bound.followers[1].delta_a = 2.0;
    let a = run(&bound, "bound");
    let free = cruise(3, 10.0);
    let loaded = open(&free.system().unwrap(), "fed").unwrap();
    let opts = Options { start: 0.0, stop: 10.0, step: 0.01, parallel: false };
    let fed = [Source { component: 1, input: DELTA_A.into(), value: Box::new(|_| 2.0) }];
    let b = study::run_driven(&loaded, &opts, &fed, None, 1).unwrap();
    assert_eq!(a.e, b.e);
    assert_eq!(a.d, b.d);
    // A driven input must be an unconnected Real input.
    let twice = [Source { component: 1, input: "leader.w_c".into(), value: Box::new(|_| 0.0) }];
    let e = study::run_driven(&loaded, &opts, &twice, None, 1).err().unwrap().to_string();
    assert!(e.contains("`leader.w_c` of `follower2` is driven twice"), "{e}");
    let output = [Source { component: 0, input: "d".into(), value: Box::new(|_| 0.0) }];
    let e = study::run_driven(&loaded, &opts, &output, None, 1).err().unwrap().to_string();
    assert!(e.contains("must be a Real input"), "{e}");
}

/// A coordinated Δw on followers 2 and 4 (same onset) at cruise: each attacked follower settles
/// at e_ss = −k_d·Δw/k_p (SPEC §17.2), the unattacked ones behind them back at e = 0 (their
/// predecessor again drives at the leader's speed); before the onset the run is the nominal one.
#[test]
fn a_coordinated_speed_attack_shifts_each_attacked_gap_by_the_closed_form() {
    let (dw, onset) = (1.0, 5.0);
    let mut p = cruise(5, 80.0);
    for i in [1, 3] {
        p.followers[i].channels.push((DELTA_W, dw));
        p.followers[i].onset = onset;
    }
    let r = run(&p, "coord");
    let nominal = run(&cruise(5, 80.0), "coord-nominal");
    for i in 0..5 {
        assert_eq!(before(&r, i, onset), before(&nominal, i, onset), "follower {}", i + 1);
    }
    let g = Gains::default();
    let e_ss = -g.kd * dw / g.kp;
    for (i, attacked) in [(0, false), (1, true), (2, false), (3, true), (4, false)] {
        let last = *r.e[i].last().unwrap();
        let want = if attacked { e_ss } else { 0.0 };
        assert!((last - want).abs() < 0.01 * e_ss.abs(), "follower {}: e = {last}, want {want}", i + 1);
    }
}

/// Staggered onsets: until the second onset the run is bitwise the one with the first attack
/// alone; after it, the second follower's gap moves.
#[test]
fn a_staggered_attack_is_the_first_one_alone_until_the_second_onset() {
    let mut p = cruise(4, 30.0);
    p.followers[0].delta_a = 1.0;
    p.followers[0].onset = 5.0;
    let mut first = p.clone();
    p.followers[2].channels.push(("attack.delta_kp", 0.5));
    p.followers[2].channels.push((DELTA_W, -1.0));
    p.followers[2].onset = 15.0;
    let (r, a) = (run(&p, "stagger"), run(&first, "stagger-first"));
    for i in 0..4 {
        assert_eq!(before(&r, i, 15.0), before(&a, i, 15.0), "follower {}", i + 1);
    }
    let moved = r.e[2].iter().zip(&a.e[2]).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    assert!(moved > 0.5, "follower 3's second attack moved e by {moved} m only");
    first.followers[0].onset = 0.0;
    assert!(first.sources().is_empty(), "an onset of 0 is a binding of the package");
}

/// Congestion: the stop-and-go leader stops every period, the whole platoon comes near
/// standstill, nobody collides and, unattacked, ‖e_i‖₂ does not grow down the string.
#[test]
fn congestion_brings_the_platoon_to_near_standstill_string_stably() {
    let sg = StopAndGo { top_speed: 3.0, period: 30.0 };
    assert_eq!(sg.speed(0.0), 0.0);
    assert!((sg.speed(15.0) - 3.0).abs() < 1e-12 && sg.speed(30.0).abs() < 1e-12);
    // a = dw/dt (central difference).
    let h = 1e-5;
    assert!((sg.acceleration(7.0) - (sg.speed(7.0 + h) - sg.speed(7.0 - h)) / (2.0 * h)).abs() < 1e-8);
    let dir = tmp("congestion");
    let mut p = Platoon { stop_and_go: Some(sg), cycle: Default::default(), ..cruise(6, 90.0) };
    p.followers[0].params.clear();
    let loaded = open(&p.system().unwrap(), "congestion").unwrap();
    let opts = Options { start: 0.0, stop: 90.0, step: 0.01, parallel: true };
    let r = study::run_driven(&loaded, &opts, &p.sources(), Some(&dir), 10).unwrap();
    assert!(r.outcome.error.is_none());
    let csv = std::fs::read_to_string(dir.join("follower6.csv")).unwrap();
    let w: Vec<f64> = csv.lines().skip(1).map(|l| l.split(',').nth(2).unwrap().parse().unwrap()).collect();
    let (lo, hi) = w[1..].iter().fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    assert!(hi < 3.2 && lo < 0.05, "follower 6's speed in [{lo}, {hi}] m/s");
    assert!(r.stats.iter().all(|s| !s.collision && s.min_margin > -0.01), "{:?}", r.stats);
    assert!(r.l2_ratios()[1..].iter().all(|&x| x <= 1.0), "{:?}", r.l2_ratios());
    // The leader is not in the package: writing one alone is refused by the command.
    assert_eq!(p.sources().len(), 2);
    let _ = fmu();
}

/// `--attack I=CH:V[,CH:V…][@T]` and `--stop-and-go V,P`, and their refusals.
#[test]
fn the_attack_options_name_any_channel_and_an_onset() {
    use caev_harness::platoon::cli;
    use clap::Parser;
    #[derive(Parser)]
    struct A {
        #[command(flatten)]
        p: cli::PlatoonArgs,
    }
    let f = caev_harness::importer::Fmu::open(fmu()).unwrap();
    let args = |extra: &[&str]| A::parse_from(std::iter::once("x").chain(extra.iter().copied())).p;
    let p = cli::platoon_from(
        &args(&[
            "-n",
            "4",
            "--attack",
            "2=delta_w:1.5,attack.delta_kp:0.5@30",
            "--attack",
            "4=2,0@30",
            "--stop-and-go",
            "3,30",
        ]),
        &f,
    )
    .unwrap();
    assert_eq!(p.followers[1].channels, vec![(DELTA_W, 1.5), ("attack.delta_kp", 0.5)]);
    assert_eq!((p.followers[1].onset, p.followers[3].onset, p.followers[3].delta_a), (30.0, 30.0, 2.0));
    assert_eq!(p.stop_and_go, Some(StopAndGo { top_speed: 3.0, period: 30.0 }));
    assert_eq!(p.sources().len(), 2 + 3);
    for (bad, says) in [
        ("2=delta_x:1", "`delta_x` is not an attack input (allowed: delta_a, delta_i, delta_w"),
        ("2=delta_w:1@-3", "the onset -3 s must be ≥ 0"),
        ("2=delta_v:5", "attack.delta_v = 5 outside its range"),
    ] {
        let e = match cli::platoon_from(&args(&["-n", "3", "--attack", bad]), &f) {
            Ok(p) => p.system().err().map(|e| e.to_string()).unwrap_or_default(),
            Err(e) => e.to_string(),
        };
        assert!(e.contains(says), "{bad}: {e}");
    }
    let e = cli::platoon_from(&args(&["--attack", "1=1,0", "--attack", "1=delta_w:1"]), &f).unwrap_err();
    assert!(e.to_string().contains("follower 1 is attacked twice"), "{e}");
    let e = cli::platoon_from(&args(&["--stop-and-go", "3"]), &f).unwrap_err();
    assert!(e.to_string().contains("--stop-and-go `3`: expected V,P"), "{e}");
}
