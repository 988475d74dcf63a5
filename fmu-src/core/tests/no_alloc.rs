//! The step loop, the PPO inference and the standalone cell run allocate nothing: a counting
//! global allocator around 10⁴ model steps (every built-in defender, PPO included), 10⁵ policy
//! evaluations and `CellRun` runs (steps split at breakpoints, the cut-off bisection).

use caev_core::battery::{Cell, CellParams, CellRun, CellRunEnd, CurrentProfile};
use caev_core::scenario::Scenario;
use caev_core::{DefenderMode, Inputs, Model};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell as StdCell;

/// Counts the allocations of the threads under test only (the test harness's own threads may
/// allocate at any time), each test its own.
struct Counting;
thread_local! {
    static COUNTED: StdCell<bool> = const { StdCell::new(false) };
    static COUNT: StdCell<usize> = const { StdCell::new(0) };
}

fn count() {
    if COUNTED.with(StdCell::get) {
        COUNT.with(|c| c.set(c.get() + 1));
    }
}

/// Allocations of this thread so far (counted since `COUNTED` was set).
fn allocs() -> usize {
    COUNT.with(StdCell::get)
}

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        count();
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        count();
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn step_loop_and_policy_allocate_nothing() {
    COUNTED.with(|c| c.set(true));
    for mode in [
        DefenderMode::Off,
        DefenderMode::Baseline,
        DefenderMode::Oracle,
        DefenderMode::Ppo,
        DefenderMode::PpoPaper,
    ] {
        let mut m = Model::new(Scenario::case1(mode).params()).unwrap();
        m.step(0.01, Inputs::attack(10.0, -2.0)).unwrap();
        let before = allocs();
        let mut acc = 0.0;
        for k in 0..10_000 {
            m.step(0.01, Inputs::attack(10.0, -2.0 + (k % 3) as f64)).unwrap();
            acc += m.outputs().unwrap().d;
            let s = m.snapshot();
            m.restore(&s);
        }
        assert!(acc.is_finite());
        assert_eq!(allocs() - before, 0, "allocations in the step loop ({mode:?})");
    }
    // The policy alone.
    let ppo = caev_core::policy::Ppo::embedded();
    let before = allocs();
    let mut acc = 0.0;
    for k in 0..100_000 {
        let x = k as f64 * 1e-4;
        let o = caev_core::Observation {
            e: x.sin() * 2.0,
            r_v: x.cos() * 5.0,
            r_v_prev: x.cos() * 4.0,
            u_prev: x.sin(),
            residual_decay: 0.85,
            residual_gain: 0.6,
            ..Default::default()
        };
        acc += ppo.action(&o);
    }
    assert!(acc.is_finite());
    assert_eq!(allocs() - before, 0, "allocations in PPO inference");
}

#[test]
fn cell_run_allocates_nothing() {
    COUNTED.with(|c| c.set(true));
    // Breakpoints (a step split at each, a jump at t = 10 s), then a discharge to the cut-off
    // (the bisection on the step length), and a charge to v_max.
    let prof =
        CurrentProfile::parse("time,current\n0,1\n10,4\n10,-2\n35.5,3\n80,0\n120,6\n", "p.csv").unwrap();
    let charge = CurrentProfile::constant(-4.0);
    for shells in [3, 20, 64] {
        let cell = Cell::new(CellParams { shells, ..Default::default() }).unwrap();
        for (prof, cutoff) in [(&prof, false), (&prof, true), (&charge, true)] {
            let mut run = CellRun::new(cell);
            let before = allocs();
            let mut samples = 0usize;
            let end = run.run(prof, 4000.0, 1.0, 7, cutoff, |s| samples += s.voltage.is_finite() as usize);
            assert_eq!(allocs() - before, 0, "allocations in CellRun::run (M = {shells}, cut-off {cutoff})");
            assert!(samples > 10, "{samples} samples");
            if cutoff {
                assert!(matches!(end, Ok(CellRunEnd::CutOff { .. })), "{end:?}");
            }
        }
    }
}
