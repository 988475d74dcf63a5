//! The platoon as an SSP system: N SecureCaev instances `follower1` … `followerN`. Follower 1
//! follows the FMU's built-in drive cycle (the lead vehicle); follower i+1 follows follower i
//! through the external-leader inputs (`leader.profile = 4`): `w → leader.w_c`,
//! `a → leader.a_c`. Each follower's defender, attack and parameters are SSP parameter
//! bindings (the attack as the start values of the attack inputs — `attack.delta_a`,
//! `attack.delta_i` and any other of the core's attack inputs: constant from t = 0, which is
//! what a standard SSP can carry without a signal source). Two things an SSP cannot carry are
//! the master's [`Source`]s of the run ([`Platoon::sources`]): a follower's attack with a
//! later onset (staggered attacks) and a stop-and-go lead vehicle (the congestion scenario).

use super::{PlatoonError, Result};
use crate::modes;
use crate::ssp::master::Source;
use crate::ssp::{self, Binding, Component, Connection, Connector, Kind, System, Type, Value};
use caev_core::attack::Profile;
use caev_core::inputs::{self, A_C, DELTA_A, DELTA_I, W_C};
use caev_core::leader::LeaderProfile;
use caev_core::scenario::Scenario;
use caev_core::{param, DefenderMode};
use std::path::Path;

/// Path of the FMU inside the package.
pub const FMU_SOURCE: &str = "resources/SecureCaev.fmu";

/// One follower's settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Follower {
    pub defender: DefenderMode,
    /// Constant attack from `onset` [m/s²] and [A].
    pub delta_a: f64,
    pub delta_i: f64,
    /// Constant attacks on the core's other attack inputs from `onset` (input name, value),
    /// e.g. (`attack.delta_w`, 1.0), (`attack.delta_kp`, 0.5).
    pub channels: Vec<(&'static str, f64)>,
    /// When this follower's attack starts [s]: 0 is a binding in the package; a later onset is
    /// a source of the master (the same onset on several followers: a coordinated attack;
    /// different onsets: a staggered one).
    pub onset: f64,
    /// Further bindings (parameter name, value).
    pub params: Vec<(String, Value)>,
}

impl Default for Follower {
    fn default() -> Self {
        Follower {
            defender: DefenderMode::Off,
            delta_a: 0.0,
            delta_i: 0.0,
            channels: Vec::new(),
            onset: 0.0,
            params: Vec::new(),
        }
    }
}

impl Follower {
    /// Every attacked input of this follower with its value (Δa and ΔI first, when not 0).
    pub fn attack(&self) -> Vec<(&'static str, f64)> {
        let mut a: Vec<(&'static str, f64)> =
            [(DELTA_A, self.delta_a), (DELTA_I, self.delta_i)].into_iter().filter(|x| x.1 != 0.0).collect();
        a.extend(self.channels.iter().copied());
        a
    }
}

/// The attack inputs a follower's attack may name: the core's inputs `attack.*` (the loss
/// probability and the link delay included).
pub fn attack_input(name: &str) -> Option<&'static inputs::Input> {
    let full = if name.contains('.') { name.to_string() } else { format!("attack.{name}") };
    inputs::inputs().iter().find(|i| i.name == full && i.name.starts_with("attack."))
}

/// A stop-and-go lead vehicle (the congestion scenario): speed
/// w(t) = V·(1 − cos 2πt/P)/2, from standstill to V and back to standstill every period P,
/// acceleration a(t) = V·π/P·sin 2πt/P; fed to follower 1's external-leader inputs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StopAndGo {
    /// Top speed V [m/s].
    pub top_speed: f64,
    /// Period P [s].
    pub period: f64,
}

impl StopAndGo {
    pub fn speed(&self, t: f64) -> f64 {
        self.top_speed * (1.0 - (std::f64::consts::TAU * t / self.period).cos()) / 2.0
    }
    pub fn acceleration(&self, t: f64) -> f64 {
        self.top_speed * std::f64::consts::PI / self.period * (std::f64::consts::TAU * t / self.period).sin()
    }
}

