//! Every scalar parameter of the model, declared once: its dotted name (the path of the field
//! of [`Params`], also the name [`ParamError`] uses), unit, description, allowed range, kind
//! and whether it may change during a run, with how to read and write it as a number.
//!
//! [`Params::validate`] takes its per-field range checks from this table ([`check_ranges`]);
//! the blocks keep only their cross-field checks (v_max > v_min, c_init < c_max). The FMU maps
//! the table onto FMI variables; the descriptions of enumeration parameters are composed from
//! the [`Enumeration`] tables, not written again.

use crate::battery::{MAX_SHELLS, MIN_SHELLS};
use crate::bms::PowerLoop;
use crate::defender::DefenderMode;
use crate::enumeration::{Enumeration, Table};
use crate::error::{check, ParamError, Range};
use crate::leader::LeaderProfile;
use crate::link::Fallback;
use crate::model::{WindowPolicy, MAX_INTERNAL_STEP, MIN_INTERNAL_STEP};
use crate::noise::MAX_SEED;
use crate::Params;
use std::sync::LazyLock;

/// What a parameter's number stands for.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real quantity in its unit.
    Real,
    /// An integer count or seed.
    Integer,
    /// A boolean: 0 is the first name, 1 the second.
    Switch(&'static [&'static str; 2]),
    /// An enumeration: code k is the k-th item of its table ([`Enumeration::TABLE`]).
    Enumeration(&'static Table),
}

/// One scalar parameter.
#[derive(Debug, Clone)]
pub struct Parameter {
    /// Dotted path of the field of [`Params`] (`cacc.h`, `battery.anode.radius`, …).
    pub name: &'static str,
    /// Unit of a real parameter ("" for the integer kinds).
    pub unit: &'static str,
    pub description: String,
    /// Allowed values (for the coded kinds, the codes).
    pub range: Range,
    pub kind: Kind,
    /// Whether it may change between steps of a run (else only before the run starts).
    pub tunable: bool,
    pub get: fn(&Params) -> f64,
    pub set: fn(&mut Params, f64),
}

impl Parameter {
    /// Whether the value is an integer (a count, a seed, a switch or a code).
    pub fn is_integer(&self) -> bool {
        self.kind != Kind::Real
    }
    /// The names of the codes (switches and enumerations), indexed by code.
    pub fn codes(&self) -> &'static [&'static str] {
        match self.kind {
            Kind::Switch(names) => names,
            Kind::Enumeration(t) => t.code_names,
            Kind::Real | Kind::Integer => &[],
        }
    }
    /// Check the parameter's value in `p` against its range.
    pub fn check(&self, p: &Params) -> Result<(), ParamError> {
        check(self.name, (self.get)(p), self.range)
    }
    fn tunable(mut self) -> Self {
        self.tunable = true;
        self
    }
}

/// Every scalar parameter, in declaration order (grouped by block; the link's, added last, last).
pub fn parameters() -> &'static [Parameter] {
    static TABLE: LazyLock<Vec<Parameter>> = LazyLock::new(table);
    &TABLE
}

/// The parameter of a dotted name.
pub fn by_name(name: &str) -> Option<&'static Parameter> {
    parameters().iter().find(|p| p.name == name)
}

/// Check every parameter of `p` against its range, in table order; the first failure names the
/// parameter and its range.
pub fn check_ranges(p: &Params) -> Result<(), ParamError> {
    parameters().iter().try_for_each(|d| d.check(p))
}

/// [`check_ranges`] for the parameters whose name starts with `prefix` (one block's).
pub fn check_ranges_of(p: &Params, prefix: &str) -> Result<(), ParamError> {
    parameters().iter().filter(|d| d.name.starts_with(prefix)).try_for_each(|d| d.check(p))
}

/// `"{lead} (0=a, 1=b). a: …. b: …."`: an enumeration parameter's description, from its table.
fn enumeration_text<T: Enumeration>(lead: &str) -> String {
    let each: Vec<String> = T::all()
        .filter(|v| v.code().is_some())
        .map(|v| format!("{}: {}", v.name(), v.description()))
        .collect();
    format!("{lead} ({}). {}", T::codes_text(), each.join(" "))
}

