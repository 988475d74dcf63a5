//! The step loop and the PPO inference allocate nothing: a counting global allocator around
//! 10⁴ model steps (every built-in defender, PPO included) and 10⁵ policy evaluations.

use caev_core::scenario::Scenario;
use caev_core::{DefenderMode, Inputs, Model};
use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts the allocations of the thread under test only (the test harness's own threads may
/// allocate at any time).
struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);
thread_local! {
    static COUNTED: Cell<bool> = const { Cell::new(false) };
}

fn count() {
    if COUNTED.with(Cell::get) {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
    }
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
        let before = ALLOCS.load(Ordering::SeqCst);
        let mut acc = 0.0;
        for k in 0..10_000 {
            m.step(0.01, Inputs::attack(10.0, -2.0 + (k % 3) as f64)).unwrap();
            acc += m.outputs().unwrap().d;
            let s = m.snapshot();
            m.restore(&s);
        }
        assert!(acc.is_finite());
        assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0, "allocations in the step loop ({mode:?})");
    }
    // The policy alone.
    let ppo = caev_core::policy::Ppo::embedded();
    let before = ALLOCS.load(Ordering::SeqCst);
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
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0, "allocations in PPO inference");
}
