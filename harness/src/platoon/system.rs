//! The platoon as an SSP system: N SecureCaev instances `follower1` … `followerN`. Follower 1
//! follows the FMU's built-in drive cycle (the lead vehicle); follower i+1 follows follower i
//! through the external-leader inputs (`leader.profile = 4`): `w → leader.w_c`,
//! `a → leader.a_c`. Each follower's defender, attack and parameters are SSP parameter
//! bindings (the attack as the start values of the inputs `attack.delta_a`, `attack.delta_i`:
//! constant from t = 0, which is what a standard SSP can carry without a signal source).

use super::{PlatoonError, Result};
use crate::modes;
use crate::ssp::{self, Binding, Component, Connection, Connector, Kind, System, Type, Value};
use caev_core::attack::Profile;
use caev_core::inputs::{A_C, DELTA_A, DELTA_I, W_C};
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
    /// Constant attack from t = 0 [m/s²] and [A].
    pub delta_a: f64,
    pub delta_i: f64,
    /// Further bindings (parameter name, value).
    pub params: Vec<(String, Value)>,
}

impl Default for Follower {
    fn default() -> Self {
        Follower { defender: DefenderMode::Off, delta_a: 0.0, delta_i: 0.0, params: Vec::new() }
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
        let mut components = Vec::new();
        let mut connections = Vec::new();
        for (k, f) in self.followers.iter().enumerate() {
            let i = k + 1;
            let profile = if i == 1 { cycle } else { external };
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
    for (n, v) in [(DELTA_A, f.delta_a), (DELTA_I, f.delta_i)] {
        if !v.is_finite() {
            return Err(PlatoonError::Invalid(format!("follower {i}: {n} = {v} must be finite")));
        }
        if v != 0.0 {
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
