//! Every scalar input of the model, declared once: its dotted name (the FMU's input name), unit
//! and description, with how to read and write it on [`Inputs`]. Inputs are held constant over
//! a step; the FMU maps this table onto its input variables.

use crate::defender::DefenderMode;
use crate::leader::LeaderProfile;
use crate::Inputs;
use std::sync::LazyLock;

/// One scalar input.
#[derive(Debug, Clone)]
pub struct Input {
    /// Dotted name: the block it acts on and the field of [`Inputs`].
    pub name: &'static str,
    pub unit: &'static str,
    pub description: String,
    pub get: fn(&Inputs) -> f64,
    pub set: fn(&mut Inputs, f64),
}

pub const DELTA_A: &str = "attack.delta_a";
pub const DELTA_I: &str = "attack.delta_i";
pub const W_C: &str = "leader.w_c";
pub const A_C: &str = "leader.a_c";
pub const U_RL: &str = "defender.u_rl";

/// Every input, in the order of the fields of [`Inputs`].
pub fn inputs() -> &'static [Input] {
    static TABLE: LazyLock<Vec<Input>> = LazyLock::new(table);
    &TABLE
}

fn table() -> Vec<Input> {
    // The codes that select the external sources.
    let leader = LeaderProfile::External.code().unwrap_or_default();
    let leader = format!("leader.profile = {leader}, {}", LeaderProfile::External.name());
    let defender = DefenderMode::External.code().unwrap_or_default();
    vec![
        Input {
            name: DELTA_A,
            unit: "m/s2",
            description: "Acceleration attack Delta_a, added to the communicated a_c".into(),
            get: |i| i.delta_a,
            set: |i, v| i.delta_a = v,
        },
        Input {
            name: DELTA_I,
            unit: "A",
            description: "Current-sensor attack Delta_I, added to the sensed battery current".into(),
            get: |i| i.delta_i,
            set: |i, v| i.delta_i = v,
        },
        Input {
            name: W_C,
            unit: "m/s",
            description: format!("Predecessor speed w_c (used when {leader})"),
            get: |i| i.w_c,
            set: |i, v| i.w_c = v,
        },
        Input {
            name: A_C,
            unit: "m/s2",
            description: format!("Predecessor acceleration a_c (used when {leader})"),
            get: |i| i.a_c,
            set: |i, v| i.a_c = v,
        },
        Input {
            name: U_RL,
            unit: "m/s2",
            description: format!(
                "Defender action u_RL from an external agent (used when defender.mode = {defender}, \
                 sampled every T_s)"
            ),
            get: |i| i.u_rl,
            set: |i, v| i.u_rl = v,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_input_addresses_its_own_field() {
        assert_eq!(inputs().len(), 5);
        for (k, d) in inputs().iter().enumerate() {
            let mut i = Inputs::default();
            (d.set)(&mut i, 1.0 + k as f64);
            assert_eq!((d.get)(&i), 1.0 + k as f64, "{}", d.name);
            let set: Vec<f64> = inputs().iter().map(|e| (e.get)(&i)).collect();
            assert_eq!(set.iter().filter(|x| **x != 0.0).count(), 1, "{}: {set:?}", d.name);
        }
        assert!(by_code_text(W_C).contains("leader.profile = 4, external"));
        assert!(by_code_text(U_RL).contains("defender.mode = 4, sampled"));
    }

    fn by_code_text(name: &str) -> String {
        inputs().iter().find(|d| d.name == name).unwrap().description.clone()
    }
}
