//! Platoons as SSP packages: the writer and reader, the refusals of bad systems (each naming
//! its `.ssd` element and line), the master's semantics, and the string-stability claims
//! checked against the CACC's transfer function.

use caev_harness::platoon::system::{Follower, Platoon, FMU_SOURCE};
use caev_harness::platoon::theory::{self, Gains};
use caev_harness::platoon::{cli, study};
use caev_harness::ssp::master::{Loaded, Options};
use caev_harness::ssp::{self, Connection, Connector, Kind, Package, System, Type, Value};

mod common;
use common::{caev, fmu, tmp};

#[path = "platoon/attacks.rs"]
mod attacks;

fn platoon(n: usize, attack: (f64, f64)) -> Platoon {
    let mut followers = vec![Follower::default(); n];
    followers[0].delta_a = attack.0;
    followers[0].delta_i = attack.1;
    Platoon {
        cycle: caev_core::leader::LeaderProfile::Us06,
        followers,
        stop_time: 60.0,
        step: 0.01,
        stop_and_go: None,
    }
}

/// Write `sys` with the FMU into a package and open it with the master.
fn open(sys: &System, name: &str) -> anyhow::Result<Loaded> {
    let p = tmp(name).join("p.ssp");
    ssp::write_package(&p, sys, &[(FMU_SOURCE.to_string(), fmu())]).unwrap();
    Ok(Loaded::open(&p)?)
}

fn err(sys: &System, name: &str) -> String {
    match open(sys, name) {
        Ok(_) => panic!("{name}: the system was accepted"),
        Err(e) => format!("{e:#}"),
    }
}

/// The line of the `.ssd` text that contains `needle`.
fn line_of(sys: &System, needle: &str) -> usize {
    let text = sys.to_xml();
    1 + text.lines().position(|l| l.contains(needle)).unwrap_or_else(|| panic!("`{needle}` not in the .ssd"))
}

#[test]
fn the_description_reads_back_as_written() {
    let mut p = platoon(5, (10.0, -2.0));
    p.followers[2].defender = caev_core::DefenderMode::Baseline;
    p.followers[3].params.push(("cacc.kp".into(), Value::Real(0.1 + 0.2)));
    let sys = p.system().unwrap();
    let back = System::parse(&sys.to_xml(), "x.ssd").unwrap();
    assert_eq!(back.components.len(), 5);
    assert_eq!(back.connections.len(), 8);
    assert_eq!(back.stop_time, Some(60.0));
    assert_eq!(back.step_size, Some(0.01));
    for (a, b) in sys.components.iter().zip(&back.components) {
        assert_eq!((&a.name, &a.source), (&b.name, &b.source));
        let strip = |c: &[Connector]| c.iter().map(|k| (k.name.clone(), k.kind, k.ty)).collect::<Vec<_>>();
        assert_eq!(strip(&a.connectors), strip(&b.connectors));
        let vals =
            |c: &ssp::Component| c.bindings.iter().map(|k| (k.name.clone(), k.value)).collect::<Vec<_>>();
        // Reals round-trip exactly (0.1 + 0.2 is not 0.3).
        assert_eq!(vals(a), vals(b));
    }
    // Lines are those of the text.
    let c = &back.connections[3];
    assert_eq!(
        c.line,
        line_of(&sys, &format!("endElement=\"{}\" endConnector=\"{}\"", c.end_element, c.end_connector))
    );
    assert_eq!(back.check().unwrap(), vec![0, 1, 2, 3, 4]);
}

#[test]
fn a_cycle_is_refused_naming_the_closing_connection() {
    let mut sys = platoon(3, (0.0, 0.0)).system().unwrap();
    sys.components[0].connectors.push(Connector {
        name: "leader.w_c".into(),
        kind: Kind::Input,
        ty: Some(Type::Real),
        line: 0,
    });
    sys.connections.push(Connection {
        start_element: "follower3".into(),
        start_connector: "w".into(),
        end_element: "follower1".into(),
        end_connector: "leader.w_c".into(),
        line: 0,
    });
    let e = err(&sys, "cycle");
    let line = line_of(&sys, "startElement=\"follower3\" startConnector=\"w\" endElement=\"follower1\"");
    assert!(
        e.contains(&format!("SystemStructure.ssd:{line}: <ssd:Connection startElement=\"follower3\"")),
        "{e}"
    );
    assert!(e.contains("cycle follower1 → follower2 → follower3 → follower1"), "{e}");
}