/// The code of an enumeration value (a caller-supplied policy, which has none, cannot be
/// selected by code and reads as the embedded policy's code).
fn code_of<T: Enumeration>(v: T) -> f64 {
    v.code().or(DefenderMode::Ppo.code()).unwrap_or(0) as f64
}

/// The enumeration value of a code (out-of-range codes, which the range refuses, give the
/// default).
fn from_code<T: Enumeration>(v: f64) -> T {
    T::from_code(v as i64).unwrap_or_default()
}

macro_rules! real {
    ($($field:ident).+, $unit:expr, $range:expr, $desc:expr) => {
        Parameter {
            name: stringify!($($field).+),
            unit: $unit,
            description: String::from($desc),
            range: $range,
            kind: Kind::Real,
            tunable: false,
            get: |p: &Params| p.$($field).+,
            set: |p: &mut Params, v: f64| p.$($field).+ = v,
        }
    };
}

macro_rules! switch {
    ($($field:ident).+, $names:expr, $desc:expr) => {
        Parameter {
            name: stringify!($($field).+),
            unit: "",
            description: String::from($desc),
            range: Range::closed(0.0, 1.0),
            kind: Kind::Switch($names),
            tunable: false,
            get: |p: &Params| p.$($field).+ as u8 as f64,
            set: |p: &mut Params, v: f64| p.$($field).+ = v == 1.0,
        }
    };
}

macro_rules! enumeration {
    ($($field:ident).+, $T:ty, $lead:expr) => {
        Parameter {
            name: stringify!($($field).+),
            unit: "",
            description: enumeration_text::<$T>($lead),
            range: Range::closed(0.0, (<$T as Enumeration>::CODE_NAMES.len() - 1) as f64),
            kind: Kind::Enumeration(&<$T as Enumeration>::TABLE),
            tunable: false,
            get: |p: &Params| code_of(p.$($field).+),
            set: |p: &mut Params, v: f64| p.$($field).+ = from_code(v),
        }
    };
}

const POSITIVE: Range = Range::positive();
const NON_NEGATIVE: Range = Range::non_negative();
const FINITE: Range = Range::finite();
const FRACTION: Range = Range::left_open(0.0, 1.0);

