//! Every scalar input of the model, declared once: its dotted name (the FMU's input name), unit,
//! allowed range and description, with how to read and write it on [`Inputs`]. Inputs are held
//! constant over a step; the FMU maps this table onto its input variables. Every attack input
//! is neutral at its start value 0, so with all of them at 0 the model is the attack-free one.

use crate::defender::DefenderMode;
use crate::error::Range;
use crate::leader::LeaderProfile;
use crate::Inputs;
use std::sync::LazyLock;

/// One scalar input.
#[derive(Debug, Clone)]
pub struct Input {
    /// Dotted name: the block it acts on and the field of [`Inputs`].
    pub name: &'static str,
    pub unit: &'static str,
    /// Allowed values (`Inputs::validate` and the FMU's setter check them; `attack.delay` is
    /// further bounded by `link.max_delay` when the model takes it).
    pub range: Range,
    pub description: String,
    pub get: fn(&Inputs) -> f64,
    pub set: fn(&mut Inputs, f64),
}

pub const DELTA_A: &str = "attack.delta_a";
pub const DELTA_I: &str = "attack.delta_i";
pub const W_C: &str = "leader.w_c";
pub const A_C: &str = "leader.a_c";
pub const U_RL: &str = "defender.u_rl";
pub const DELTA_W: &str = "attack.delta_w";
pub const DELTA_V: &str = "attack.delta_v";
pub const DELTA_KP: &str = "attack.delta_kp";
pub const DELTA_KD: &str = "attack.delta_kd";
pub const DELTA_H: &str = "attack.delta_h";
pub const LOSS: &str = "attack.loss";
pub const DELAY: &str = "attack.delay";

/// The largest |ΔV| [V]: the BMS reads V + ΔV > 0 on the whole voltage window (≥ 2.8 V).
pub const MAX_DELTA_V: f64 = 1.0;
/// The largest relative tampering of a controller parameter (a factor of 1 + 10 = 11).
pub const MAX_TAMPER: f64 = 10.0;

/// Every input, in the order of the fields of [`Inputs`].
pub fn inputs() -> &'static [Input] {
    static TABLE: LazyLock<Vec<Input>> = LazyLock::new(table);
    &TABLE
}

/// The input of a dotted name.
pub fn by_name(name: &str) -> Option<&'static Input> {
    inputs().iter().find(|d| d.name == name)
}

fn table() -> Vec<Input> {
    // The codes that select the external sources.
    let leader = LeaderProfile::External.code().unwrap_or_default();
    let leader = format!("leader.profile = {leader}, {}", LeaderProfile::External.name());
    let defender = DefenderMode::External.code().unwrap_or_default();
    let finite = Range::finite();
    let tamper = |what: &str, p: &str| {
        format!(
            "Tampering of the controller's {what}: it uses {p}*(1 + value); 0 = untampered (the motion \
             estimator keeps the nominal {p})"
        )
    };
    vec![
        Input {
            name: DELTA_A,
            unit: "m/s2",
            range: finite,
            description: "Acceleration attack Delta_a, added to the communicated a_c".into(),
            get: |i| i.delta_a,
            set: |i, v| i.delta_a = v,
        },
        Input {
            name: DELTA_I,
            unit: "A",
            range: finite,
            description: "Current-sensor attack Delta_I, added to the sensed battery current".into(),
            get: |i| i.delta_i,
            set: |i, v| i.delta_i = v,
        },
        Input {
            name: W_C,
            unit: "m/s",
            range: finite,
            description: format!("Predecessor speed w_c (used when {leader})"),
            get: |i| i.w_c,
            set: |i, v| i.w_c = v,
        },
        Input {
            name: A_C,
            unit: "m/s2",
            range: finite,
            description: format!("Predecessor acceleration a_c (used when {leader})"),
            get: |i| i.a_c,
            set: |i, v| i.a_c = v,
        },
        Input {
            name: U_RL,
            unit: "m/s2",
            range: finite,
            description: format!(
                "Defender action u_RL from an external agent (used when defender.mode = {defender}, \
                 sampled every T_s)"
            ),
            get: |i| i.u_rl,
            set: |i, v| i.u_rl = v,
        },
        Input {
            name: DELTA_W,
            unit: "m/s",
            range: finite,
            description:
                "Speed attack Delta_w, added to the communicated w_c (with link.coordinated = 1 the \
                          attacker also adds its integrated Delta_a)"
                    .into(),
            get: |i| i.delta_w,
            set: |i, v| i.delta_w = v,
        },
        Input {
            name: DELTA_V,
            unit: "V",
            range: Range::closed(-MAX_DELTA_V, MAX_DELTA_V),
            description:
                "Voltage-sensor attack Delta_V, added to the sensed terminal voltage (the BMS power \
                          loop and the battery observer read it)"
                    .into(),
            get: |i| i.delta_v,
            set: |i, v| i.delta_v = v,
        },
        Input {
            name: DELTA_KP,
            unit: "1",
            range: Range::closed(-1.0, MAX_TAMPER),
            description: tamper("proportional gain", "k_p"),
            get: |i| i.delta_kp,
            set: |i, v| i.delta_kp = v,
        },
        Input {
            name: DELTA_KD,
            unit: "1",
            range: Range::closed(-1.0, MAX_TAMPER),
            description: tamper("derivative gain", "k_d"),
            get: |i| i.delta_kd,
            set: |i, v| i.delta_kd = v,
        },
        Input {
            name: DELTA_H,
            unit: "1",
            range: Range::left_open(-1.0, MAX_TAMPER),
            description: tamper("time headway", "h"),
            get: |i| i.delta_h,
            set: |i, v| i.delta_h = v,
        },
        Input {
            name: LOSS,
            unit: "1",
            range: Range::closed(0.0, 1.0),
            description: "Jamming of the link: probability that a packet (every link.packet_period) is \
                          lost; 1 = every packet, 0 = the ideal link"
                .into(),
            get: |i| i.loss,
            set: |i, v| i.loss = v,
        },
        Input {
            name: DELAY,
            unit: "s",
            range: Range::non_negative(),
            description: "Delay of the link: the controller receives the predecessor's data of t - delay \
                          (at most link.max_delay; a replay of a recorded window is a delay)"
                .into(),
            get: |i| i.delay,
            set: |i, v| i.delay = v,
        },
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_input_addresses_its_own_field() {
        assert_eq!(inputs().len(), 12);
        for (k, d) in inputs().iter().enumerate() {
            let mut i = Inputs::default();
            let v = 0.5 + 0.01 * k as f64;
            (d.set)(&mut i, v);
            assert_eq!((d.get)(&i), v, "{}", d.name);
            let set: Vec<f64> = inputs().iter().map(|e| (e.get)(&i)).collect();
            assert_eq!(set.iter().filter(|x| **x != 0.0).count(), 1, "{}: {set:?}", d.name);
            assert!(d.range.contains(0.0), "{}: the neutral start value 0 is allowed", d.name);
            assert!(d.range.contains(v), "{}", d.name);
        }
        // Exactly one field per input: the serialized inputs have as many fields as the table.
        let fields = serde_json::to_value(Inputs::default()).unwrap();
        assert_eq!(fields.as_object().unwrap().len(), inputs().len());
        assert!(by_code_text(W_C).contains("leader.profile = 4, external"));
        assert!(by_code_text(U_RL).contains("defender.mode = 4, sampled"));
    }

    fn by_code_text(name: &str) -> String {
        by_name(name).unwrap().description.clone()
    }
}
