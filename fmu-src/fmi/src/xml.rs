//! `modelDescription.xml`, generated from the variable table with quick-xml, and the GUID,
//! derived from the table's content so that any change of the interface changes it.

use crate::logging::CATEGORIES;
use crate::variables::{Access, Causality, Initial, Type, Variable, TABLE, UNITS};
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, Event};
use quick_xml::Writer;
use std::sync::LazyLock;

pub const MODEL_IDENTIFIER: &str = "SecureCaev";
pub const MODEL_NAME: &str = "SecureCaev";
pub const DESCRIPTION: &str = "Ego follower of a CACC platoon with a single-particle-model battery \
     behind a BMS power loop, under acceleration (Delta_a) and current-sensor (Delta_I) attacks \
     and attacks on the communicated speed, the voltage sensor, the controller's parameters and \
     the V2V link (jammed, delayed, replayed), with motion, battery, link and controller \
     residuals and a defender adding u_RL";
/// Default experiment: the 600-s US06 cycle at the paper's 0.01-s step.
pub const DEFAULT_STOP_TIME: f64 = 600.0;
pub const DEFAULT_STEP: f64 = 0.01;

/// A value as written in the XML (shortest round-trip form).
pub fn real(v: f64) -> String {
    format!("{v:?}")
}

fn attr_value(v: &Variable, x: f64) -> String {
    match v.ty {
        Type::Real => real(x),
        Type::Integer => format!("{}", x as i64),
    }
}

/// Everything the interface consists of, as canonical text (the GUID's input).
fn interface_text() -> String {
    let mut s = format!("{MODEL_IDENTIFIER}\n");
    for v in &TABLE.vars {
        let (min, max) = v.range.map_or((f64::NAN, f64::NAN), |r| (r.min, r.max));
        s.push_str(&format!(
            "{}|{}|{}|{}|{}|{:?}|{:?}|{}|{:?}|{:?}|{}|{}|{:?}\n",
            v.name,
            v.vr,
            v.ty.name(),
            v.causality.name(),
            v.variability.name(),
            v.initial.name(),
            v.start.map(real),
            v.unit,
            min,
            max,
            v.description,
            v.codes.join(","),
            match v.access {
                Access::Output { depends_on, .. } => depends_on.join(","),
                _ => String::new(),
            }
        ));
    }
    for u in UNITS {
        s.push_str(&format!("unit {} {:?}\n", u.name, u.base));
    }
    for (c, _) in CATEGORIES {
        s.push_str(&format!("log {c}\n"));
    }
    s
}

/// FNV-1a, 128 bit.
fn fnv1a128(data: &[u8]) -> u128 {
    let mut h: u128 = 0x6c62_272e_07bb_0142_62b8_2175_6295_c58d;
    const PRIME: u128 = 0x0000_0000_0100_0000_0000_0000_0000_013b;
    for &b in data {
        h ^= b as u128;
        h = h.wrapping_mul(PRIME);
    }
    h
}

static GUID_BYTES: LazyLock<[u8; 16]> = LazyLock::new(|| fnv1a128(interface_text().as_bytes()).to_be_bytes());
static GUID: LazyLock<String> = LazyLock::new(|| format_guid(&*GUID_BYTES));

pub fn guid_bytes() -> [u8; 16] {
    *GUID_BYTES
}

/// The GUID, `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
pub fn guid() -> &'static str {
    &GUID
}

pub fn format_guid(b: &[u8]) -> String {
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    if hex.len() != 32 {
        return hex;
    }
    format!("{{{}-{}-{}-{}-{}}}", &hex[0..8], &hex[8..12], &hex[12..16], &hex[16..20], &hex[20..32])
}

struct Xml(Writer<Vec<u8>>);

impl Xml {
    fn ev(&mut self, e: Event<'_>) {
        // Writing into a Vec cannot fail.
        let _ = self.0.write_event(e);
    }
    fn start(&mut self, name: &str, attrs: &[(&str, String)]) {
        let e = element(name, attrs);
        self.ev(Event::Start(e));
    }
    fn empty(&mut self, name: &str, attrs: &[(&str, String)]) {
        let e = element(name, attrs);
        self.ev(Event::Empty(e));
    }
    fn end(&mut self, name: &str) {
        self.ev(Event::End(BytesEnd::new(name)));
    }
}

fn element<'a>(name: &'a str, attrs: &[(&str, String)]) -> BytesStart<'a> {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, v.as_str()));
    }
    e
}

