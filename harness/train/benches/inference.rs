//! PPO inference per agent step (target ≤ 2 µs): the embedded 2 → 64 → 64 → 1 policy through
//! the `Defender` trait as the model calls it, and the run-time-loaded policy.

use caev_core::policy::{Policy, Ppo};
use caev_core::{Defender, Observation};
use criterion::{criterion_group, criterion_main, Criterion};
use std::hint::black_box;

/// The k-th benchmark observation (varies, so nothing is hoisted out of the loop).
fn observation(k: u32) -> Observation {
    let x = (k % 1000) as f64 * 1e-3;
    Observation {
        e: x - 0.5,
        r_v: 2.0 * x,
        r_v_prev: 1.5 * x,
        residual_decay: 0.85,
        residual_gain: 0.6,
        ..Default::default()
    }
}

fn inference(c: &mut Criterion) {
    let mut g = c.benchmark_group("ppo_inference");
    let ppo = Ppo::embedded();
    let mut k = 0u32;
    g.bench_function("embedded_act", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let o = observation(k);
            black_box(ppo.act(black_box(&o)))
        })
    });
    let text = std::fs::read_to_string(ppo.source()).expect("embedded policy's source file");
    let p = Policy::from_json(&text).expect("valid policy");
    g.bench_function("loaded_action", |b| {
        b.iter(|| {
            k = k.wrapping_add(1);
            let o = observation(k);
            black_box(p.action(black_box(&o)))
        })
    });
    g.bench_function("tanh_64", |b| {
        let mut v = [0.0f64; 64];
        for (i, x) in v.iter_mut().enumerate() {
            *x = i as f64 * 0.05 - 1.6;
        }
        b.iter(|| {
            let mut w = black_box(v);
            w.iter_mut().for_each(|x| *x = caev_core::policy::tanh(*x));
            black_box(w)
        })
    });
    g.finish();
}

criterion_group!(benches, inference);
criterion_main!(benches);
