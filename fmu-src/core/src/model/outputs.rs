//! What a caller reads after a step: [`Outputs`], the [`SIGNALS`] list (name, unit,
//! description of every output) and how the outputs follow from a model's state.

use super::instance::Model;
use super::link::LinkView;
use super::state::{all_finite, residual_vec, shells, CHARGE, PLANT_N, VEH};
use crate::error::ModelError;
use crate::noise;
use crate::vehicle::VehicleState;
use serde::Serialize;

/// Everything a caller reads after a step. Names match the CSV columns and FMU outputs.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize)]
pub struct Outputs {
    pub time: f64,
    pub d: f64,
    pub w: f64,
    pub a: f64,
    pub a_real: f64,
    pub e: f64,
    pub e_dot: f64,
    pub w_c: f64,
    pub a_c: f64,
    pub delta_a: f64,
    pub delta_i: f64,
    pub u_req: f64,
    pub u_rl: f64,
    pub u_cmd: f64,
    pub p_req: f64,
    pub current: f64,
    pub current_sensed: f64,
    pub voltage: f64,
    pub ocv: f64,
    pub power: f64,
    pub u: f64,
    pub bms_limit: f64,
    pub cs_anode: f64,
    pub cs_cathode: f64,
    pub soc: f64,
    pub r_v_d: f64,
    pub r_v_w: f64,
    pub r_v: f64,
    pub r_b: f64,
    pub v_hat: f64,
    pub charge: f64,
    pub unsafe_gap: f64,
    pub collision: f64,
    pub min_margin: f64,
    pub delta_w: f64,
    pub delta_v: f64,
    pub w_c_rx: f64,
    pub a_c_rx: f64,
    pub link_lost: f64,
    pub r_link_w: f64,
    pub r_link_a: f64,
    pub r_u: f64,
}

/// One output signal: name, unit, description, accessor. The single list the CSV writer,
/// the FMU's variable table and the docs are built from.
#[derive(Clone, Copy)]
pub struct Signal {
    pub name: &'static str,
    pub unit: &'static str,
    pub description: &'static str,
    pub get: fn(&Outputs) -> f64,
}

macro_rules! signals {
    ($($field:ident, $unit:expr, $desc:expr;)*) => {
        /// Every output signal, in CSV column order (time first).
        pub const SIGNALS: &[Signal] = &[
            $(Signal { name: stringify!($field), unit: $unit, description: $desc, get: |o: &Outputs| o.$field }),*
        ];
    };
}

signals! {
    time, "s", "Simulation time";
    d, "m", "Gap to the predecessor d";
    w, "m/s", "Ego speed w";
    a, "m/s2", "Ego acceleration a (the powertrain/brake actuator's, first-order lag of u)";
    a_real, "m/s2", "Realised acceleration dw/dt (0 while the brakes hold the car at standstill)";
    e, "m", "Spacing error e = d - h*w - d_r";
    e_dot, "m/s", "Spacing-error rate de/dt = w_c - w - h*a";
    w_c, "m/s", "Predecessor speed w_c";
    a_c, "m/s2", "Predecessor acceleration a_c (true, before the attack)";
    delta_a, "m/s2", "Acceleration attack Delta_a on the communicated a_c";
    delta_i, "A", "Current-sensor attack Delta_I";
    u_req, "m/s2", "CACC request u_req' = kp*e + kd*de/dt + a_c + Delta_a";
    u_rl, "m/s2", "Defender action u_RL (zero-order hold)";
    u_cmd, "m/s2", "Command to the u/P converter u_cmd = u_req' + u_RL";
    p_req, "W", "Power request P_req = kappa*u_cmd";
    current, "A", "Battery current I (> 0 discharge)";
    current_sensed, "A", "Sensed current I + Delta_I";
    voltage, "V", "Terminal voltage V";
    ocv, "V", "Open-circuit voltage at the surface stoichiometries";
    power, "W", "Delivered power P = V*I";
    u, "m/s2", "Powertrain input u = P/kappa";
    bms_limit, "1", "BMS current window active: 0 none, +1 discharge side (I_dis or V = v_min), -1 charge side (-I_ch or V = v_max)";
    cs_anode, "mol/m3", "Anode surface concentration c_a (the paper's anode concentration)";
    cs_cathode, "mol/m3", "Cathode surface concentration";
    soc, "1", "State of charge (anode mean stoichiometry on its 0-100 % window)";
    r_v_d, "m", "Motion residual, gap component d_m - d_hat (measured gap)";
    r_v_w, "m/s", "Motion residual, speed component w_m - w_hat (measured speed)";
    r_v, "m/s2", "Motion residual r_v = a_m - a_hat (measured acceleration; the agent's observation)";
    r_b, "V", "Battery residual r_b = V_m - V_hat (measured voltage, with the attack Delta_V)";
    v_hat, "V", "Battery observer's voltage V_hat";
    charge, "C", "Charge delivered since the start, integral of I dt";
    unsafe_gap, "1", "1 while d < d_r";
    collision, "1", "1 once d <= 0 has occurred";
    min_margin, "m", "Running min(d - d_r)";
    delta_w, "m/s", "Speed attack Delta_w on the communicated w_c";
    delta_v, "V", "Voltage-sensor attack Delta_V";
    w_c_rx, "m/s", "Predecessor speed as received (delayed or held by the link, with Delta_w and the coordinated attacker's integrated Delta_a)";
    a_c_rx, "m/s2", "Predecessor acceleration as received (delayed or held by the link, with Delta_a)";
    link_lost, "1", "1 while the receiver misses the packets of the link";
    r_link_w, "m/s", "Link residual, speed: received w_c - locally predicted w_c";
    r_link_a, "m/s2", "Link residual, acceleration: received a_c - locally predicted a_c";
    r_u, "m/s2", "Controller residual: the issued request u_req' - the nominal CACC law (untampered k_p, k_d, h) on the measured signals and the received data";
}

