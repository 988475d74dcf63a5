//! PPO inference allocates nothing (a counting global allocator around 10⁵ actions).

use caev_core::policy::Ppo;
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCS: AtomicUsize = AtomicUsize::new(0);

unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.alloc(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, n: usize) -> *mut u8 {
        ALLOCS.fetch_add(1, Ordering::SeqCst);
        unsafe { System.realloc(p, l, n) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

#[test]
fn ppo_inference_allocates_nothing() {
    let ppo = Ppo::embedded();
    let before = ALLOCS.load(Ordering::SeqCst);
    let mut acc = 0.0;
    for k in 0..100_000 {
        let x = k as f64 * 1e-4;
        acc += ppo.action(x.sin() * 2.0, x.cos() * 5.0);
    }
    assert!(acc.is_finite());
    assert_eq!(ALLOCS.load(Ordering::SeqCst) - before, 0);
}
