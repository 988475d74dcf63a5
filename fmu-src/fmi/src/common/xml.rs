//! `modelDescription.xml`, generated from the variable table with quick-xml: the part both
//! versions share (the document's skeleton, units, log categories, default experiment, the
//! dependencies of the model structure, the identity) and the [`Dialect`] each version adds
//! (`fmi2::xml`, `fmi3::xml`: root attributes, interface element, type definitions, variable
//! elements and how the model structure refers to variables).
//!
//! The identity — FMI 2.0's `guid`, FMI 3.0's `instantiationToken`, the same string — is a
//! hash of the table's content, so any change of the interface changes it.

use super::logging::CATEGORIES;
use super::status::Version;
use super::units::{BASE_NAMES, UNITS};
use super::variables::{enumeration_types, Access, Causality, Initial, Type, Variable, TABLE};
use caev_core::enumeration::Table as EnumerationTable;
use quick_xml::events::{BytesDecl, BytesEnd, BytesStart, BytesText, Event};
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

/// A start, min or max value of `v` as its type writes it.
pub fn attr_value(v: &Variable, x: f64) -> String {
    match v.ty {
        Type::Real => real(x),
        Type::Boolean => (x != 0.0).to_string(),
        Type::Integer | Type::Enumeration => format!("{}", x as i64),
    }
}

/// Everything the interface consists of, as canonical text (the identity's input).
fn interface_text() -> String {
    let mut s = format!("{MODEL_IDENTIFIER}\n");
    for v in &TABLE.vars {
        let (min, max) = v.range.map_or((f64::NAN, f64::NAN), |r| (r.min, r.max));
        s.push_str(&format!(
            "{}|{}|{:?}|{}|{}|{:?}|{:?}|{}|{:?}|{:?}|{:?}|{}|{}|{:?}|{}\n",
            v.name,
            v.vr,
            v.ty,
            v.causality.name(),
            v.variability.name(),
            v.initial.name(),
            v.start.map(real),
            v.unit,
            v.display_unit,
            min,
            max,
            v.description,
            v.codes.join(","),
            v.enumeration.map(|t| t.type_name),
            match v.access {
                Access::Output { depends_on, .. } => depends_on.join(","),
                _ => String::new(),
            }
        ));
    }
    for t in enumeration_types() {
        for i in t.items {
            s.push_str(&format!("type {} {} {} {}\n", t.type_name, i.code, i.name, i.description));
        }
    }
    for u in UNITS {
        let display: Vec<String> =
            u.display.iter().map(|d| format!("{}:{:?}:{:?}", d.name, d.factor, d.offset)).collect();
        s.push_str(&format!("unit {} {:?} {}\n", u.name, u.base, display.join(",")));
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

/// The GUID (FMI 2.0) and instantiation token (FMI 3.0),
/// `{xxxxxxxx-xxxx-xxxx-xxxx-xxxxxxxxxxxx}`.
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

/// An XML document being written (indented by two spaces).
pub struct Xml(Writer<Vec<u8>>);

impl Xml {
    fn new() -> Xml {
        Xml(Writer::new_with_indent(Vec::new(), b' ', 2))
    }
    fn ev(&mut self, e: Event<'_>) {
        // Writing into a Vec cannot fail.
        let _ = self.0.write_event(e);
    }
    pub fn start(&mut self, name: &str, attrs: &[(&str, String)]) {
        let e = element(name, attrs);
        self.ev(Event::Start(e));
    }
    pub fn empty(&mut self, name: &str, attrs: &[(&str, String)]) {
        let e = element(name, attrs);
        self.ev(Event::Empty(e));
    }
    pub fn end(&mut self, name: &str) {
        self.ev(Event::End(BytesEnd::new(name)));
    }
    pub fn comment(&mut self, text: &str) {
        self.ev(Event::Comment(BytesText::new(text)));
    }
    fn finish(self) -> String {
        let mut s = String::from_utf8_lossy(&self.0.into_inner()).into_owned();
        s.push('\n');
        s
    }
}

fn element<'a>(name: &'a str, attrs: &[(&str, String)]) -> BytesStart<'a> {
    let mut e = BytesStart::new(name);
    for (k, v) in attrs {
        e.push_attribute((*k, v.as_str()));
    }
    e
}