/// The complete `modelDescription.xml`.
pub fn model_description() -> String {
    let t = &*TABLE;
    let mut x = Xml(Writer::new_with_indent(Vec::new(), b' ', 2));
    x.ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    x.start(
        "fmiModelDescription",
        &[
            ("fmiVersion", "2.0".into()),
            ("modelName", MODEL_NAME.into()),
            ("guid", guid().into()),
            ("description", DESCRIPTION.into()),
            ("version", env!("CARGO_PKG_VERSION").into()),
            ("license", env!("CARGO_PKG_LICENSE").into()),
            ("generationTool", concat!("caev-fmu ", env!("CARGO_PKG_VERSION")).into()),
            ("variableNamingConvention", "structured".into()),
            ("numberOfEventIndicators", "0".into()),
        ],
    );
    x.empty(
        "CoSimulation",
        &[
            ("modelIdentifier", MODEL_IDENTIFIER.into()),
            ("needsExecutionTool", "false".into()),
            ("canHandleVariableCommunicationStepSize", "true".into()),
            ("canInterpolateInputs", "false".into()),
            ("maxOutputDerivativeOrder", "0".into()),
            ("canRunAsynchronuously", "false".into()),
            ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
            ("canNotUseMemoryManagementFunctions", "true".into()),
            ("canGetAndSetFMUstate", "true".into()),
            ("canSerializeFMUstate", "true".into()),
            ("providesDirectionalDerivative", "false".into()),
        ],
    );
    x.start("UnitDefinitions", &[]);
    for u in UNITS {
        match u.base {
            Some(b) if b.iter().any(|e| *e != 0) => {
                x.start("Unit", &[("name", u.name.into())]);
                let names = ["kg", "m", "s", "A", "K", "mol"];
                let attrs: Vec<(&str, String)> =
                    names.iter().zip(b).filter(|(_, e)| *e != 0).map(|(n, e)| (*n, e.to_string())).collect();
                x.empty("BaseUnit", &attrs);
                x.end("Unit");
            }
            _ => x.empty("Unit", &[("name", u.name.into())]),
        }
    }
    x.end("UnitDefinitions");
    x.start("LogCategories", &[]);
    for (name, desc) in CATEGORIES {
        x.empty("Category", &[("name", name.into()), ("description", desc.into())]);
    }
    x.end("LogCategories");
    x.empty(
        "DefaultExperiment",
        &[("startTime", real(0.0)), ("stopTime", real(DEFAULT_STOP_TIME)), ("stepSize", real(DEFAULT_STEP))],
    );
    x.start("ModelVariables", &[]);
    for (k, v) in t.vars.iter().enumerate() {
        x.ev(Event::Comment(quick_xml::events::BytesText::new(&format!(" index {} ", k + 1))));
        let mut attrs = vec![
            ("name", v.name.to_string()),
            ("valueReference", v.vr.to_string()),
            ("description", v.description.to_string()),
            ("causality", v.causality.name().to_string()),
            ("variability", v.variability.name().to_string()),
        ];
        if let Some(i) = v.initial.name() {
            attrs.push(("initial", i.to_string()));
        }
        x.start("ScalarVariable", &attrs);
        let mut ty: Vec<(&str, String)> = Vec::new();
        if !v.unit.is_empty() && v.ty == Type::Real {
            ty.push(("unit", v.unit.to_string()));
        }
        if let Some(s) = v.start {
            ty.push(("start", attr_value(v, s)));
        }
        if let Some(r) = v.range {
            if r.min.is_finite() {
                ty.push(("min", attr_value(v, r.min)));
            }
            if r.max.is_finite() {
                ty.push(("max", attr_value(v, r.max)));
            }
        }
        x.empty(v.ty.name(), &ty);
        x.end("ScalarVariable");
    }
    x.end("ModelVariables");
    x.start("ModelStructure", &[]);
    x.start("Outputs", &[]);
    for v in t.outputs() {
        x.empty("Unknown", &unknown_attrs(v, false));
    }
    x.end("Outputs");
    x.start("InitialUnknowns", &[]);
    for v in t.outputs().filter(|v| v.initial == Initial::Calculated) {
        x.empty("Unknown", &unknown_attrs(v, true));
    }
    x.end("InitialUnknowns");
    x.end("ModelStructure");
    x.end("fmiModelDescription");
    let mut s = String::from_utf8_lossy(&x.0.into_inner()).into_owned();
    s.push('\n');
    s
}

/// `<Unknown>` of an output: its index and its dependencies — for `<Outputs>` the inputs it
/// depends on directly (given the state), for `<InitialUnknowns>` the parameters and inputs its
/// initial value depends on ([`initial_dependencies`](caev_core::model::dependencies::initial_dependencies)).
fn unknown_attrs(v: &Variable, initial: bool) -> Vec<(&'static str, String)> {
    let t = &*TABLE;
    let mut a = vec![("index", t.position(v.vr).unwrap_or(0).to_string())];
    let Access::Output { depends_on, .. } = v.access else { return a };
    let names = if initial {
        match caev_core::model::dependencies::initial_dependencies(v.name) {
            Some(n) => n,
            // Unclassified (a test forbids it): omit the attribute, "depends on every known".
            None => return a,
        }
    } else {
        depends_on
    };
    let mut deps: Vec<usize> = names
        .iter()
        .filter_map(|n| t.by_name(n))
        .filter(|d| initial || d.causality == Causality::Input)
        .filter_map(|d| t.position(d.vr))
        .collect();
    deps.sort_unstable();
    let deps: Vec<String> = deps.iter().map(|p| p.to_string()).collect();
    a.push(("dependencies", deps.join(" ")));
    a
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_is_a_hash_of_the_whole_interface() {
        let text = interface_text();
        for v in &TABLE.vars {
            assert!(text.contains(v.name), "{} missing from the GUID input", v.name);
        }
        // Any change of the text changes the hash (here: one start value, one unit).
        let a = fnv1a128(text.as_bytes());
        let b = fnv1a128(text.replacen("Some(\"0.6\")", "Some(\"0.7\")", 1).as_bytes());
        let c = fnv1a128(text.replacen("|m/s2|", "|m/s|", 1).as_bytes());
        assert!(a != b && a != c && b != c);
        let g = guid();
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_eq!(format_guid(&guid_bytes()), g);
        assert!(model_description().contains(&format!("guid=\"{g}\"")));
    }
}
