//! The variable table, the checked-in `modelDescription.xml` and the core agree.

use caev_core::model::dependencies::{feedthrough, initial_dependencies};
use caev_core::{Params, SIGNALS};
use secure_caev::units::UNITS;
use secure_caev::variables::{Access, Causality, Type, TABLE};
use secure_caev::Version;
use std::collections::BTreeSet;

#[test]
fn checked_in_model_descriptions_are_what_the_table_generates() {
    for (file, version) in
        [("modelDescription.xml", Version::Fmi2), ("fmi3/modelDescription.xml", Version::Fmi3)]
    {
        let path = format!("{}/../../modelDescription/{file}", env!("CARGO_MANIFEST_DIR"));
        let on_disk = std::fs::read_to_string(&path).unwrap_or_default();
        assert!(
            on_disk == secure_caev::model_description(version),
            "{path} is stale: run `cargo run -p caev-fmu --bin gen-model-description`"
        );
        assert!(on_disk.contains(&format!("fmiVersion=\"{}\"", version.text())));
        assert!(on_disk.contains(secure_caev::guid()));
    }
    let md = concat!(env!("CARGO_MANIFEST_DIR"), "/VARIABLES.md");
    assert!(
        std::fs::read_to_string(md).unwrap_or_default() == secure_caev::docs::variables_markdown(),
        "{md} is stale: run `cargo run -p caev-fmu --bin gen-model-description`"
    );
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
            if v.ty.is_discrete() && !ours {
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
        if v.ty.is_discrete() {
            assert!(
                v.unit.is_empty(),
                "{}: Integer, Boolean and Enumeration variables carry no unit",
                v.name
            );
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
        assert!(initial_dependencies(s).is_some(), "signal `{s}` has no declared initial dependencies");
    }
    assert_eq!(TABLE.inputs().count(), caev_core::inputs::inputs().len());
    assert!(TABLE.vars.iter().all(|v| v.causality != Causality::Output || v.start.is_none()));
}

#[test]
fn declared_output_dependencies_are_exactly_the_observed_feedthrough() {
    use caev_core::leader::LeaderProfile as Profile;
    use caev_core::{Inputs, Model};
    let mut p = Params::default();
    p.leader.profile = Profile::External;
    p.defender.mode = caev_core::DefenderMode::External;
    let base = Inputs { delta_a: 1.0, delta_i: -1.0, w_c: 10.0, a_c: 0.5, u_rl: -2.0, ..Default::default() };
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
        ..i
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
    // Every input of the table, each moved by 0.5 from the operating point (the new attack
    // inputs from their neutral 0).
    for d in caev_core::inputs::inputs() {
        let name = d.name;
        let mut m2 = m.clone();
        let mut i = base;
        (d.set)(&mut i, (d.get)(&base) + 0.5);
        m2.set_inputs(i).unwrap();
        let after = read(&mut m2);
        for (k, v) in TABLE.outputs().enumerate() {
            let Access::Output { depends_on, .. } = v.access else { unreachable!() };
            let changed = before[k] != after[k];
            if v.name == "bms_limit" {
                // A 0/±1 flag: it changes only across the BMS window's edge, which this operating
                // point is far from; it depends on what the power loop depends on.
                assert!(!changed && depends_on == feedthrough("current").unwrap());
                continue;
            }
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

/// `<InitialUnknowns>` are exact: perturbing each known (every parameter, every input) at several
/// operating points changes an output's initial value iff the output declares it. The union over
/// the operating points must show every declared dependency (none is spurious) and only those
/// (none is missing).
#[test]
fn declared_initial_dependencies_are_exactly_the_observed_ones() {
    use caev_core::bms::PowerLoop;
    use caev_core::leader::LeaderProfile as Profile;
    use caev_core::{Inputs, Model};
    use std::collections::BTreeMap;
    let initial = |p: &Params, i: Inputs| -> Vec<f64> {
        let mut m = Model::new(*p).unwrap_or_else(|e| panic!("perturbed parameters rejected: {e}"));
        m.set_inputs(i).unwrap();
        m.initialize();
        let o = m.outputs().unwrap();
        TABLE
            .outputs()
            .map(|v| match v.access {
                Access::Output { get, .. } => get(&o),
                _ => unreachable!(),
            })
            .collect()
    };
    let configs: Vec<(Params, Inputs)> = {
        let mut us06 = Params::default();
        us06.leader.time_offset = 100.5;
        us06.leader.initial_speed = 1.0;
        let attack = Inputs { delta_a: 1.5, delta_i: -2.0, ..Default::default() };
        let mut literal = us06;
        literal.bms.mode = PowerLoop::Literal;
        let mut external = Params::default();
        external.leader.profile = Profile::External;
        let mut constant = Params::default();
        constant.leader.profile = Profile::Constant;
        constant.leader.initial_speed = 8.0;
        vec![
            (us06, attack),
            (literal, attack),
            (
                external,
                Inputs { delta_a: 0.5, delta_i: 1.0, w_c: 12.0, a_c: 0.7, u_rl: 0.3, ..Default::default() },
            ),
            (
                external,
                Inputs { delta_a: 0.2, delta_i: 0.5, w_c: -0.1, a_c: 0.0, u_rl: 0.0, ..Default::default() },
            ),
            (constant, Inputs { delta_a: -1.0, delta_i: 0.5, ..Default::default() }),
        ]
    };
    let mut observed: BTreeMap<&str, BTreeSet<&str>> = BTreeMap::new();
    for (params, inputs) in &configs {
        let before = initial(params, *inputs);
        let mut record = |known: &'static str, after: Vec<f64>| {
            for (k, v) in TABLE.outputs().enumerate() {
                let (a, b) = (before[k], after[k]);
                if (a - b).abs() > 1e-12 * (1.0 + a.abs() + b.abs()) {
                    observed.entry(v.name).or_default().insert(known);
                }
            }
        };
        for v in TABLE.params() {
            let Access::Param { get, set } = v.access else { unreachable!() };
            let x = get(params);
            let y = match (v.ty, v.codes.len()) {
                (Type::Integer, _) => x + 1.0,
                (Type::Boolean | Type::Enumeration, n) => (x + 1.0) % n as f64,
                _ if x == 0.0 => 0.01,
                _ => x * 1.02,
            };
            let mut p = *params;
            set(&mut p, y);
            record(v.name, initial(&p, *inputs));
        }
        for v in TABLE.inputs() {
            let Access::Input { get, set } = v.access else { unreachable!() };
            let mut i = *inputs;
            set(&mut i, get(inputs) + 0.3);
            record(v.name, initial(params, i));
        }
    }
    for v in TABLE.outputs() {
        let declared: BTreeSet<&str> = initial_dependencies(v.name).unwrap().iter().copied().collect();
        let seen = observed.remove(v.name).unwrap_or_default();
        assert_eq!(declared, seen, "initial dependencies of `{}`: declared vs observed", v.name);
    }
}
