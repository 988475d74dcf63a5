//! The FMU's documentation, generated from the variable table: `documentation/index.html`
//! inside both archives (the same page, describing both FMI versions) and the Markdown table
//! `fmu-src/fmi/VARIABLES.md` in the repository.

use super::status::Version;
use super::variables::{enumeration_types, Causality, Variable, TABLE};
use super::xml::{self, MODEL_IDENTIFIER};
use caev_core::leader::LeaderProfile;
use caev_core::{DefenderMode, Enumeration};

fn start_text(v: &Variable) -> String {
    v.start.map(|s| xml::attr_value(v, s)).unwrap_or_default()
}

fn range_text(v: &Variable) -> String {
    match v.causality {
        Causality::Output | Causality::Independent => String::new(),
        Causality::Input => "finite".into(),
        Causality::Parameter => v.range_text(),
    }
}

/// The type in both dialects: `Real / Float64`, `Enumeration DefenderMode`.
fn type_text(v: &Variable) -> String {
    let (a, b) = (v.ty.name(Version::Fmi2), v.ty.name(Version::Fmi3));
    let name = if a == b { a.to_string() } else { format!("{a} / {b}") };
    match v.enumeration {
        Some(t) => format!("{name} {}", t.type_name),
        None => name,
    }
}

/// The unit with its display unit: `m/s (km/h)`.
fn unit_text(v: &Variable) -> String {
    match v.display_unit {
        Some(d) => format!("{} ({d})", v.unit),
        None => v.unit.to_string(),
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
         communication step; a model failure (with bms.current_limit = false: no root of the \
         power equation, a stoichiometry or voltage-window violation) ends the simulation with \
         the reason logged: in FMI 2.0 fmi2DoStep returns fmi2Discard and \
         fmi2GetRealStatus(fmi2LastSuccessfulTime) tells where it stopped; in FMI 3.0 fmi3DoStep \
         returns fmi3Warning with terminateSimulation = true and lastSuccessfulTime."
            .into(),
    ]
}

/// The two archives and what each version declares.
fn versions() -> Vec<String> {
    vec![
        format!(
            "Two archives from one binary and one variable table: {MODEL_IDENTIFIER}.fmu (FMI 2.0, \
             binaries/linux64, win64, darwin64) and {MODEL_IDENTIFIER}-fmi3.fmu (FMI 3.0, \
             binaries/x86_64-linux, x86_64-windows, x86_64-darwin); both give the same results \
             bit for bit. The FMI 2.0 guid and the FMI 3.0 instantiationToken are the same hash of \
             the variable table: {}.",
            xml::guid()
        ),
        "Types: reals are Real (FMI 3.0 Float64), counts and seeds Integer (Int32), switches \
         Boolean, modes Enumeration of the enumeration types below (FMI 2.0 reads and writes them \
         with fmi2GetInteger/fmi2SetInteger, FMI 3.0 with fmi3GetInt64/fmi3SetInt64). time \
         (value reference 0) is the independent variable."
            .into(),
        "FMI 3.0 capabilities: FMU states (get, set, serialize) and variable communication step \
         sizes; no event mode (the agent sample is a time event handled inside fmi3DoStep; \
         eventModeUsed = true is refused), no early return, no intermediate update, no \
         directional, adjoint or output derivatives (those functions log why and return \
         fmi3Error). With loggingOn = false an FMI 3.0 instance calls the logger never (the \
         standard's rule); an FMI 2.0 instance still reports errors and BMS-limit warnings."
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
    h.push_str(&format!(
        "<h1>{MODEL_IDENTIFIER}: secure CAEV follower (FMI 2.0 and FMI 3.0 Co-Simulation)</h1>\n"
    ));
    h.push_str(&format!(
        "<p>GUID / instantiation token <code>{}</code>. Default experiment: 0 to {} s, step {} s.</p>\n",
        xml::guid(),
        xml::DEFAULT_STOP_TIME,
        xml::DEFAULT_STEP
    ));
    h.push_str("<h2>Model</h2>\n");
    for p in summary() {
        h.push_str(&format!("<p>{}</p>\n", esc(&p)));
    }
    h.push_str("<h2>FMI 2.0 and FMI 3.0</h2>\n");
    for p in versions() {
        h.push_str(&format!("<p>{}</p>\n", esc(&p)));
    }
    h.push_str("<h2>Enumeration types</h2>\n<table>\n<tr><th>type</th><th>value</th><th>name</th><th>description</th></tr>\n");
    for t in enumeration_types() {
        for i in t.items {
            h.push_str(&format!(
                "<tr><td><code>{}</code></td><td>{}</td><td><code>{}</code></td><td>{}</td></tr>\n",
                esc(t.type_name),
                i.code,
                esc(i.name),
                esc(i.description)
            ));
        }
    }
    h.push_str("</table>\n");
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
            esc(&type_text(v)),
            esc(&start_text(v)),
            esc(&unit_text(v)),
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
         (`fmu-src/fmi/src/common/variables.rs`) by `cargo run -p caev-fmu --bin \
         gen-model-description`; do not edit. GUID (FMI 2.0) and instantiation token (FMI 3.0) \
         `{}`. Types: FMI 2.0 / FMI 3.0; units with their display unit in parentheses.\n\n\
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
            type_text(v),
            start_text(v),
            unit_text(v),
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