#[rustfmt::skip]
fn table() -> Vec<Parameter> {
    vec![
        real!(cacc.h, "s", POSITIVE, "Time headway h"),
        real!(cacc.kp, "1/s2", NON_NEGATIVE, "CACC proportional gain k_p"),
        real!(cacc.kd, "1/s", NON_NEGATIVE, "CACC derivative gain k_d"),
        real!(cacc.dr, "m", NON_NEGATIVE, "Standstill distance d_r (unsafe region d < d_r)"),
        real!(vehicle.tau, "s", POSITIVE, "Powertrain lag tau (the paper uses tau = h)"),
        switch!(vehicle.brake_hold, &["linear", "hold"], "Brakes at standstill: 0 = linear (the paper's model, brakes through zero into reverse), 1 = hold (w >= 0)"),
        real!(battery.anode.radius, "m", POSITIVE, "Anode particle radius R_p,n"),
        real!(battery.anode.diffusivity, "m2/s", POSITIVE, "Anode solid diffusivity D_n"),
        real!(battery.anode.c_max, "mol/m3", POSITIVE, "Anode maximum concentration c_max,n"),
        real!(battery.anode.thickness, "m", POSITIVE, "Anode thickness L_n"),
        real!(battery.anode.active_fraction, "1", FRACTION, "Anode active volume fraction eps_s,n"),
        real!(battery.anode.c_init, "mol/m3", POSITIVE, "Anode initial concentration (must be < c_max,n)"),
        real!(battery.anode.m_ref, "A.m2.5/mol1.5", POSITIVE, "Anode exchange-current constant m_ref,n [(A/m2)(m3/mol)^1.5]"),
        real!(battery.cathode.radius, "m", POSITIVE, "Cathode particle radius R_p,p"),
        real!(battery.cathode.diffusivity, "m2/s", POSITIVE, "Cathode solid diffusivity D_p"),
        real!(battery.cathode.c_max, "mol/m3", POSITIVE, "Cathode maximum concentration c_max,p"),
        real!(battery.cathode.thickness, "m", POSITIVE, "Cathode thickness L_p"),
        real!(battery.cathode.active_fraction, "1", FRACTION, "Cathode active volume fraction eps_s,p"),
        real!(battery.cathode.c_init, "mol/m3", POSITIVE, "Cathode initial concentration (must be < c_max,p)"),
        real!(battery.cathode.m_ref, "A.m2.5/mol1.5", POSITIVE, "Cathode exchange-current constant m_ref,p [(A/m2)(m3/mol)^1.5]"),
        real!(battery.area, "m2", POSITIVE, "Electrode plate area A"),
        real!(battery.c_electrolyte, "mol/m3", POSITIVE, "Electrolyte concentration c_e"),
        real!(battery.temperature, "K", POSITIVE, "Cell temperature T (isothermal)"),
        real!(battery.contact_resistance, "Ohm", NON_NEGATIVE, "Contact (film) resistance R_f"),
        real!(battery.v_min, "V", NON_NEGATIVE, "Lower end of the voltage window"),
        real!(battery.v_max, "V", POSITIVE, "Upper end of the voltage window (must be > v_min)"),
        Parameter {
            name: "battery.shells",
            unit: "",
            description: "Radial resolution M: finite-volume shells per particle".into(),
            range: Range::closed(MIN_SHELLS as f64, MAX_SHELLS as f64),
            kind: Kind::Integer,
            tunable: false,
            get: |p| p.battery.shells as f64,
            set: |p, v| p.battery.shells = v as usize,
        },
        enumeration!(bms.mode, PowerLoop, "Power-loop mode"),
        real!(bms.kappa, "W.s2/m", POSITIVE, "u/P converter gain kappa"),
        real!(bms.kb, "A/W", POSITIVE, "BMS proportional gain K_b (literal power loop)"),
        switch!(bms.current_limit, &["off", "on"], "BMS current window [-I_ch, I_dis] and [v_min, v_max]: 0 = off (an infeasible request or V outside the window fails the step), 1 = on (the current saturates at the window's edge)"),
        real!(bms.i_discharge_max, "A", POSITIVE, "BMS discharge current limit I_dis"),
        real!(bms.i_charge_max, "A", POSITIVE, "BMS charge (regeneration) current limit I_ch: I >= -I_ch"),
        enumeration!(leader.profile, LeaderProfile, "Leader speed source"),
        real!(leader.time_offset, "s", NON_NEGATIVE, "Where in the drive cycle the run starts"),
        real!(leader.initial_speed, "m/s", NON_NEGATIVE, "Speed added to the cycle (the constant leader's speed)"),
        real!(residual.lambda, "1/s", NON_NEGATIVE, "Motion-estimator pole lambda (0 selects 1/tau)"),
        real!(residual.observer_gain, "1/(V.s)", NON_NEGATIVE, "Battery-observer voltage-injection gain"),
        enumeration!(defender.mode, DefenderMode, "Defender").tunable(),
        real!(defender.sample_time, "s", Range::at_least(MIN_INTERNAL_STEP), "Agent sample time T_s"),
        real!(defender.a_min, "m/s2", Range::non_positive(), "Lower action bound a_min of u_RL").tunable(),
        real!(defender.a_max, "m/s2", NON_NEGATIVE, "Upper action bound a_max of u_RL").tunable(),
        Parameter {
            name: "noise.seed",
            unit: "",
            description: "Seed of the measurement-noise generator (xoshiro256**)".into(),
            range: Range::closed(0.0, MAX_SEED as f64),
            kind: Kind::Integer,
            tunable: false,
            get: |p| p.noise.seed as f64,
            set: |p, v| p.noise.seed = v as u64,
        },
        real!(noise.gap.sigma, "m", NON_NEGATIVE, "Measurement noise: standard deviation on the gap d"),
        real!(noise.gap.bias, "m", FINITE, "Measurement noise: constant bias on the gap d"),
        real!(noise.speed.sigma, "m/s", NON_NEGATIVE, "Measurement noise: standard deviation on the ego speed w"),
        real!(noise.speed.bias, "m/s", FINITE, "Measurement noise: constant bias on the ego speed w"),
        real!(noise.accel.sigma, "m/s2", NON_NEGATIVE, "Measurement noise: standard deviation on the ego acceleration a"),
        real!(noise.accel.bias, "m/s2", FINITE, "Measurement noise: constant bias on the ego acceleration a"),
        real!(noise.pred_speed.sigma, "m/s", NON_NEGATIVE, "Measurement noise: standard deviation on the received predecessor speed w_c"),
        real!(noise.pred_speed.bias, "m/s", FINITE, "Measurement noise: constant bias on the received predecessor speed w_c"),
        real!(noise.pred_accel.sigma, "m/s2", NON_NEGATIVE, "Measurement noise: standard deviation on the received predecessor acceleration a_c"),
        real!(noise.pred_accel.bias, "m/s2", FINITE, "Measurement noise: constant bias on the received predecessor acceleration a_c"),
        real!(noise.voltage.sigma, "V", NON_NEGATIVE, "Measurement noise: standard deviation on the terminal voltage V"),
        real!(noise.voltage.bias, "V", FINITE, "Measurement noise: constant bias on the terminal voltage V"),
        real!(noise.current.sigma, "A", NON_NEGATIVE, "Measurement noise: standard deviation on the current sensor (observer input)"),
        real!(noise.current.bias, "A", FINITE, "Measurement noise: constant bias on the current sensor (observer input)"),
        real!(solver.internal_step, "s", Range::closed(MIN_INTERNAL_STEP, MAX_INTERNAL_STEP), "Internal RK4 step (independent of the communication step)"),
        enumeration!(solver.voltage_window, WindowPolicy, "When V leaves [v_min, v_max]"),
        real!(link.packet_period, "s", Range::closed(1e-3, 60.0), "Period of the V2V packet slots (where jamming can lose a packet)"),
        enumeration!(link.fallback, Fallback, "What the controller does while packets are lost"),
        Parameter {
            name: "link.seed",
            unit: "",
            description: "Seed of the packet-loss generator (xoshiro256**)".into(),
            range: Range::closed(0.0, MAX_SEED as f64),
            kind: Kind::Integer,
            tunable: false,
            get: |p| p.link.seed as f64,
            set: |p, v| p.link.seed = v as u64,
        },
        real!(link.max_delay, "s", NON_NEGATIVE, "Largest allowed link delay attack.delay (for the external leader its inputs are kept for the last 256 communication steps)"),
        switch!(link.coordinated, &["independent", "coordinated"], "Speed attack on the link: 0 = independent (w_c + Delta_w), 1 = coordinated (w_c + Delta_w + the integral of Delta_a: a consistent speed/acceleration pair)"),
        real!(defender.threshold, "m/s2", NON_NEGATIVE, "Detector threshold theta on |r_v|: at an agent sample with |r_v| <= theta the baseline and the incremental policy hold u_RL (u_k = u_k-1) and the memoryless policy gives 0; the oracle and the external agent always act. 0 = off (act at every sample). Pick it from the false-alarm table of the noise level").tunable(),
        real!(nominal.tau, "s", POSITIVE, "Defender's model: powertrain lag tau the motion estimator and the baseline assume (default = the plant's default; set vehicle.tau alone for a mismatched plant)"),
        real!(nominal.kappa, "W.s2/m", POSITIVE, "Defender's model: u/P gain kappa the oracle converts the current attack with (default = the plant's default bms.kappa)"),
        real!(nominal.anode_active_fraction, "1", FRACTION, "Defender's model: anode active volume fraction of the battery observer's cell (capacity; default = the plant's default; lower the plant's for an aged cell)"),
        real!(nominal.cathode_active_fraction, "1", FRACTION, "Defender's model: cathode active volume fraction of the battery observer's cell (default = the plant's default)"),
        real!(nominal.contact_resistance, "Ohm", NON_NEGATIVE, "Defender's model: film resistance of the battery observer's cell (default = the plant's default; raise the plant's for an aged cell)"),
        real!(nominal.temperature, "K", POSITIVE, "Defender's model: temperature of the battery observer's cell (default = the plant's default)"),
    ]
}

