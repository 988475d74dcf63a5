//! What each output depends on: at the same instant on the inputs (direct feedthrough, given
//! the state), and initially (after initialization, before the first step) on parameters and
//! inputs; and which outputs change only at discrete instants. Model knowledge the FMU declares
//! in `modelDescription.xml` (`<ModelStructure>`); names are the dotted parameter names of
//! [`crate::parameters`] and the input names of [`crate::inputs`]. A test of the FMU perturbs
//! every parameter and input at several operating points and requires observed == declared.

use crate::inputs::{
    A_C as IN_A_C, DELAY as IN_DELAY, DELTA_A as IN_DELTA_A, DELTA_H as IN_DELTA_H, DELTA_I as IN_DELTA_I,
    DELTA_KD as IN_DELTA_KD, DELTA_KP as IN_DELTA_KP, DELTA_V as IN_DELTA_V, DELTA_W as IN_DELTA_W,
    W_C as IN_W_C,
};

/// The inputs that reach the CACC request at the same instant (the link's loss probability
/// only acts at its next packet slot).
const REQUEST_INPUTS: &[&str] =
    &[IN_DELTA_A, IN_W_C, IN_A_C, IN_DELTA_W, IN_DELTA_KP, IN_DELTA_KD, IN_DELTA_H, IN_DELAY];

/// The inputs that reach the algebraic power loop at the same instant (u_RL from the input
/// only acts through the next agent sample).
const LOOP_INPUTS: &[&str] = &[
    IN_DELTA_A,
    IN_W_C,
    IN_A_C,
    IN_DELTA_W,
    IN_DELTA_KP,
    IN_DELTA_KD,
    IN_DELTA_H,
    IN_DELAY,
    IN_DELTA_I,
    IN_DELTA_V,
];

/// Direct feedthrough of each output signal: which inputs change it at the same instant,
/// given the state. `None` for a signal this table does not know (treated as depending on
/// every input; a test fails until it is classified).
pub fn feedthrough(signal: &str) -> Option<&'static [&'static str]> {
    const NONE: &[&str] = &[];
    const LEADER: &[&str] = &[IN_W_C];
    Some(match signal {
        // States and quantities held between agent samples or packet slots.
        "d" | "w" | "a" | "a_real" | "e" | "u_rl" | "soc" | "r_v_d" | "r_v_w" | "r_v" | "charge"
        | "unsafe_gap" | "collision" | "min_margin" | "link_lost" => NONE,
        "e_dot" | "w_c" => LEADER,
        "a_c" => &[IN_A_C],
        "delta_a" => &[IN_DELTA_A],
        "delta_i" => &[IN_DELTA_I],
        "delta_w" => &[IN_DELTA_W],
        "delta_v" => &[IN_DELTA_V],
        // What the link delivers, and its residual against the local prediction (the true
        // predecessor data cancel out of it).
        "w_c_rx" => &[IN_W_C, IN_DELTA_W, IN_DELAY],
        "a_c_rx" => &[IN_A_C, IN_DELTA_A, IN_DELAY],
        "r_link_w" => &[IN_DELTA_W, IN_DELAY],
        "r_link_a" => &[IN_DELTA_A, IN_DELAY],
        // The controller residual sees only the tampering (the monitor's law reads the same data).
        "r_u" => &[IN_DELTA_KP, IN_DELTA_KD, IN_DELTA_H],
        // The CACC request.
        "u_req" | "u_cmd" | "p_req" => REQUEST_INPUTS,
        // Everything behind the algebraic power loop.
        "current" | "current_sensed" | "voltage" | "ocv" | "power" | "u" | "bms_limit" | "cs_anode"
        | "cs_cathode" | "r_b" | "v_hat" => LOOP_INPUTS,
        _ => return None,
    })
}

