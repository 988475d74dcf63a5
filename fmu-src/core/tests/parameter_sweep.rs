//! Every parameter of `caev_core::parameters` swept over its declared range (log-uniform where
//! it spans decades, both near its default and over the whole f64 extent, and at its ends),
//! a few at a time, with every input of `caev_core::inputs` at zero, moderate or anywhere in its
//! declared range (up to 1e308 where it is unbounded) (SPEC §9). Each case must build or be
//! refused with an error naming a parameter; a built model takes ten calls of 0.1 s (or of 1000
//! of its finest steps, where that is shorter), and every call returns with finite outputs or a
//! clear error (naming the time, a parameter or an input), within the
//! documented bound on the work of a call. A fixed seed and a few hundred cases keep it to
//! seconds.

use caev_core::error::Range;
use caev_core::inputs::inputs;
use caev_core::parameters::{parameters, Kind, Parameter};
use caev_core::{Inputs, Model, ModelError, Params, SIGNALS};
use proptest::prelude::*;
use proptest::test_runner::RngSeed;

/// A value of `p` from a unit sample `u` in the style `style`: 0 near the default (within
/// three decades), 1 anywhere in the range's f64 extent, 2 at an end of the range.
fn sample(p: &Parameter, default: f64, style: u8, u: f64) -> f64 {
    let r = p.range;
    if p.kind != Kind::Real {
        return (r.min + (u * (r.max - r.min + 1.0)).floor()).min(r.max);
    }
    let log = |lo: f64, hi: f64| (lo.ln() + u * (hi.ln() - lo.ln())).exp();
    // Magnitudes: near the default's, or anywhere in 1e-300 … 1e300.
    let magnitude = |around: f64| match style {
        0 if around > 0.0 => log(around * 1e-3, around * 1e3),
        0 => log(1e-6, 1e3),
        _ => log(1e-300, 1e300),
    };
    match (r.min.is_finite(), r.max.is_finite()) {
        (true, true) if style == 2 => {
            if u < 0.5 {
                r.min
            } else {
                r.max
            }
        }
        (true, true) if r.min > 0.0 && r.max / r.min > 100.0 => log(r.min, r.max),
        (true, true) => r.min + u * (r.max - r.min),
        (true, false) if style == 2 => r.min,
        (true, false) => r.min.max(0.0) + magnitude(default - r.min.max(0.0)),
        (false, true) if style == 2 => r.max,
        (false, true) => r.max - magnitude(r.max - default),
        (false, false) => {
            let sign = if u < 0.5 { -1.0 } else { 1.0 };
            sign * magnitude(default.abs())
        }
    }
}

/// An input in `range`: zero (or the nearest allowed value), moderate, or anywhere in the range
/// (magnitudes up to 1e308 where it is unbounded).
fn input(range: Range, style: u8, u: f64) -> f64 {
    let sign = if u < 0.5 { -1.0 } else { 1.0 };
    let x = match style {
        0 => 0.0,
        1 => sign * 50.0 * (2.0 * u - 1.0).abs(),
        _ => sign * (u * 308.0 * std::f64::consts::LN_10).exp(),
    };
    x.clamp(range.min, range.max)
}

/// A parameter's or an input's name: what to change.
fn names_a_parameter(msg: &str) -> bool {
    parameters().iter().any(|p| msg.contains(p.name)) || inputs().iter().any(|i| msg.contains(i.name))
}

/// A run-time error is clear when it says when (the time) or what to change (a parameter).
fn clear(e: &ModelError) -> bool {
    let msg = e.to_string();
    !msg.is_empty() && (e.time().is_some() || names_a_parameter(&msg))
}

proptest! {
    #![proptest_config(ProptestConfig {
        cases: 300,
        failure_persistence: None,
        rng_seed: RngSeed::Fixed(21),
        ..ProptestConfig::default()
    })]

    #[test]
    fn every_parameter_over_its_range_steps_or_is_refused_clearly(
        edits in proptest::collection::vec((0..parameters().len(), 0u8..3, 0.0f64..1.0), 1..5),
        values in proptest::collection::vec((0u8..3, 0.0f64..1.0), inputs().len()),
    ) {
        let mut p = Params::default();
        for &(i, style, u) in &edits {
            let d = &parameters()[i];
            let v = sample(d, (d.get)(&Params::default()), style, u);
            (d.set)(&mut p, v);
        }
        let mut inp = Inputs::default();
        for (d, &(style, u)) in inputs().iter().zip(&values) {
            (d.set)(&mut inp, input(d.range, style, u));
        }
        let mut m = match Model::new(p) {
            Ok(m) => m,
            Err(e) => {
                prop_assert!(names_a_parameter(&e.to_string()), "unclear refusal: {}", e);
                return Ok(());
            }
        };
        let (h, ts) = (p.solver.internal_step, p.defender.sample_time);
        // Ten calls of 0.1 s, or of 1000 of the finest steps where those are shorter (an agent
        // sample of 1e-6 s would make 1e6 samples a second: minutes, not seconds, in CI).
        let span = (1000.0 * h.min(ts)).min(0.1);
        let bound = 2.0 * (span / h + 2.0 * span / ts + span + 4.0);
        let what = format!("a {span}-s call");
        for _ in 0..10 {
            let r = m.step(span, inp).and_then(|_| m.outputs());
            prop_assert!(m.last_call_iterations() as f64 <= bound,
                "{} iterations for {what} (bound {bound})", m.last_call_iterations());
            match r {
                Ok(o) => {
                    for s in SIGNALS {
                        prop_assert!((s.get)(&o).is_finite(), "{} = {} reported", s.name, (s.get)(&o));
                    }
                }
                Err(e) => {
                    prop_assert!(clear(&e), "unclear error: {}", e);
                    break;
                }
            }
        }
    }
}