/// A platoon to write.
#[derive(Debug, Clone, PartialEq)]
pub struct Platoon {
    /// `leader.profile` of follower 1: a built-in leader ([`crate::modes::built_in`]).
    pub cycle: LeaderProfile,
    pub followers: Vec<Follower>,
    pub stop_time: f64,
    pub step: f64,
    /// A stop-and-go lead vehicle instead of `cycle` (follower 1 then takes the external
    /// leader, fed by the master).
    pub stop_and_go: Option<StopAndGo>,
}

/// The instance name of follower `i` (1-based).
pub fn instance(i: usize) -> String {
    format!("follower{i}")
}

/// The constant (Δa, ΔI) of a scenario file's attack, which must be steps from t = 0 that
/// never end: the only attacks a standard SSP binding can carry.
pub fn constant_attack(sc: &Scenario, file: &str) -> Result<(f64, f64)> {
    let mut sums = [0.0, 0.0];
    for (ch, (label, list)) in
        [("delta_a", &sc.attack.delta_a), ("delta_i", &sc.attack.delta_i)].iter().enumerate()
    {
        for (k, p) in list.iter().enumerate() {
            match *p {
                Profile::Step { magnitude, onset: 0.0, end: None } => sums[ch] += magnitude,
                other => return Err(PlatoonError::Invalid(format!(
                    "{file}: attack.{label}[{k}] = {other:?}: a platoon binds each attack as a constant input from \
                     t = 0 (kind = \"step\", onset = 0, no end); SSP has no time-varying input source"
                ))),
            }
        }
    }
    Ok((sums[0], sums[1]))
}

impl Platoon {
    /// The system description.
    pub fn system(&self) -> Result<System> {
        if self.followers.is_empty() {
            return Err(PlatoonError::Invalid("a platoon needs at least one follower".to_string()));
        }
        let cycle = match modes::code(self.cycle) {
            Ok(c) if modes::built_in(self.cycle) => i64::from(c),
            _ => {
                return Err(PlatoonError::Invalid(format!(
                    "cycle `{}` (allowed: {})",
                    self.cycle,
                    modes::names(modes::built_in)
                )))
            }
        };
        let external = i64::from(modes::code(LeaderProfile::External)?);
        if let Some(sg) = self.stop_and_go {
            if !(sg.top_speed > 0.0 && sg.top_speed <= 60.0 && sg.period >= 1.0 && sg.period.is_finite()) {
                return Err(PlatoonError::Invalid(format!(
                    "stop-and-go leader: top speed {} m/s must be in (0, 60] and period {} s ≥ 1",
                    sg.top_speed, sg.period
                )));
            }
        }
        let mut components = Vec::new();
        let mut connections = Vec::new();
        for (k, f) in self.followers.iter().enumerate() {
            let i = k + 1;
            let profile = if i == 1 && self.stop_and_go.is_none() { cycle } else { external };
            components.push(follower(i, f, profile)?);
            if i > 1 {
                for (out, inp) in [("w", W_C), ("a", A_C)] {
                    connections.push(Connection {
                        start_element: instance(i - 1),
                        start_connector: out.into(),
                        end_element: instance(i),
                        end_connector: inp.into(),
                        line: 0,
                    });
                }
            }
        }
        if !(self.step > 0.0 && self.step.is_finite() && self.stop_time.is_finite() && self.stop_time > 0.0) {
            return Err(PlatoonError::Invalid(format!(
                "stop time {} s and step {} s must be finite and > 0",
                self.stop_time, self.step
            )));
        }
        Ok(System {
            name: "platoon".into(),
            components,
            connections,
            start_time: 0.0,
            stop_time: Some(self.stop_time),
            step_size: Some(self.step),
            file: ssp::SSD_NAME.into(),
        })
    }