/// The name of the parameter at a field path of [`Params`], checked at compile time:
/// `param!(defender.mode)` is `"defender.mode"`, the `stringify!` of the path that the table
/// above uses as the parameter's name; a path that is not a field of [`Params`] does not
/// compile. Callers outside the core (the harness, the tests) name parameters with it instead
/// of spelling the string.
#[macro_export]
macro_rules! param {
    ($($field:ident).+) => {{
        #[allow(dead_code)]
        fn field_exists(p: &$crate::Params) {
            let _ = &p.$($field).+;
        }
        stringify!($($field).+)
    }};
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_are_unique_and_every_start_value_is_allowed() {
        let d = Params::default();
        let mut names: Vec<&str> = parameters().iter().map(|p| p.name).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), parameters().len());
        for p in parameters() {
            p.check(&d).unwrap();
            assert_eq!(p.unit.is_empty(), p.is_integer(), "{}: a unit iff real", p.name);
            let codes = p.codes().len();
            if codes > 0 {
                assert_eq!(p.range, Range::closed(0.0, (codes - 1) as f64), "{}", p.name);
            }
            assert!(matches!(p.kind, Kind::Real | Kind::Integer) || codes > 0, "{}: no code names", p.name);
        }
    }

    #[test]
    fn get_and_set_address_the_named_field() {
        for p in parameters() {
            let mut x = Params::default();
            let now = (p.get)(&x);
            let v = match p.is_integer() {
                true if now == p.range.min => now + 1.0,
                true => p.range.min,
                false => now * 1.5 + 0.25,
            };
            (p.set)(&mut x, v);
            assert_eq!((p.get)(&x), v, "{}", p.name);
            // Exactly one field changed: the serialized parameters differ at the dotted path.
            let a = serde_json::to_value(Params::default()).unwrap();
            let b = serde_json::to_value(x).unwrap();
            let path = p.name.split('.').fold(String::new(), |s, k| s + "/" + k);
            assert_ne!(a.pointer(&path), b.pointer(&path), "{}", p.name);
            let mut a = a;
            *a.pointer_mut(&path).unwrap() = b.pointer(&path).unwrap().clone();
            assert_eq!(a, b, "{}: another field changed too", p.name);
        }
    }

    #[test]
    fn enumeration_descriptions_come_from_the_enumeration_tables() {
        let mode = by_name("defender.mode").unwrap();
        assert_eq!(mode.codes(), DefenderMode::CODE_NAMES);
        assert!(mode.tunable);
        for v in DefenderMode::all().filter(|v| v.code().is_some()) {
            assert!(mode.description.contains(v.description()), "{}", mode.description);
        }
        assert!(mode.description.contains(&DefenderMode::codes_text()));
        assert!(!mode.description.contains("policy:"), "uncoded variants are not listed");
    }

    #[test]
    fn param_names_the_table_entry_of_a_field_path() {
        for name in [
            crate::param!(defender.mode),
            crate::param!(leader.time_offset),
            crate::param!(battery.anode.radius),
            crate::param!(noise.gap.sigma),
            crate::param!(noise.seed),
            crate::param!(battery.shells),
        ] {
            assert!(by_name(name).is_some(), "{name}");
        }
        assert_eq!(crate::param!(cacc.dr), "cacc.dr");
    }

    #[test]
    fn check_ranges_names_the_first_bad_parameter_and_its_range() {
        let mut p = Params::default();
        p.noise.current.sigma = -1.0;
        p.bms.kb = 0.0;
        let e = check_ranges(&p).unwrap_err();
        assert_eq!((e.name.as_str(), e.range), ("bms.kb", Range::positive()));
        assert!(check_ranges_of(&p, "noise.").unwrap_err().name == "noise.current.sigma");
        assert!(check_ranges_of(&p, "cacc.").is_ok());
    }
}