/// What one FMI version's `modelDescription.xml` spells its own way.
pub trait Dialect {
    const VERSION: Version;
    /// The root element's attributes after `fmiVersion` and `modelName`.
    fn root_attributes(&self) -> Vec<(&'static str, String)>;
    /// `<CoSimulation …/>` with the capability flags.
    fn co_simulation(&self, x: &mut Xml);
    /// One enumeration type inside `<TypeDefinitions>`.
    fn enumeration_type(&self, x: &mut Xml, t: &EnumerationTable);
    /// One variable inside `<ModelVariables>`; `index` is its 1-based position.
    fn variable(&self, x: &mut Xml, v: &Variable, index: usize);
    /// One output in `<ModelStructure>` (`initial`: as an initial unknown) with the
    /// variables it depends on; `index` gives a variable's 1-based position among the declared
    /// ones.
    fn unknown(
        &self,
        x: &mut Xml,
        v: &Variable,
        deps: Option<&[&Variable]>,
        initial: bool,
        index: &dyn Fn(&Variable) -> usize,
    );
    /// The model structure's elements: `Outputs`/`InitialUnknowns` containers in FMI 2.0, none
    /// in FMI 3.0 (`None`).
    fn structure_groups(&self) -> Option<[&'static str; 2]>;
    /// Anything the dialect adds between `<DefaultExperiment>` and `<ModelVariables>`.
    fn before_variables(&self, _x: &mut Xml) {}
}

/// "Defender mode" from the core's "defender mode" (a type's description).
pub fn capitalized(s: &str) -> String {
    let mut c = s.chars();
    c.next().map(|f| f.to_uppercase().chain(c).collect()).unwrap_or_default()
}

/// The attributes every variable element has, in both versions.
pub fn variable_attributes(v: &Variable) -> Vec<(&'static str, String)> {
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
    attrs
}

/// The typed attributes of a variable in `version`'s dialect: unit and display unit (Real),
/// declared type (an FMI 3.0 Enumeration), start, and min/max where finite (not for Boolean
/// and FMI 3.0 Enumeration variables, whose values the type bounds; FMI 2.0 declares
/// enumerations as Integer, with their codes' range).
pub fn type_attributes(v: &Variable, version: Version) -> Vec<(&'static str, String)> {
    let mut ty: Vec<(&str, String)> = Vec::new();
    if let Some(t) = v.enumeration.filter(|_| version == Version::Fmi3) {
        ty.push(("declaredType", t.type_name.to_string()));
    }
    if !v.unit.is_empty() && v.ty == Type::Real {
        ty.push(("unit", v.unit.to_string()));
        if let Some(d) = v.display_unit {
            ty.push(("displayUnit", d.to_string()));
        }
    }
    if let Some(s) = v.start {
        ty.push(("start", attr_value(v, s)));
    }
    if let Some(r) =
        v.range.filter(|_| matches!(v.ty.name(version), "Real" | "Float64" | "Integer" | "Int32"))
    {
        if r.min.is_finite() {
            ty.push(("min", attr_value(v, r.min)));
        }
        if r.max.is_finite() {
            ty.push(("max", attr_value(v, r.max)));
        }
    }
    ty
}

/// What an output depends on: as an output, the inputs it depends on directly (given the
/// state); as an initial unknown, the parameters and inputs its initial value depends on
/// ([`initial_dependencies`](caev_core::model::dependencies::initial_dependencies); `None`
/// where the core does not classify the signal, which a test forbids: "depends on every
/// known"). In table order.
pub fn dependencies(v: &Variable, initial: bool) -> Option<Vec<&'static Variable>> {
    let Access::Output { depends_on, .. } = v.access else { return Some(Vec::new()) };
    let names =
        if initial { caev_core::model::dependencies::initial_dependencies(v.name)? } else { depends_on };
    let t = &*TABLE;
    let mut deps: Vec<&'static Variable> = names
        .iter()
        .filter_map(|n| t.by_name(n))
        .filter(|d| initial || d.causality == Causality::Input)
        .collect();
    deps.sort_unstable_by_key(|d| t.position(d.vr));
    Some(deps)
}

/// The complete `modelDescription.xml` of `dialect`.
pub fn document<D: Dialect>(dialect: &D) -> String {
    let t = &*TABLE;
    let mut x = Xml::new();
    x.ev(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)));
    let mut root = vec![("fmiVersion", D::VERSION.text().to_string()), ("modelName", MODEL_NAME.to_string())];
    root.extend(dialect.root_attributes());
    x.start("fmiModelDescription", &root);
    dialect.co_simulation(&mut x);
    unit_definitions(&mut x);
    let types = enumeration_types();
    if !types.is_empty() {
        x.start("TypeDefinitions", &[]);
        for ty in types {
            dialect.enumeration_type(&mut x, ty);
        }
        x.end("TypeDefinitions");
    }
    x.start("LogCategories", &[]);
    for (name, desc) in CATEGORIES {
        x.empty("Category", &[("name", name.into()), ("description", desc.into())]);
    }
    x.end("LogCategories");
    x.empty(
        "DefaultExperiment",
        &[("startTime", real(0.0)), ("stopTime", real(DEFAULT_STOP_TIME)), ("stepSize", real(DEFAULT_STEP))],
    );
    dialect.before_variables(&mut x);
    let declared: Vec<&Variable> = t.vars.iter().filter(|v| v.declared_in(D::VERSION)).collect();
    x.start("ModelVariables", &[]);
    for (k, v) in declared.iter().enumerate() {
        dialect.variable(&mut x, v, k + 1);
    }
    x.end("ModelVariables");
    let index = |v: &Variable| declared.iter().position(|d| d.vr == v.vr).map_or(0, |k| k + 1);
    x.start("ModelStructure", &[]);
    let groups = dialect.structure_groups();
    for (g, initial) in [(0, false), (1, true)] {
        if let Some(names) = groups {
            x.start(names[g], &[]);
        }
        for v in t.outputs().filter(|v| !initial || v.initial == Initial::Calculated) {
            let deps = dependencies(v, initial);
            dialect.unknown(&mut x, v, deps.as_deref(), initial, &index);
        }
        if let Some(names) = groups {
            x.end(names[g]);
        }
    }
    x.end("ModelStructure");
    x.end("fmiModelDescription");
    x.finish()
}