    /// What the master feeds besides the package's connections: each attack with a later onset
    /// (a step from its onset on each of the follower's attacked inputs) and the stop-and-go
    /// leader on follower 1's `leader.w_c`, `leader.a_c`. Empty for a platoon its package
    /// describes alone.
    pub fn sources(&self) -> Vec<Source> {
        let mut sources = Vec::new();
        if let Some(sg) = self.stop_and_go {
            sources.push(Source { component: 0, input: W_C.into(), value: Box::new(move |t| sg.speed(t)) });
            sources.push(Source {
                component: 0,
                input: A_C.into(),
                value: Box::new(move |t| sg.acceleration(t)),
            });
        }
        for (k, f) in self.followers.iter().enumerate().filter(|(_, f)| f.onset > 0.0) {
            for (name, v) in f.attack() {
                let onset = f.onset;
                let value = Box::new(move |t: f64| if t >= onset { v } else { 0.0 });
                sources.push(Source { component: k, input: name.into(), value });
            }
        }
        sources
    }

    /// Write the platoon as an SSP package at `ssp_path`, with the FMU `fmu_path` inside.
    pub fn write_package(&self, fmu_path: &Path, ssp_path: &Path) -> Result<()> {
        Ok(ssp::write_package(ssp_path, &self.system()?, &[(FMU_SOURCE.to_string(), fmu_path)])?)
    }
}

/// Follower `i` (1-based) as a component: its outputs `w`, `a`, the external-leader inputs
/// (from follower 2 on), and its bindings (leader `profile`, defender, attack, parameters).
fn follower(i: usize, f: &Follower, profile: i64) -> Result<Component> {
    let mut connectors = vec![
        Connector { name: "w".into(), kind: Kind::Output, ty: Some(Type::Real), line: 0 },
        Connector { name: "a".into(), kind: Kind::Output, ty: Some(Type::Real), line: 0 },
    ];
    let mut bindings = vec![
        Binding { name: param!(leader.profile).into(), value: Value::Integer(profile), line: 0 },
        Binding {
            name: param!(defender.mode).into(),
            value: Value::Integer(i64::from(modes::code(f.defender)?)),
            line: 0,
        },
    ];
    if !(f.onset >= 0.0 && f.onset.is_finite()) {
        return Err(PlatoonError::Invalid(format!(
            "follower {i}: attack onset {} s must be finite and ≥ 0",
            f.onset
        )));
    }
    for (n, v) in f.attack() {
        let Some(input) = attack_input(n) else {
            return Err(PlatoonError::Invalid(format!(
                "follower {i}: `{n}` is not an attack input of the FMU"
            )));
        };
        if !input.range.contains(v) {
            return Err(PlatoonError::Invalid(format!(
                "follower {i}: {n} = {v} outside its range {} [{}]",
                input.range, input.unit
            )));
        }
        if f.attack().iter().filter(|x| x.0 == n).count() > 1 {
            return Err(PlatoonError::Invalid(format!("follower {i}: {n} is attacked twice")));
        }
        if f.onset == 0.0 {
            bindings.push(Binding { name: n.into(), value: Value::Real(v), line: 0 });
        }
    }
    for (n, v) in &f.params {
        if bindings.iter().any(|b| &b.name == n) {
            return Err(PlatoonError::Invalid(format!(
                "follower {i}: `{n}` is set by the platoon itself (leader, defender, attack options)"
            )));
        }
        bindings.push(Binding { name: n.clone(), value: *v, line: 0 });
    }
    if i > 1 {
        for input in [W_C, A_C] {
            connectors.push(Connector {
                name: input.into(),
                kind: Kind::Input,
                ty: Some(Type::Real),
                line: 0,
            });
        }
    }
    Ok(Component { name: instance(i), source: FMU_SOURCE.into(), connectors, bindings, line: 0 })
}