impl Model {
    /// Outputs at the current time (solves the power loop if inputs changed since the step).
    /// A non-finite output is an error naming it, never a value.
    pub fn outputs(&mut self) -> Result<Outputs, ModelError> {
        self.ensure_aux()?;
        let lv = self.link_view()?;
        self.outputs_from_aux(&lv)
    }

    /// The outputs from the committed state and its algebraic values. Every output is a copy of
    /// a checked value — a fast state, an algebraic value (both checked finite whenever they are
    /// stored, SPEC §9.2), an input (finite), the held action, a flag — or one of the values
    /// derived here and in the link's view, which are checked.
    fn outputs_from_aux(&self, lv: &LinkView) -> Result<Outputs, ModelError> {
        let (sys, s) = (&self.sys, &self.s);
        let a = &s.aux;
        let x = VehicleState::from_slice(&s.x[VEH..VEH + 3]);
        let r = residual_vec(&s.x, &s.noise.held);
        let margin = x.d - sys.p.cacc.dr;
        let m = sys.m;
        let soc = sys.cell.soc(shells(&s.x, m, PLANT_N));
        let r_b = a.cell.v + s.noise.held[noise::VOLTAGE] + s.inputs.delta_v - a.v_hat;
        let min_margin = s.metrics.min_margin.min(margin);
        let derived =
            [soc, r[0], r[1], r[2], r_b, min_margin, lv.w_rx, lv.a_rx, lv.r_link[0], lv.r_link[1], lv.r_u];
        if !all_finite(&derived) {
            let names = [
                "soc",
                "r_v_d",
                "r_v_w",
                "r_v",
                "r_b",
                "min_margin",
                "w_c_rx",
                "a_c_rx",
                "r_link_w",
                "r_link_a",
                "r_u",
            ];
            if let Some((name, value)) = names.into_iter().zip(derived).find(|(_, v)| !v.is_finite()) {
                return Err(ModelError::NonFiniteOutput { time: s.t, name, value });
            }
        }
        Ok(Outputs {
            time: s.t,
            d: x.d,
            w: x.w,
            a: x.a,
            a_real: a.a_real,
            e: a.e,
            e_dot: a.e_dot,
            w_c: a.w_c,
            a_c: a.a_c,
            delta_a: s.inputs.delta_a,
            delta_i: s.inputs.delta_i,
            u_req: a.u_req,
            u_rl: s.u_rl,
            u_cmd: a.u_cmd,
            p_req: a.p_req,
            current: a.current,
            current_sensed: a.current_sensed,
            voltage: a.cell.v,
            ocv: a.cell.ocv,
            power: a.power,
            u: a.u,
            bms_limit: a.limit,
            cs_anode: a.cell.cs_n,
            cs_cathode: a.cell.cs_p,
            soc,
            r_v_d: r[0],
            r_v_w: r[1],
            r_v: r[2],
            r_b,
            v_hat: a.v_hat,
            charge: s.x[CHARGE],
            unsafe_gap: if margin < 0.0 { 1.0 } else { 0.0 },
            collision: if s.metrics.collision { 1.0 } else { 0.0 },
            min_margin,
            delta_w: s.inputs.delta_w,
            delta_v: s.inputs.delta_v,
            w_c_rx: lv.w_rx,
            a_c_rx: lv.a_rx,
            link_lost: if s.link.lost { 1.0 } else { 0.0 },
            r_link_w: lv.r_link[0],
            r_link_a: lv.r_link[1],
            r_u: lv.r_u,
        })
    }
}
