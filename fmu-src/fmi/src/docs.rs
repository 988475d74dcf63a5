//! The FMU's documentation, generated from the variable table: `documentation/index.html`
//! inside the FMU and the Markdown table `fmu-src/fmi/VARIABLES.md` in the repository.

use crate::variables::{Causality, Variable, TABLE};
use crate::xml::{self, MODEL_IDENTIFIER};
use caev_core::leader::LeaderProfile;
use caev_core::{DefenderMode, Enumeration};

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

/// `"0 off: …. 1 baseline: …."`: an enumeration's coded variants with their descriptions, from
/// the core's table.
fn coded_variants<T: Enumeration>() -> String {
    let each: Vec<String> =
        T::all().filter_map(|v| v.code().map(|k| format!("{k} {}: {}", v.name(), v.description()))).collect();
    each.join(" ")
}

/// The model summary: one paragraph each.
fn summary() -> Vec<String> {
    vec![
        "The ego vehicle (first follower) of a CACC platoon: third-order longitudinal dynamics \
         with powertrain lag tau, constant time-headway spacing e = d - h*w - d_r and the request \
         u_req' = kp*e + kd*de/dt + a_c + Delta_a."
            .into(),
        "The request passes the u/P converter (P_req = kappa*u_cmd, u_cmd = u_req' + u_RL) and a \
         BMS current loop into a single-particle-model lithium-ion cell (finite-volume radial \
         diffusion in both electrodes, Butler-Volmer overpotentials, Ramadass 2004 parameters); \
         the delivered power P = V*I drives the vehicle (u = P/kappa). The BMS keeps the current \
         inside its window (bms.i_discharge_max, bms.i_charge_max and the cell's voltage window; \
         output bms_limit, log category logBmsLimit) and the brakes hold the car at standstill \
         (vehicle.brake_hold); optional seeded measurement noise (noise.*) acts on what the \
         residual generators and defenders read."
            .into(),
        format!(
            "Attacks: Delta_a on the communicated predecessor acceleration, Delta_I on the battery \
             current sensor (inputs attack.delta_a, attack.delta_i). Residuals: a motion estimator \
             (r_v = a - a_hat) and a battery observer (r_b = V - V_hat). Defenders (defender.mode), \
             sampled every defender.sample_time and saturated at [a_min, a_max]: {} The external \
             defender reads the input defender.u_rl.",
            coded_variants::<DefenderMode>()
        ),
        format!(
            "The leader (leader.profile): {} The external leader reads the inputs leader.w_c and \
             leader.a_c, so followers can be chained into a platoon.",
            coded_variants::<LeaderProfile>()
        ),
        "The model integrates with fixed-step RK4 at solver.internal_step, independent of the \
         communication step; a model failure (with bms.current_limit = 0: no root of the power \
         equation, a stoichiometry or voltage-window violation) makes fmi2DoStep return fmi2Discard with the reason, and \
         fmi2GetRealStatus(fmi2LastSuccessfulTime) tells where it stopped."
            .into(),
    ]
}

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
    for p in summary() {
        h.push_str(&format!("<p>{}</p>\n", esc(&p)));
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

    /// The documentation page lists every coded defender mode and leader profile with its code
    /// and description, as the core's enumeration tables and the variable table have them.
    #[test]
    fn the_page_lists_every_defender_mode_and_leader_profile() {
        let page = index_html();
        let mode = TABLE.vars.iter().find(|v| v.name == "defender.mode").expect("defender.mode");
        assert_eq!(mode.codes, DefenderMode::CODE_NAMES);
        let mut listed = 0;
        for v in DefenderMode::all() {
            let Some(k) = v.code() else { continue };
            let entry = format!("{k} {}: {}", v.name(), v.description());
            assert!(page.contains(&esc(&entry)), "mode {k} = {} missing from the page", v.name());
            listed += 1;
        }
        assert_eq!(listed, mode.codes.len());
        assert!(listed >= 6, "{listed}");
        for v in LeaderProfile::all() {
            let entry = format!("{} {}: {}", v.code().unwrap(), v.name(), v.description());
            assert!(page.contains(&esc(&entry)), "profile {} missing from the page", v.name());
        }
    }
}