#[test]
fn unknown_instances_connectors_and_variables_are_named() {
    let base = platoon(3, (0.0, 0.0)).system().unwrap();
    // Unknown instance.
    let mut sys = base.clone();
    sys.connections[2].start_element = "follower9".into();
    let e = err(&sys, "instance");
    assert!(
        e.contains("<ssd:Connection startElement=\"follower9\"")
            && e.contains("unknown instance `follower9`"),
        "{e}"
    );
    // A connection to a connector the component does not declare.
    let mut sys = base.clone();
    sys.connections[0].end_connector = "leader.v".into();
    let e = err(&sys, "connector");
    assert!(e.contains("component `follower2` declares no connector `leader.v`"), "{e}");
    // A declared connector the FMU does not have.
    let mut sys = base.clone();
    sys.components[0].connectors[0].name = "speed".into();
    sys.connections[0].start_connector = "speed".into();
    let e = err(&sys, "variable");
    let line = line_of(&sys, "<ssd:Connector name=\"speed\"");
    assert!(e.contains(&format!("SystemStructure.ssd:{line}: <ssd:Connector name=\"speed\" kind=\"output\"> of component `follower1`")), "{e}");
    assert!(e.contains("unknown variable") && e.contains("no variable `speed`"), "{e}");
    // A binding of a parameter the FMU does not have.
    let mut sys = base.clone();
    sys.components[1].bindings.push(ssp::Binding {
        name: "cacc.kq".into(),
        value: Value::Real(1.0),
        line: 0,
    });
    let e = err(&sys, "binding");
    assert!(
        e.contains("<ssv:Parameter name=\"cacc.kq\"><ssv:Real value=\"1.0\"/> of component `follower2`"),
        "{e}"
    );
    assert!(e.contains(&format!("SystemStructure.ssd:{}:", line_of(&sys, "name=\"cacc.kq\""))), "{e}");
}

#[test]
fn type_and_causality_mismatches_are_named() {
    let base = platoon(2, (0.0, 0.0)).system().unwrap();
    // Connector types differ along a connection.
    let mut sys = base.clone();
    sys.components[0].connectors[0].ty = Some(Type::Integer);
    let e = err(&sys, "type1");
    assert!(e.contains("type mismatch: `follower1.w` is Integer but `follower2.leader.w_c` is Real"), "{e}");
    // Both ends agree but the FMU's variables are Real.
    sys.components[1].connectors[2].ty = Some(Type::Integer);
    let e = err(&sys, "type2");
    assert!(e.contains("<ssd:Connector name=\"w\" kind=\"output\"> of component `follower1`"), "{e}");
    assert!(e.contains("type mismatch: the connector is ssc:Integer but the FMU's `w` is Real"), "{e}");
    // A binding of the wrong type.
    let mut sys = base.clone();
    sys.components[1].bindings[0].value = Value::Real(4.0);
    let e = err(&sys, "type3");
    assert!(e.contains("type mismatch: bound as ssv:Real but the FMU's `leader.profile` is Integer"), "{e}");
    // A connection starting at an input.
    let mut sys = base.clone();
    sys.connections[0].start_element = "follower2".into();
    sys.connections[0].start_connector = "leader.a_c".into();
    let e = err(&sys, "caus1");
    assert!(e.contains("causality mismatch: the start connector `follower2.leader.a_c` is an input"), "{e}");
    // A connector kind that contradicts the FMU.
    let mut sys = base.clone();
    sys.components[1].connectors[0].kind = Kind::Input;
    let e = err(&sys, "caus2");
    assert!(e.contains("causality mismatch: kind `input` but the FMU's `w` has causality output"), "{e}");
    // A binding of an output.
    let mut sys = base;
    sys.components[0].bindings.push(ssp::Binding { name: "d".into(), value: Value::Real(3.0), line: 0 });
    let e = err(&sys, "caus3");
    assert!(e.contains("`d` has causality output; only parameters and inputs take a value"), "{e}");
}