/// Dependencies of each output's initial value (after initialization, before the first step)
/// on the knowns: parameters and inputs, by name. Exact: the initial state puts the follower at
/// e = ė = 0 behind the leader with the estimator and the observer equal to the plant, so many
/// outputs are identically zero there and depend on nothing. `None` for a signal this table
/// does not know (a test fails until it is classified).
pub fn initial_dependencies(signal: &str) -> Option<&'static [&'static str]> {
    // The leader's initial speed w₀ and slope a_c(t₀).
    const W0: &[&str] = &["leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C];
    const A0: &[&str] = &["leader.profile", "leader.time_offset", IN_A_C];
    const GAP: &[&str] =
        &["cacc.h", "cacc.dr", "leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C];
    const MARGIN: &[&str] =
        &["cacc.h", "leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C];
    // u_req = k_p·e' + k_d·ė' + a_c,rx + Δa with e' = −δ_h·h·w₀ (a tampered headway), ė' = Δw
    // and a_c,rx = 0 when a delay reaches back before the start (the sender cruised there).
    const REQUEST: &[&str] =
        &["leader.profile", "leader.time_offset", IN_A_C, IN_DELTA_A, IN_DELTA_W, IN_DELTA_H, IN_DELAY];
    const POWER: &[&str] = &[
        "leader.profile",
        "leader.time_offset",
        IN_A_C,
        IN_DELTA_A,
        IN_DELTA_W,
        IN_DELTA_H,
        IN_DELAY,
        "bms.kappa",
    ];
    // The power loop at the uniform initial concentrations: every cell parameter that shapes
    // V(I) (the surface concentration's response to I goes through R_p/M, D, L, ε_s, A).
    macro_rules! power_loop {
        ($($extra:expr),*) => {
            &[
                "leader.profile",
                "leader.time_offset",
                IN_A_C,
                IN_DELTA_A,
                IN_DELTA_W,
                IN_DELTA_H,
                IN_DELAY,
                "bms.kappa",
                "bms.mode",
                "bms.kb",
                IN_DELTA_I,
                IN_DELTA_V,
                "battery.anode.radius",
                "battery.anode.diffusivity",
                "battery.anode.c_max",
                "battery.anode.thickness",
                "battery.anode.active_fraction",
                "battery.anode.c_init",
                "battery.anode.m_ref",
                "battery.cathode.radius",
                "battery.cathode.diffusivity",
                "battery.cathode.c_max",
                "battery.cathode.thickness",
                "battery.cathode.active_fraction",
                "battery.cathode.c_init",
                "battery.cathode.m_ref",
                "battery.area",
                "battery.c_electrolyte",
                "battery.temperature",
                "battery.contact_resistance",
                "battery.shells",
                $($extra,)*
            ]
        };
    }
    const LOOP: &[&str] = power_loop!();
    // The battery observer reads the current sensor (with its bias) and r_b the measured voltage.
    // V̂ is the nominal cell's voltage (the defender's model: its active material, film
    // resistance and temperature).
    const OBSERVER: &[&str] = power_loop!(
        "noise.current.bias",
        "nominal.anode_active_fraction",
        "nominal.cathode_active_fraction",
        "nominal.contact_resistance",
        "nominal.temperature"
    );
    const BATTERY_RESIDUAL: &[&str] = power_loop!(
        "noise.current.bias",
        "noise.voltage.bias",
        "nominal.anode_active_fraction",
        "nominal.cathode_active_fraction",
        "nominal.contact_resistance",
        "nominal.temperature"
    );
    // SOC = (θ̄_n − θ_n,0%)/(θ_n,100% − θ_n,0%): the window ends lie on the lithium-inventory
    // line (capacities ε_s·L·c_max) where the OCV reaches v_min and v_max.
    const SOC: &[&str] = &[
        "battery.anode.c_max",
        "battery.anode.thickness",
        "battery.anode.active_fraction",
        "battery.anode.c_init",
        "battery.cathode.c_max",
        "battery.cathode.thickness",
        "battery.cathode.active_fraction",
        "battery.cathode.c_init",
        "battery.v_min",
        "battery.v_max",
    ];
    const NONE: &[&str] = &[];
    Some(match signal {
        // Identically zero at the start: a, e, ė, u_RL (no agent sample yet), the residuals
        // (estimator = plant), ∫I dt, the collision flag (set by the first recorded step).
        // The realised acceleration is 0 with a = 0 in either brake model; the BMS window is not
        // reached at any initial point.
        "a" | "a_real" | "e" | "e_dot" | "u_rl" | "charge" | "collision" | "bms_limit" => NONE,
        // Before the first sensor sample the measured channels carry their biases only.
        "r_v_d" => &["noise.gap.bias"],
        "r_v_w" => &["noise.speed.bias"],
        "r_v" => &["noise.accel.bias"],
        "d" => GAP,
        "w" | "w_c" => W0,
        // 1 iff d < d_r, i.e. w₀ < 0: only an external leader can start backwards.
        "unsafe_gap" => &["leader.profile", IN_W_C],
        "min_margin" => MARGIN,
        "a_c" => A0,
        "delta_a" => &[IN_DELTA_A],
        "delta_i" => &[IN_DELTA_I],
        "u_req" | "u_cmd" => REQUEST,
        "p_req" => POWER,
        "current" | "current_sensed" | "voltage" | "ocv" | "power" | "u" | "cs_anode" | "cs_cathode" => LOOP,
        "v_hat" => OBSERVER,
        "r_b" => BATTERY_RESIDUAL,
        "soc" => SOC,
        "delta_w" => &[IN_DELTA_W],
        "delta_v" => &[IN_DELTA_V],
        // No packet slot has been processed before the first step.
        "link_lost" => NONE,
        // At the start the received speed is w₀ (+ Δw) also through a delay (the sender cruised
        // at w₀ before the start), the received acceleration 0 through a delay.
        "w_c_rx" => &["leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C, IN_DELTA_W],
        "a_c_rx" => &["leader.profile", "leader.time_offset", IN_A_C, IN_DELTA_A, IN_DELAY],
        "r_link_w" => &[IN_DELTA_W, "noise.pred_speed.bias"],
        "r_link_a" => &[IN_DELTA_A, IN_DELAY, "noise.pred_accel.bias"],
        // k_p·(e' − e) with e' − e = −δ_h·h·w₀, and the biases of the measured gap, speed and
        // acceleration the monitor's law reads.
        "r_u" => &[IN_DELTA_H, "noise.gap.bias", "noise.speed.bias", "noise.accel.bias"],
        _ => return None,
    })
}

/// Output signals that only change at discrete instants.
pub fn is_discrete(signal: &str) -> bool {
    matches!(signal, "u_rl" | "unsafe_gap" | "collision" | "link_lost")
}