/// `<UnitDefinitions>`: the same elements in both versions.
fn unit_definitions(x: &mut Xml) {
    x.start("UnitDefinitions", &[]);
    for u in UNITS {
        let base: Vec<(&str, String)> = u
            .base
            .map(|b| {
                BASE_NAMES.iter().zip(b).filter(|(_, e)| *e != 0).map(|(n, e)| (*n, e.to_string())).collect()
            })
            .unwrap_or_default();
        if base.is_empty() && u.display.is_empty() {
            x.empty("Unit", &[("name", u.name.into())]);
            continue;
        }
        x.start("Unit", &[("name", u.name.into())]);
        if !base.is_empty() {
            x.empty("BaseUnit", &base);
        }
        for d in u.display {
            let mut attrs = vec![("name", d.name.to_string()), ("factor", real(d.factor))];
            if d.offset != 0.0 {
                attrs.push(("offset", real(d.offset)));
            }
            x.empty("DisplayUnit", &attrs);
        }
        x.end("Unit");
    }
    x.end("UnitDefinitions");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_identity_is_a_hash_of_the_whole_interface() {
        let text = interface_text();
        for v in &TABLE.vars {
            assert!(text.contains(v.name), "{} missing from the identity's input", v.name);
        }
        // Any change of the text changes the hash (here: one start value, one unit).
        let a = fnv1a128(text.as_bytes());
        let b = fnv1a128(text.replacen("Some(\"0.6\")", "Some(\"0.7\")", 1).as_bytes());
        let c = fnv1a128(text.replacen("|m/s2|", "|m/s|", 1).as_bytes());
        assert!(a != b && a != c && b != c);
        assert!(text.contains("type DefenderMode 3 ppo "), "enumeration items are part of it");
        let g = guid();
        assert_eq!(g.len(), 38);
        assert!(g.starts_with('{') && g.ends_with('}'));
        assert_eq!(format_guid(&guid_bytes()), g);
        assert!(crate::fmi2::xml::model_description().contains(&format!("guid=\"{g}\"")));
        assert!(crate::fmi3::xml::model_description().contains(&format!("instantiationToken=\"{g}\"")));
    }
}