#[test]
fn a_missing_fmu_names_the_component() {
    let sys = platoon(2, (0.0, 0.0)).system().unwrap();
    let p = tmp("missing").join("p.ssp");
    ssp::write_package(&p, &sys, &[]).unwrap();
    let e = format!("{:#}", Loaded::open(&p).err().expect("accepted without its FMU"));
    let line = line_of(&sys, "<ssd:Component name=\"follower1\"");
    assert!(
        e.contains(&format!(
            "SystemStructure.ssd:{line}: <ssd:Component name=\"follower1\" source=\"resources/SecureCaev.fmu\">: missing FMU"
        )),
        "{e}"
    );
}

#[test]
fn malformed_descriptions_are_refused_with_their_line() {
    let ok = platoon(2, (0.0, 0.0)).system().unwrap().to_xml();
    let bad = ok.replacen("<ssv:Integer value=\"4\"/>", "<ssv:Integer value=\"four\"/>", 1);
    let e = System::parse(&bad, "x.ssd").unwrap_err().to_string();
    let line = 1 + bad.lines().position(|l| l.contains("four")).unwrap();
    assert!(
        e.starts_with(&format!("x.ssd:{line}: <ssv:Integer value=\"four\">")) && e.contains("not an integer"),
        "{e}"
    );
    let bad = ok.replacen("<ssd:ParameterBinding>", "<ssd:ParameterBinding source=\"p.ssv\">", 1);
    let e = System::parse(&bad, "x.ssd").unwrap_err().to_string();
    assert!(e.contains("external parameter file `p.ssv`"), "{e}");
    let bad = ok.replacen("</ssd:Elements>", "", 1);
    assert!(System::parse(&bad, "x.ssd").unwrap_err().to_string().contains("not well-formed XML"));
    let bad = ok.replacen("baseStepSize=\"0.01\"", "baseStepSize=\"-1\"", 1);
    assert!(System::parse(&bad, "x.ssd").unwrap_err().to_string().contains("baseStepSize = -1 must be > 0"));
}

#[test]
fn cli_options_are_checked() {
    let f = caev_harness::importer::Fmu::open(fmu()).unwrap();
    let args = |extra: &[&str]| {
        use clap::Parser;
        #[derive(Parser)]
        struct A {
            #[command(flatten)]
            p: cli::PlatoonArgs,
        }
        A::parse_from(std::iter::once("x").chain(extra.iter().copied())).p
    };
    let e = cli::platoon_from(&args(&["-n", "3", "--attack", "4=1,0"]), &f).unwrap_err().to_string();
    assert!(e.contains("follower 4 is not in the platoon (1..3)"), "{e}");
    let e = cli::platoon_from(&args(&["--defender", "2=magic"]), &f).unwrap_err().to_string();
    assert!(e.contains("unknown defender `magic`"), "{e}");
    // The cycle is parsed by clap: an unknown one (or the external leader) is refused there,
    // naming the built-in ones; the spelling is case-insensitive.
    let parse = |extra: &[&str]| {
        use clap::Parser;
        #[derive(Parser)]
        struct A {
            #[command(flatten)]
            p: cli::PlatoonArgs,
        }
        A::try_parse_from(std::iter::once("x").chain(extra.iter().copied())).map(|a| a.p)
    };
    for bad in ["wltp", "external"] {
        let e = parse(&["--cycle", bad]).expect_err("refused").to_string();
        assert!(e.contains(&format!("'{bad}'")) && e.contains("us06, udds, hwfet, constant"), "{e}");
    }
    assert_eq!(parse(&["--cycle", "HWFET"]).unwrap().cycle, caev_core::leader::LeaderProfile::Hwfet);
    let p = cli::platoon_from(
        &args(&["-n", "3", "--attack", "2=5,-1", "--defender", "oracle", "--set", "bms.mode=1"]),
        &f,
    )
    .unwrap();
    assert_eq!((p.followers[1].delta_a, p.followers[1].delta_i), (5.0, -1.0));
    assert!(p.followers.iter().all(|x| x.defender == caev_core::DefenderMode::Oracle));
    assert_eq!(p.followers[2].params, vec![("bms.mode".to_string(), Value::Integer(1))]);
    // A scenario attack that is not constant from t = 0 cannot be bound.
    let sc = tmp("sc").join("ramp.toml");
    std::fs::write(&sc, "[[attack.delta_a]]\nkind = \"step\"\nmagnitude = 3.0\nonset = 5.0\n").unwrap();
    let e =
        cli::platoon_from(&args(&["--attack", &format!("1={}", sc.display())]), &f).unwrap_err().to_string();
    assert!(e.contains("attack.delta_a[0]") && e.contains("constant input from t = 0"), "{e}");
}

