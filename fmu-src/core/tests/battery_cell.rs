//! The SPM cell alone: OCV, lithium conservation, convergence in M, constant-current discharge.

use approx::assert_relative_eq;
use caev_core::battery::{
    ocp_anode, ocp_cathode, Cell, CellParams, CellRun, CellRunEnd, CurrentProfile, FARADAY, SHELL_PAD,
};
use caev_core::scenario::Scenario;
use caev_core::{DefenderMode, Inputs, Model};
use rstest::rstest;

fn cell(m: usize) -> Cell {
    Cell::new(CellParams { shells: m, ..Default::default() }).unwrap()
}

#[test]
fn ocv_at_initial_state() {
    let c = cell(20);
    let p = c.params;
    let ocv = c.ocv(p.anode.c_init / p.anode.c_max, p.cathode.c_init / p.cathode.c_max);
    assert!((ocv - 4.03).abs() <= 0.02, "OCV = {ocv}");
    let run = CellRun::new(c);
    let s = run.sample(0.0).unwrap();
    assert_relative_eq!(s.voltage, ocv, max_relative = 1e-14);
    // The SOC window is where the OCV reaches v_min and v_max; the initial state lies inside.
    assert!(s.soc > 0.5 && s.soc < 1.0, "initial SOC {}", s.soc);
}

#[test]
fn ocp_derivatives_match_finite_differences() {
    for th in [0.05, 0.2, 0.5, 0.74, 0.9] {
        let h = 1e-6;
        let fd = (ocp_anode(th + h).0 - ocp_anode(th - h).0) / (2.0 * h);
        assert_relative_eq!(ocp_anode(th).1, fd, max_relative = 1e-6);
    }
    for th in [0.45, 0.5, 0.7, 0.9, 0.97] {
        let h = 1e-6;
        let fd = (ocp_cathode(th + h).0 - ocp_cathode(th - h).0) / (2.0 * h);
        assert_relative_eq!(ocp_cathode(th).1, fd, max_relative = 1e-6, epsilon = 1e-7);
    }
}

/// dV/dI (used by the Newton solve) against central differences, through overpotentials and
/// the surface concentrations.
#[test]
fn voltage_derivative_matches_finite_differences() {
    let c = Cell::new(CellParams { contact_resistance: 0.01, ..Default::default() }).unwrap();
    let bases = (20000.0, 30000.0);
    for i in [-40.0, -3.0, 0.0, 0.5, 10.0, 60.0] {
        let h = 1e-5;
        let fd = (c.voltage(bases, i + h).unwrap().v - c.voltage(bases, i - h).unwrap().v) / (2.0 * h);
        assert_relative_eq!(c.voltage(bases, i).unwrap().dv_di, fd, max_relative = 1e-6);
    }
}

/// Finite volumes conserve lithium exactly: F·(loss of anode lithium) = ∫I dt = F·(gain of the
/// cathode) to round-off, for a drive-cycle current with both signs.
#[test]
fn lithium_balance_closed_loop() {
    let mut m = Model::new(Scenario::case1(DefenderMode::Baseline).params()).unwrap();
    let (n0, p0) = m.lithium();
    for _ in 0..60_000 {
        m.step(0.01, Inputs::attack(10.0, -2.0)).unwrap();
    }
    let (n1, p1) = m.lithium();
    let q = m.charge();
    assert!(q.abs() > 1.0, "the run moved charge: {q} C");
    assert_relative_eq!(FARADAY * (n0 - n1), q, max_relative = 1e-10);
    assert_relative_eq!(FARADAY * (p1 - p0), q, max_relative = 1e-10);
}

/// A 1-A discharge from the initial state reaches the 2.8-V cut-off; the charge delivered
/// equals the lithium moved out of the anode (to 0.1 %: here to round-off).
#[test]
fn constant_current_discharge_to_cutoff() {
    let mut run = CellRun::new(cell(20));
    let (n0, _) = run.lithium();
    let end = run.run(&CurrentProfile::constant(1.0), 20_000.0, 1.0, 0, true, |_| {}).unwrap();
    let CellRunEnd::CutOff { time, voltage } = end else { panic!("no cut-off: {end:?}") };
    assert_relative_eq!(voltage, 2.8, epsilon = 1e-4);
    let delivered = 1.0 * time;
    assert_relative_eq!(run.charge(), delivered, max_relative = 1e-9);
    let moved = FARADAY * (n0 - run.lithium().0);
    assert!((moved - delivered).abs() <= 1e-3 * delivered, "{moved} vs {delivered}");
    // About 1.5 Ah for this 18650 from 4.03 V: a sanity bound on the capacity.
    let ah = delivered / 3600.0;
    assert!(ah > 1.0 && ah < 2.2, "{ah} Ah");
    assert!(run.sample(1.0).unwrap().soc < 0.05);
}

