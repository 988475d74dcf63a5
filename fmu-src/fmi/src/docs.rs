//! The FMU's documentation, generated from the variable table: `documentation/index.html`
//! inside the FMU and the Markdown table `fmu-src/fmi/VARIABLES.md` in the repository.

use crate::variables::{Causality, Variable, TABLE};
use crate::xml::{self, MODEL_IDENTIFIER};

fn start_text(v: &Variable) -> String {
    match (v.start, v.ty) {
        (None, _) => String::new(),
        (Some(s), crate::variables::Type::Integer) => format!("{}", s as i64),
        (Some(s), _) => xml::real(s),
    }
}

fn range_text(v: &Variable) -> String {
    match v.causality {
        Causality::Output => String::new(),
        Causality::Input => "finite".into(),
        Causality::Parameter => v.range_text(),
    }
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;").replace('"', "&quot;")
}

const SUMMARY: &[&str] = &[
    "The ego vehicle (first follower) of a CACC platoon: third-order longitudinal dynamics \
     with powertrain lag tau, constant time-headway spacing e = d - h*w - d_r and the request \
     u_req' = kp*e + kd*de/dt + a_c + Delta_a.",
    "The request passes the u/P converter (P_req = kappa*u_cmd, u_cmd = u_req' + u_RL) and a \
     BMS current loop into a single-particle-model lithium-ion cell (finite-volume radial \
     diffusion in both electrodes, Butler-Volmer overpotentials, Ramadass 2004 parameters); \
     the delivered power P = V*I drives the vehicle (u = P/kappa). The BMS keeps the current \
     inside its window (bms.i_discharge_max, bms.i_charge_max and the cell's voltage window; \
     output bms_limit, log category logBmsLimit) and the brakes hold the car at standstill \
     (vehicle.brake_hold); optional seeded measurement noise (noise.*) acts on what the \
     residual generators and defenders read.",
    "Attacks: Delta_a on the communicated predecessor acceleration, Delta_I on the battery \
     current sensor (inputs attack.delta_a, attack.delta_i). Residuals: a motion estimator \
     (r_v = a - a_hat) and a battery observer (r_b = V - V_hat). Defenders (defender.mode), \
     sampled every defender.sample_time and saturated at [a_min, a_max]: 0 off, 1 baseline \
     (model-based: cancels the disturbance estimated from r_v), 2 oracle (the bound: knows \
     the attack), 3 ppo (the recommended learned policy embedded at build time: an \
     incremental residual policy on the baseline, zero at zero residual by construction), 4 \
     external (the input defender.u_rl from an outside agent), 5 ppo_paper (the paper-faithful \
     learned policy of [e, r_v], embedded too).",
    "The leader follows US06, UDDS, HWFET, a constant speed, or the inputs leader.w_c and \
     leader.a_c (profile 4), so followers can be chained into a platoon.",
    "The model integrates with fixed-step RK4 at solver.internal_step, independent of the \
     communication step; a model failure (with bms.current_limit = 0: no root of the power \
     equation, a stoichiometry or voltage-window violation) makes fmi2DoStep return fmi2Discard with the reason, and \
     fmi2GetRealStatus(fmi2LastSuccessfulTime) tells where it stopped.",
];

/// `documentation/index.html`.
pub fn index_html() -> String {
    let mut h = String::new();
    h.push_str("<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n");
    h.push_str(&format!("<title>{MODEL_IDENTIFIER}</title>\n"));
    h.push_str(
        "<style>body{font-family:sans-serif;max-width:70em;margin:auto}\
         table{border-collapse:collapse}td,th{border:1px solid #bbb;padding:2px 6px;\
         font-size:90%}th{background:#eee}</style>\n</head>\n<body>\n",
    );
    h.push_str(&format!("<h1>{MODEL_IDENTIFIER}: secure CAEV follower (FMI 2.0 Co-Simulation)</h1>\n"));
    h.push_str(&format!(
        "<p>GUID <code>{}</code>. Default experiment: 0 to {} s, step {} s.</p>\n",
        xml::guid(),
        xml::DEFAULT_STOP_TIME,
        xml::DEFAULT_STEP
    ));
    h.push_str("<h2>Model</h2>\n");
    for p in SUMMARY {
        h.push_str(&format!("<p>{}</p>\n", esc(p)));
    }
    h.push_str(
        "<h2>Variables</h2>\n<table>\n<tr><th>name</th><th>vr</th><th>causality</th>\
                <th>variability</th><th>type</th><th>start</th><th>unit</th><th>range</th>\
                <th>description</th></tr>\n",
    );
    for v in &TABLE.vars {
        h.push_str(&format!(
            "<tr><td><code>{}</code></td><td>{}</td><td>{}</td><td>{}</td><td>{}</td>\
             <td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            esc(v.name),
            v.vr,
            v.causality.name(),
            v.variability.name(),
            v.ty.name(),
            esc(&start_text(v)),
            esc(v.unit),
            esc(&range_text(v)),
            esc(v.description)
        ));
    }
    h.push_str("</table>\n</body>\n</html>\n");
    h
}

/// `VARIABLES.md`.
pub fn variables_markdown() -> String {
    let mut m = format!(
        "# {MODEL_IDENTIFIER} variables\n\nGenerated from the variable table \
         (`fmu-src/fmi/src/variables.rs`) by `cargo run -p caev-fmu --bin \
         gen-model-description`; do not edit. GUID `{}`.\n\n\
         | name | vr | causality | variability | type | start | unit | range | description |\n\
         |---|---|---|---|---|---|---|---|---|\n",
        xml::guid()
    );
    for v in &TABLE.vars {
        m.push_str(&format!(
            "| `{}` | {} | {} | {} | {} | {} | {} | {} | {} |\n",
            v.name,
            v.vr,
            v.causality.name(),
            v.variability.name(),
            v.ty.name(),
            start_text(v),
            v.unit,
            range_text(v).replace('|', "\\|"),
            v.description.replace('|', "\\|")
        ));
    }
    m
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The model summary names every defender mode with its code, as the variable table has them.
    #[test]
    fn summary_lists_every_defender_mode() {
        let mode = TABLE.vars.iter().find(|v| v.name == "defender.mode").expect("defender.mode");
        assert!(mode.codes.len() >= 5, "{:?}", mode.codes);
        let summary = SUMMARY.join(" ");
        for (k, name) in mode.codes.iter().enumerate() {
            assert!(summary.contains(&format!("{k} {name}")), "mode {k} = {name} missing from the summary");
        }
    }
}