#[test]
fn parallel_and_serial_stepping_agree_bitwise() {
    let loaded = open(&platoon(6, (10.0, -2.0)).system().unwrap(), "par").unwrap();
    let mut runs = Vec::new();
    for parallel in [false, true] {
        let opts = Options { start: 0.0, stop: 20.0, step: 0.01, parallel };
        runs.push(study::run(&loaded, &opts, None, 1).unwrap());
    }
    assert_eq!(runs[0].e, runs[1].e);
    assert_eq!(runs[0].d, runs[1].d);
    assert!(runs[0].outcome.error.is_none());
}

#[test]
fn the_string_stability_condition_is_tau_at_most_h_plus_h2_kd_over_2() {
    let g = Gains::default();
    assert!((theory::tau_bound(&g) - 0.78).abs() < 1e-12);
    // τ = h: Γ = 1/(1 + h s).
    for w in [1e-3, 0.1, 1.0, 3.7, 100.0] {
        assert!((theory::gain(&g, w) - 1.0 / (1.0 + (g.h * w).powi(2)).sqrt()).abs() < 1e-12);
    }
    // The grid's supremum agrees with the closed-form condition on both sides of the bound, for several gains.
    for (h, kp, kd) in [(0.6, 0.7, 1.0), (0.3, 0.2, 2.0), (1.0, 1.5, 0.5), (0.6, 4.0, 1.0)] {
        let b = theory::tau_bound(&Gains { h, kp, kd, tau: 0.0 });
        for (tau, stable) in [(0.5 * b, true), (0.999 * b, true), (1.02 * b, false), (2.0 * b, false)] {
            let g = Gains { h, kp, kd, tau };
            assert_eq!(theory::string_stable(&g), stable);
            let (_, peak) = theory::peak_gain(&g);
            assert_eq!(peak <= 1.0 + 1e-12, stable, "h {h} kp {kp} kd {kd} tau {tau}: peak {peak}");
        }
    }
}

/// e_i of a follower i ≥ 3 is e_(i−1) through Γ; with τ = h that is the first-order lag
/// 1/(1 + h s), here discretised exactly for a piecewise-constant input, plus the master's one
/// step of communication delay. Γ is the transfer function of the linear vehicle model, so the
/// followers run it (`vehicle.brake_hold = false`): with the brakes holding at standstill (the
/// default) a follower that would roll back at US06's stops is held, which Γ does not describe.
#[test]
fn down_the_string_the_error_is_the_predecessors_through_gamma() {
    let mut p = platoon(4, (2.0, 0.0));
    for f in &mut p.followers {
        f.params.push(("vehicle.brake_hold".to_string(), Value::Boolean(false)));
    }
    let loaded = open(&p.system().unwrap(), "gamma").unwrap();
    let opts = Options { start: 0.0, stop: 60.0, step: 0.01, parallel: true };
    let r = study::run(&loaded, &opts, None, 1).unwrap();
    let h = Gains::default().h;
    let k = (-opts.step / h).exp();
    for i in 2..4 {
        let (src, dst) = (&r.e[i - 1], &r.e[i]);
        let mut y = 0.0;
        let mut worst = 0.0f64;
        for n in 0..dst.len() {
            worst = worst.max((dst[n] - y).abs());
            // Input held over [t_n, t_(n+1)] after one step of delay.
            let u = if n >= 1 { src[n - 1] } else { 0.0 };
            y = k * y + (1.0 - k) * u;
        }
        let peak = dst.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        assert!(peak > 1e-3, "follower {}: no error to compare", i + 1);
        // Measured: 1.4 % (follower 3) and 1.3 % (follower 4) of the peak.
        assert!(
            worst < 0.025 * peak,
            "follower {}: |e − Γ e_prev| ≤ {worst} against max |e| = {peak}",
            i + 1
        );
    }
    // And so ‖e_i‖₂ ≤ sup|Γ| ‖e_(i−1)‖₂ = ‖e_(i−1)‖₂ from follower 3 on.
    for x in &r.l2_ratios()[1..] {
        assert!(*x < 1.0, "{:?}", r.l2_ratios());
    }
}