/// The voltage converges as M doubles (10 → 20 → 40), at about second order.
#[rstest]
fn voltage_converges_in_shells(#[values(5.0, 20.0)] amps: f64) {
    let v = |m: usize| {
        let mut run = CellRun::new(cell(m));
        let prof =
            CurrentProfile::parse("time,current\n0,0\n1,1\n100,1\n101,-0.5\n300,-0.5", "inline").unwrap();
        let prof = CurrentProfile { current: prof.current.iter().map(|i| i * amps).collect(), ..prof };
        run.run(&prof, 150.0, 0.01, 0, false, |_| {}).unwrap();
        run.sample(prof.at(150.0)).unwrap().voltage
    };
    let (a, b, c) = (v(10), v(20), v(40));
    let (d1, d2) = ((a - b).abs(), (b - c).abs());
    assert!(d2 < d1 / 2.5, "no convergence: |V10−V20| = {d1}, |V20−V40| = {d2}");
    assert!(d2 < 2e-3, "|V20 − V40| = {d2} V");
}

/// |λ|max of the finite-volume operator scales as D/Δ² (≈ 4.12·D/Δ² for this scheme), and
/// the model refuses an internal step beyond RK4's stability limit, naming both knobs.
#[test]
fn rk4_stability_limit() {
    for m in [10, 20, 40, 64] {
        let c = cell(m);
        let p = c.anode.particle;
        let ratio = p.max_decay_rate() / (p.diffusivity / (p.delta * p.delta));
        assert!((ratio - 4.12).abs() < 0.02, "M = {m}: ratio {ratio}");
    }
    assert!(cell(64).max_stable_step() > 0.01, "the default step must be stable for every M");
    let mut params = caev_core::Params::default();
    params.battery.shells = 40;
    params.solver.internal_step = 0.05;
    let msg = Model::new(params).unwrap_err().to_string();
    assert!(
        msg.contains("battery.anode.diffusivity = 3.9e-14") && msg.contains("solver.internal_step ≤ 0.04"),
        "{msg}"
    );
}

/// The current profile is interpolated linearly and held outside its range.
#[test]
fn current_profile_interpolation() {
    let p = CurrentProfile::parse("\"time\",\"current\"\n0,1\n10,3\n20,-1\n", "x.csv").unwrap();
    assert_eq!(p.at(5.0), 2.0);
    assert_eq!(p.at(15.0), 1.0);
    assert_eq!(p.at(30.0), -1.0);
    // Columns in either order, extra columns ignored.
    let q = CurrentProfile::parse("current,temp,time_s\n2,25,0\n4,25,2\n", "y.csv").unwrap();
    assert_eq!(q.at(1.0), 3.0);
}

/// A repeated time stamp is an instantaneous step (PyBaMM drive cycles, FMPy inputs): the
/// value after it from the step on, and the run integrates the charge of the two constant
/// pieces exactly (RK4 is exact on constants; steps are split at the step).
#[test]
fn repeated_time_is_a_step() {
    let p = CurrentProfile::parse("time,current\n0,1\n10,1\n10,2\n20,2\n", "step.csv").unwrap();
    assert_eq!(p.at(9.999), 1.0);
    assert_eq!(p.at(10.0), 2.0);
    assert_eq!(p.at(15.0), 2.0);
    let mut run = CellRun::new(cell(10));
    let mut currents = Vec::new();
    run.run(&p, 20.0, 0.3, 1, false, |s| currents.push((s.time, s.current))).unwrap();
    let q = run.charge();
    assert!((q - 30.0).abs() < 1e-12 * 30.0, "charge {q} C, expected 1 A · 10 s + 2 A · 10 s");
    let (before, after): (Vec<_>, Vec<_>) = currents.iter().partition(|(t, _)| *t < 10.0 - 1e-9);
    assert!(before.len() >= 30 && before.iter().all(|(_, i)| *i == 1.0), "{before:?}");
    assert!(after.iter().filter(|(t, _)| *t > 10.0 + 1e-9).all(|(_, i)| *i == 2.0), "{after:?}");
}

#[test]
fn current_profile_errors_name_file_and_line() {
    let e = CurrentProfile::parse("time,current\n0,1\n5,2\n3,1\n", "prof.csv").unwrap_err();
    assert_eq!(e.line, 4);
    assert!(e.to_string().starts_with("prof.csv:4:") && e.to_string().contains("must not decrease"), "{e}");
    let e = CurrentProfile::parse("time,current\n0,1\n5,1\n5,2\n5,3\n", "prof.csv").unwrap_err();
    assert!(e.line == 5 && e.to_string().contains("third time"), "{e}");
    let e = CurrentProfile::parse("time,current\n0,1\n1,nan\n", "p.csv").unwrap_err();
    assert!(e.line == 3 && e.to_string().contains("not finite"), "{e}");
    let e = CurrentProfile::parse("a,b\n0,1\n", "p.csv").unwrap_err();
    assert!(e.line == 1 && e.to_string().contains("header"), "{e}");
    let e = CurrentProfile::parse("time,current\n0,abc\n", "p.csv").unwrap_err();
    assert!(e.line == 2 && e.to_string().contains("abc"), "{e}");
}

