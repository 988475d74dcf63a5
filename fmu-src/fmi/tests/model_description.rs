//! The variable table, the checked-in `modelDescription.xml` and the core agree.

use caev_core::{Params, SIGNALS};
use secure_caev::variables::{feedthrough, Access, Causality, Type, TABLE, UNITS};
use std::collections::BTreeSet;

#[test]
fn checked_in_model_description_is_what_the_table_generates() {
    let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../modelDescription/modelDescription.xml");
    let on_disk = std::fs::read_to_string(path).unwrap_or_default();
    assert!(
        on_disk == secure_caev::model_description(),
        "{path} is stale: run `cargo run -p caev-fmu --bin gen-model-description`"
    );
    let md = concat!(env!("CARGO_MANIFEST_DIR"), "/VARIABLES.md");
    assert!(
        std::fs::read_to_string(md).unwrap_or_default() == secure_caev::docs::variables_markdown(),
        "{md} is stale: run `cargo run -p caev-fmu --bin gen-model-description`"
    );
    assert!(on_disk.contains(secure_caev::guid()));
}

fn leaves(prefix: &str, v: &serde_json::Value, out: &mut BTreeSet<String>) {
    match v {
        serde_json::Value::Object(m) => {
            for (k, x) in m {
                let p = if prefix.is_empty() { k.clone() } else { format!("{prefix}.{k}") };
                leaves(&p, x, out);
            }
        }
        _ => {
            out.insert(prefix.to_string());
        }
    }
}

#[test]
fn every_core_parameter_is_an_fmu_parameter_under_its_dotted_path() {
    let mut core = BTreeSet::new();
    leaves("", &serde_json::to_value(Params::default()).unwrap(), &mut core);
    let fmu: BTreeSet<String> = TABLE.params().map(|v| v.name.to_string()).collect();
    assert_eq!(core, fmu);
}

#[test]
fn parameter_ranges_agree_with_the_core_validation() {
    for v in TABLE.params() {
        let Access::Param { get, set } = v.access else { unreachable!() };
        let r = v.range.expect("every parameter has a range");
        let start = get(&Params::default());
        assert!(v.accepts(start), "{}: start {start} outside {}", v.name, v.range_text());
        let mut probes = vec![start, f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
        for b in [r.min, r.max] {
            if b.is_finite() {
                probes.extend([b, b - 1e-3 * (1.0 + b.abs()), b + 1e-3 * (1.0 + b.abs())]);
            }
        }
        for x in probes {
            let mut p = Params::default();
            set(&mut p, x);
            let core = p.validate();
            let ours = v.accepts(x);
            if v.ty == Type::Integer && !ours {
                // The setter maps out-of-range codes to a valid value; the table must refuse.
                continue;
            }
            match core {
                Ok(()) => assert!(ours, "{} = {x}: core accepts, table refuses", v.name),
                Err(e) => {
                    // Cross-field checks (c_init < c_max, v_max > v_min) have a range that
                    // depends on another parameter; the table holds the static part.
                    if e.name == v.name && e.range == r {
                        assert!(!ours, "{} = {x}: table accepts, core refuses ({e})", v.name);
                    }
                }
            }
        }
    }
}

#[test]
fn value_references_are_unique_and_units_declared() {
    let vrs: BTreeSet<u32> = TABLE.vars.iter().map(|v| v.vr).collect();
    assert_eq!(vrs.len(), TABLE.vars.len());
    let names: BTreeSet<&str> = TABLE.vars.iter().map(|v| v.name).collect();
    assert_eq!(names.len(), TABLE.vars.len());
    let declared: BTreeSet<&str> = UNITS.iter().map(|u| u.name).collect();
    let used: BTreeSet<&str> =
        TABLE.vars.iter().filter(|v| v.ty == Type::Real && !v.unit.is_empty()).map(|v| v.unit).collect();
    assert_eq!(declared, used, "units declared vs used");
    for v in &TABLE.vars {
        if v.ty == Type::Integer {
            assert!(v.unit.is_empty(), "{}: Integer variables carry no unit", v.name);
        }
    }
}

#[test]
fn outputs_are_all_of_signals_except_time_and_all_classified() {
    let outs: Vec<&str> = TABLE.outputs().map(|v| v.name).collect();
    let sig: Vec<&str> = SIGNALS.iter().map(|s| s.name).filter(|n| *n != "time").collect();
    assert_eq!(outs, sig);
    for s in sig {
        assert!(feedthrough(s).is_some(), "signal `{s}` has no declared feedthrough");
    }
    assert_eq!(TABLE.inputs().count(), 5);
    assert!(TABLE.vars.iter().all(|v| v.causality != Causality::Output || v.start.is_none()));
}

#[test]
fn declared_output_dependencies_are_exactly_the_observed_feedthrough() {
    use caev_core::leader::Profile;
    use caev_core::{Inputs, Model};
    use secure_caev::variables::{IN_A_C, IN_DELTA_A, IN_DELTA_I, IN_U_RL, IN_W_C};
    let mut p = Params::default();
    p.leader.profile = Profile::External;
    p.defender.mode = caev_core::DefenderMode::External;
    let base = Inputs { delta_a: 1.0, delta_i: -1.0, w_c: 10.0, a_c: 0.5, u_rl: -2.0 };
    let mut m = Model::new(p).unwrap();
    m.set_inputs(base).unwrap();
    m.initialize();
    m.advance_to(5.0).unwrap();
    // Both the reference and each perturbation set new inputs at t = 5 s (where the external
    // leader's speed is re-anchored), so they differ in exactly one input.
    let shift = |i: Inputs| Inputs {
        delta_a: i.delta_a + 0.1,
        delta_i: i.delta_i + 0.1,
        w_c: i.w_c + 0.1,
        a_c: i.a_c + 0.1,
        u_rl: i.u_rl + 0.1,
    };
    let base = shift(base);
    let mut reference = m.clone();
    reference.set_inputs(base).unwrap();
    let read = |m: &mut Model| {
        let o = m.outputs().unwrap();
        TABLE
            .outputs()
            .map(|v| match v.access {
                Access::Output { get, .. } => get(&o).to_bits(),
                _ => unreachable!(),
            })
            .collect::<Vec<u64>>()
    };
    let before = read(&mut reference);
    type Perturb = (&'static str, fn(&mut Inputs));
    let perturb: [Perturb; 5] = [
        (IN_DELTA_A, |i| i.delta_a += 0.5),
        (IN_DELTA_I, |i| i.delta_i += 0.5),
        (IN_W_C, |i| i.w_c += 0.5),
        (IN_A_C, |i| i.a_c += 0.5),
        (IN_U_RL, |i| i.u_rl += 0.5),
    ];
    for (name, f) in perturb {
        let mut m2 = m.clone();
        let mut i = base;
        f(&mut i);
        m2.set_inputs(i).unwrap();
        let after = read(&mut m2);
        for (k, v) in TABLE.outputs().enumerate() {
            let Access::Output { depends_on, .. } = v.access else { unreachable!() };
            let changed = before[k] != after[k];
            assert_eq!(
                changed,
                depends_on.contains(&name),
                "output `{}` vs input `{name}`: observed {changed}, declared {}",
                v.name,
                depends_on.contains(&name)
            );
        }
    }
}
