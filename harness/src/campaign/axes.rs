//! The axes of the scenario space, declared once: each axis's name (the spec key, the result
//! column, the key's field), its length in a spec, how a digit of the scenario index sets it,
//! and how it is written in the canonical text (modes by code) and in the result files (modes
//! by name). The enumeration order, the keys, the columns and `caev campaign plan` all read
//! [`AXES`]; the FMU parameters of `[axes.params]` follow them, sorted by name.

use super::plan::Scenario;
use super::spec::{Spec, Window};
use crate::modes;

/// One axis.
pub struct Axis {
    /// Spec key (`axes.<name>`; `end` also as `duration`), result column and key field.
    pub name: &'static str,
    /// Number of values in a spec.
    pub len: fn(&Spec) -> usize,
    /// Set the scenario's value to the spec's `k`-th (axes earlier in [`AXES`] are set first).
    pub set: fn(&Spec, usize, &mut Scenario),
    /// The value in the canonical text the key hashes (modes by FMU code).
    pub key: fn(&Scenario) -> String,
    /// The value in the result files (modes by name).
    pub column: fn(&Scenario) -> String,
}

fn window(spec: &Spec) -> &[f64] {
    match &spec.window {
        Window::End(v) | Window::Duration(v) => v,
    }
}

/// Every axis, outermost (slowest in the scenario index) first.
pub const AXES: [Axis; 8] = [
    Axis {
        name: "defender",
        len: |sp| sp.defender.len(),
        set: |sp, k, s| s.defender = sp.defender[k],
        key: |s| modes::key(s.defender),
        column: |s| s.defender.to_string(),
    },
    Axis {
        name: "leader",
        len: |sp| sp.leader.len(),
        set: |sp, k, s| s.leader = sp.leader[k],
        key: |s| modes::key(s.leader),
        column: |s| s.leader.to_string(),
    },
    Axis {
        name: "time_offset",
        len: |sp| sp.time_offset.len(),
        set: |sp, k, s| s.time_offset = sp.time_offset[k],
        key: |s| format!("{:?}", s.time_offset),
        column: |s| format!("{:?}", s.time_offset),
    },
    Axis {
        name: "kind",
        len: |sp| sp.kind.len(),
        set: |sp, k, s| s.kind = sp.kind[k],
        key: |s| s.kind.name().to_string(),
        column: |s| s.kind.name().to_string(),
    },
    Axis {
        name: "onset",
        len: |sp| sp.onset.len(),
        set: |sp, k, s| s.onset = sp.onset[k],
        key: |s| format!("{:?}", s.onset),
        column: |s| format!("{:?}", s.onset),
    },
    Axis {
        // Absolute end of the attack window: `end` as given, or onset + `duration`.
        name: "end",
        len: |sp| window(sp).len(),
        set: |sp, k, s| {
            s.end = match &sp.window {
                Window::End(v) => v[k],
                Window::Duration(v) => s.onset + v[k],
            }
        },
        key: |s| format!("{:?}", s.end),
        column: |s| format!("{:?}", s.end),
    },
    Axis {
        name: "delta_a",
        len: |sp| sp.delta_a.len(),
        set: |sp, k, s| s.delta_a = sp.delta_a[k],
        key: |s| format!("{:?}", s.delta_a),
        column: |s| format!("{:?}", s.delta_a),
    },
    Axis {
        name: "delta_i",
        len: |sp| sp.delta_i.len(),
        set: |sp, k, s| s.delta_i = sp.delta_i[k],
        key: |s| format!("{:?}", s.delta_i),
        column: |s| format!("{:?}", s.delta_i),
    },
];

#[cfg(test)]
mod tests {
    use super::*;
    use std::path::Path;

    /// Every axis is a key of the spec's `[axes]` table (and `duration` the other form of `end`).
    #[test]
    fn every_axis_is_a_spec_key() {
        let values = |name: &str| match name {
            "defender" => "[\"off\", \"oracle\"]",
            "leader" => "[\"us06\", \"udds\"]",
            "kind" => "[\"step\", \"sine\"]",
            _ => "[1.0, 2.0]",
        };
        for a in AXES.iter().map(|a| a.name).chain(["duration"]) {
            let text = format!("[axes]\n{a} = {}\n", values(a));
            let sp = Spec::parse(&text, Path::new("axes.toml")).unwrap_or_else(|e| panic!("{a}: {e}"));
            let name = if a == "duration" { "end" } else { a };
            let k = AXES.iter().position(|x| x.name == name).unwrap();
            assert_eq!(sp.axis_lengths()[k], 2, "{a}");
        }
    }
}