/// Above the bound the string amplifies the error, as the condition predicts.
#[test]
fn a_lag_above_the_bound_amplifies_the_error_down_the_string() {
    let mut p = platoon(5, (2.0, 0.0));
    let g = Gains { tau: 1.6, ..Gains::default() };
    assert!(!theory::string_stable(&g));
    for f in &mut p.followers {
        f.params.push(("vehicle.tau".into(), Value::Real(g.tau)));
    }
    let loaded = open(&p.system().unwrap(), "amplify").unwrap();
    let opts = Options { start: 0.0, stop: 60.0, step: 0.01, parallel: true };
    let r = study::run(&loaded, &opts, None, 1).unwrap();
    let ratios = r.l2_ratios();
    // Measured 1.33…1.40 for i = 3…5, below sup |Γ(jω)| = 1.77 (at 0.79 rad/s).
    assert!(ratios[1..].iter().all(|&x| x > 1.0), "ratios {ratios:?}, peak |Γ| {:?}", theory::peak_gain(&g));
}

#[test]
fn the_command_writes_the_package_and_rerunning_it_gives_the_same_summary() {
    let out = tmp("cmd");
    let st = caev()
        .args(["platoon", "-n", "3", "--stop-time", "5", "--attack", "1=3,0", "--out"])
        .arg(&out)
        .arg("--fmu")
        .arg(fmu())
        .status()
        .unwrap();
    assert!(st.success());
    for f in [
        "platoon.ssp",
        "follower1.csv",
        "follower3.csv",
        "summary.csv",
        "summary.md",
        "gaps.png",
        "e_heatmap.png",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let pkg = Package::open(&out.join("platoon.ssp")).unwrap();
    assert_eq!(pkg.system.step_size, Some(0.01));
    let rows = std::fs::read_to_string(out.join("follower2.csv")).unwrap().lines().count();
    assert_eq!(rows, 1 + 51, "header + t = 0, 0.1, …, 5");
    // Running the written package again gives the same summary.
    let again = tmp("cmd2");
    let st = caev()
        .args(["platoon", "--run"])
        .arg(out.join("platoon.ssp"))
        .arg("--out")
        .arg(&again)
        .status()
        .unwrap();
    assert!(st.success());
    assert_eq!(
        std::fs::read_to_string(out.join("summary.csv")).unwrap(),
        std::fs::read_to_string(again.join("summary.csv")).unwrap()
    );
}

#[test]
fn an_unpacked_description_runs_with_its_sources_beside_it() {
    let dir = tmp("unpacked");
    let sys = platoon(2, (1.0, 0.0)).system().unwrap();
    std::fs::create_dir_all(dir.join("resources")).unwrap();
    std::fs::copy(fmu(), dir.join(FMU_SOURCE)).unwrap();
    std::fs::write(dir.join("SystemStructure.ssd"), sys.to_xml()).unwrap();
    let from_ssd = Loaded::open(&dir.join("SystemStructure.ssd")).unwrap();
    let from_ssp = open(&sys, "unpacked-ssp").unwrap();
    let opts = Options { start: 0.0, stop: 5.0, step: 0.01, parallel: false };
    let a = study::run(&from_ssd, &opts, None, 1).unwrap();
    let b = study::run(&from_ssp, &opts, None, 1).unwrap();
    assert_eq!(a.e, b.e);
    assert!(a.stats[0].max_abs_e > 0.1, "the bound attack acts: {:?}", a.stats);
}
