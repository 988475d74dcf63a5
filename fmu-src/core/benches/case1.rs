//! One full 600-s US06 Case-1 run with the baseline defender, M = 20, 0.01-s internal step.
//! Target: ≤ 50 ms on one core (≤ 0.8 µs per internal step).

use caev_core::scenario::{run, Scenario};
use caev_core::{DefenderMode, Inputs, Model};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

fn case1(c: &mut Criterion) {
    let sc = Scenario::case1(DefenderMode::Baseline);
    assert_eq!(sc.battery.shells, 20);
    assert_eq!(sc.solver.internal_step, 0.01);
    let mut g = c.benchmark_group("case1");
    g.sample_size(30);
    g.bench_function("run_600s_baseline_m20", |b| {
        b.iter(|| {
            black_box(
                run(&sc, None, |o| {
                    black_box(o);
                })
                .unwrap()
                .metrics,
            )
        })
    });
    g.bench_function("model_step_0.01s", |b| {
        let mut m = Model::new(sc.params()).unwrap();
        let inp = Inputs::attack(10.0, -2.0);
        let mut k = 0u32;
        b.iter(|| {
            k += 1;
            if k.is_multiple_of(50_000) {
                m.initialize();
            }
            m.step(0.01, inp).unwrap();
            black_box(m.outputs().unwrap().d)
        })
    });
    g.finish();
}

criterion_group!(benches, case1);
criterion_main!(benches);
