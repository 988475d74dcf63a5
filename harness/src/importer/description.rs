//! What the importer reads from `modelDescription.xml` (FMI 2.0 schema: `fmiModelDescription`,
//! `CoSimulation`, `ModelVariables/ScalarVariable` with one type element each).

use std::collections::HashMap;

/// The type of a scalar variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum VarType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

/// One scalar variable of the model description.
#[derive(Debug, Clone)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub kind: VarType,
    pub causality: Causality,
    pub start: Option<f64>,
}

/// The causality of a scalar variable (FMI 2.0 `causality`; `local` when absent).
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    #[default]
    Local,
    Independent,
}

impl Causality {
    fn parse(s: &str) -> Option<Causality> {
        Some(match s {
            "parameter" => Causality::Parameter,
            "calculatedParameter" => Causality::CalculatedParameter,
            "input" => Causality::Input,
            "output" => Causality::Output,
            "local" => Causality::Local,
            "independent" => Causality::Independent,
            _ => return None,
        })
    }
}

/// What the importer needs from `modelDescription.xml`.
pub(super) struct Description {
    pub version: String,
    pub guid: String,
    pub cs_identifier: Option<String>,
    pub variables: Vec<Variable>,
}

fn attributes(e: &quick_xml::events::BytesStart<'_>) -> Result<HashMap<String, String>, String> {
    let mut out = HashMap::new();
    for a in e.attributes() {
        let a = a.map_err(|err| err.to_string())?;
        let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
        let value = a.unescape_value().map_err(|err| format!("attribute `{key}`: {err}"))?;
        out.insert(key, value.into_owned());
    }
    Ok(out)
}

/// Read the model description (FMI 2.0 schema: `fmiModelDescription`, `CoSimulation`,
/// `ModelVariables/ScalarVariable` with one type element each).
pub(super) fn parse_description(xml: &str) -> Result<Description, String> {
    use quick_xml::events::Event;
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut d =
        Description { version: String::new(), guid: String::new(), cs_identifier: None, variables: vec![] };
    let mut root_seen = false;
    // The scalar variable whose type element is awaited.
    let mut open: Option<Variable> = None;
    loop {
        let pos = reader.buffer_position();
        let ev = reader.read_event().map_err(|e| format!("XML error at byte {pos}: {e}"))?;
        let (e, empty) = match &ev {
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) if e.local_name().as_ref() == b"ScalarVariable" => {
                if let Some(v) = open.take() {
                    return Err(format!("variable `{}` has no type element (Real, Integer, …)", v.name));
                }
                continue;
            }
            Event::Eof => break,
            _ => continue,
        };
        let tag = e.local_name().as_ref().to_vec();
        let at = attributes(e)?;
        match tag.as_slice() {
            b"fmiModelDescription" => {
                root_seen = true;
                d.version = at.get("fmiVersion").cloned().unwrap_or_else(|| "(none)".into());
                d.guid = at.get("guid").cloned().unwrap_or_default();
            }
            b"CoSimulation" => {
                let id = at.get("modelIdentifier").ok_or("CoSimulation has no modelIdentifier")?;
                d.cs_identifier = Some(id.clone());
            }
            b"ScalarVariable" => {
                let v = scalar_variable(&at)?;
                if empty {
                    return Err(format!("variable `{}` has no type element (Real, Integer, …)", v.name));
                }
                open = Some(v);
            }
            b"Real" | b"Integer" | b"Boolean" | b"String" | b"Enumeration" => {
                if let Some(mut v) = open.take() {
                    type_element(&mut v, &tag, &at)?;
                    d.variables.push(v);
                }
            }
            _ => {}
        }
    }
    if !root_seen {
        return Err("no fmiModelDescription element".into());
    }
    Ok(d)
}

/// A `ScalarVariable`'s name, value reference and causality (its type comes with the type
/// element).
fn scalar_variable(at: &HashMap<String, String>) -> Result<Variable, String> {
    let name = at.get("name").ok_or("a ScalarVariable has no name")?.clone();
    let vr = at
        .get("valueReference")
        .and_then(|s| s.trim().parse::<u32>().ok())
        .ok_or_else(|| format!("variable `{name}`: valueReference missing or not an unsigned integer"))?;
    let causality = match at.get("causality") {
        None => Causality::Local,
        Some(c) => {
            Causality::parse(c).ok_or_else(|| format!("variable `{name}`: unknown causality `{c}`"))?
        }
    };
    Ok(Variable { name, value_reference: vr, kind: VarType::Real, causality, start: None })
}

/// The type element (`Real`, `Integer`, …) of variable `v`: its type and start value.
fn type_element(v: &mut Variable, tag: &[u8], at: &HashMap<String, String>) -> Result<(), String> {
    v.kind = match tag {
        b"Real" => VarType::Real,
        b"Integer" => VarType::Integer,
        b"Boolean" => VarType::Boolean,
        b"String" => VarType::String,
        _ => VarType::Enumeration,
    };
    v.start = match (v.kind, at.get("start")) {
        (_, None) | (VarType::String, _) => None,
        (VarType::Boolean, Some(s)) => match s.trim() {
            "true" | "1" => Some(1.0),
            "false" | "0" => Some(0.0),
            other => return Err(format!("variable `{}`: start `{other}` is not a boolean", v.name)),
        },
        (_, Some(s)) => Some(
            s.trim()
                .parse::<f64>()
                .map_err(|_| format!("variable `{}`: start `{s}` is not a number", v.name))?,
        ),
    };
    Ok(())
}