/// Running past the end of the anode without the cut-off is a typed stoichiometry error.
#[test]
fn overdischarge_is_a_stoichiometry_error() {
    let mut run = CellRun::new(cell(10));
    let e = run.run(&CurrentProfile::constant(5.0), 1e5, 1.0, 0, false, |_| {}).unwrap_err();
    assert!(matches!(e, caev_core::ModelError::Stoichiometry { .. }), "{e}");
    assert!(e.time().unwrap() > 100.0);
}

/// The SOC window's ends are where the OCV along the lithium-inventory line reaches v_min and
/// v_max, and that line conserves cyclable lithium.
#[test]
fn soc_window_ends_sit_on_the_voltage_limits() {
    let c = cell(20);
    let p = c.params;
    for (tn, v) in [(c.theta_n_empty, p.v_min), (c.theta_n_full, p.v_max)] {
        let tp = c.inventory_theta_p(tn);
        assert!((c.ocv(tn, tp) - v).abs() < 1e-9, "OCV({tn}) = {} vs {v}", c.ocv(tn, tp));
        let li = |tn: f64, tp: f64| {
            p.anode.active_fraction * p.anode.thickness * p.anode.c_max * tn
                + p.cathode.active_fraction * p.cathode.thickness * p.cathode.c_max * tp
        };
        let li0 = li(p.anode.c_init / p.anode.c_max, p.cathode.c_init / p.cathode.c_max);
        assert!((li(tn, tp) - li0).abs() < 1e-12 * li0);
    }
    assert!(
        c.theta_n_empty < p.anode.c_init / p.anode.c_max && p.anode.c_init / p.anode.c_max < c.theta_n_full
    );
}

/// The closed-form RK4 map of a particle (R(z)c + dt Σ P_j b u_j, stage surfaces from the
/// initial shells) is classical RK4 on the stencil, stage by stage, to round-off: for every
/// radial resolution, for steps up to the stability limit, with different inputs at each stage.
#[rstest]
fn rk4_map_is_classical_rk4(#[values(3, 4, 5, 9, 20, 64)] m: usize, #[values(0.01, 0.5, 1.0)] frac: f64) {
    let c = cell(m);
    for e in [&c.anode, &c.cathode] {
        let dt = frac * c.max_stable_step();
        let map = e.step_map(dt);
        // A non-uniform profile and four different stage currents.
        let x: Vec<f64> =
            (0..m).map(|i| e.params.c_init * (1.0 + 0.3 * ((i * 7 % 11) as f64 / 11.0 - 0.5))).collect();
        let u = [3.0, -1.5, 12.0, 0.7];
        let p = &e.particle;
        let rate = |c: &[f64], i: f64| {
            let mut d = vec![0.0; m];
            p.rate(c, e.flux(i), &mut d);
            d
        };
        let add = |c: &[f64], h: f64, k: &[f64]| c.iter().zip(k).map(|(c, k)| c + h * k).collect::<Vec<_>>();
        let k1 = rate(&x, u[0]);
        let x2 = add(&x, 0.5 * dt, &k1);
        let k2 = rate(&x2, u[1]);
        let x3 = add(&x, 0.5 * dt, &k2);
        let k3 = rate(&x3, u[2]);
        let x4 = add(&x, dt, &k3);
        let k4 = rate(&x4, u[3]);
        let classical: Vec<f64> =
            (0..m).map(|j| x[j] + dt / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j])).collect();
        let mut padded = vec![0.0; SHELL_PAD];
        padded.extend_from_slice(&x);
        padded.extend_from_slice(&[0.0; SHELL_PAD]);
        let mut mapped = vec![0.0; m];
        map.advance(&padded, &u, 0.0, &mut mapped);
        let scale = e.params.c_init;
        for j in 0..m {
            assert!(
                (mapped[j] - classical[j]).abs() <= 1e-13 * scale,
                "m={m} shell {j}: {} vs {}",
                mapped[j],
                classical[j]
            );
        }
        let surf = map.stage_surfaces(&x);
        for (k, xs) in [(2, &x2), (3, &x3), (4, &x4)] {
            let b = map.stage_base(k, &surf, &[u[0], u[1], u[2]]);
            assert!((b - p.surface_base(xs)).abs() <= 1e-13 * scale, "m={m} stage {k}");
        }
        // A uniform source held over the step adds dt·source to every shell.
        let mut shifted = vec![0.0; m];
        map.advance(&padded, &u, 2.5, &mut shifted);
        for j in 0..m {
            assert!((shifted[j] - mapped[j] - 2.5).abs() <= 1e-12 * scale);
        }
    }
}
