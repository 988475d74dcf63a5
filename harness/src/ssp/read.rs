//! Reading a `.ssd` text: the subset a fixed-step co-simulation of FMUs needs, everything
//! outside it that would change the meaning refused with an error naming the line and element.

use super::model::{Binding, Component, Connection, Connector, Kind, SspError, System, Type, Value};
use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::fmt::Write as _;

impl System {
    /// Read a `.ssd` text; `file` names it in messages.
    pub fn parse(text: &str, file: &str) -> Result<System, SspError> {
        Parser::new(text, file).run()
    }
}

fn line_of(text: &str, pos: usize) -> usize {
    1 + text.as_bytes()[..pos.min(text.len())].iter().filter(|&&b| b == b'\n').count()
}

/// Line numbers of increasing positions, counted incrementally (linear in the text).
struct Lines<'a> {
    text: &'a [u8],
    pos: usize,
    line: usize,
}

impl Lines<'_> {
    fn at(&mut self, pos: usize) -> usize {
        let pos = pos.min(self.text.len());
        if pos < self.pos {
            self.pos = 0;
            self.line = 1;
        }
        self.line += self.text[self.pos..pos].iter().filter(|&&b| b == b'\n').count();
        self.pos = pos;
        self.line
    }
}

struct Parser<'a> {
    text: &'a str,
    file: String,
    sys: System,
    /// Local names of the open elements.
    stack: Vec<String>,
    /// The parameter being read: (name, line).
    param: Option<(String, usize)>,
    saw_system: bool,
}

impl<'a> Parser<'a> {
    fn new(text: &'a str, file: &str) -> Self {
        Parser {
            text,
            file: file.to_string(),
            sys: System {
                name: String::new(),
                components: Vec::new(),
                connections: Vec::new(),
                start_time: 0.0,
                stop_time: None,
                step_size: None,
                file: file.to_string(),
            },
            stack: Vec::new(),
            param: None,
            saw_system: false,
        }
    }

    fn err(&self, line: usize, element: String, message: impl Into<String>) -> SspError {
        SspError { file: self.file.clone(), line, element, message: message.into() }
    }

    fn run(mut self) -> Result<System, SspError> {
        let mut reader = Reader::from_str(self.text);
        reader.config_mut().expand_empty_elements = true;
        let mut lines = Lines { text: self.text.as_bytes(), pos: 0, line: 1 };
        loop {
            let pos = reader.buffer_position() as usize;
            let ev = reader.read_event().map_err(|e| {
                let at = line_of(self.text, reader.error_position() as usize);
                self.err(at, "(XML)".into(), format!("not well-formed XML: {e}"))
            })?;
            // The start tag begins after any whitespace skipped since `pos`.
            let skipped = self.text[pos.min(self.text.len())..].len()
                - self.text[pos.min(self.text.len())..].trim_start().len();
            let line = lines.at(pos + skipped);
            match ev {
                Event::Start(e) => {
                    self.start(&e, line)?;
                    self.stack.push(String::from_utf8_lossy(e.local_name().as_ref()).into_owned());
                }
                Event::End(_) => {
                    let closed = self.stack.pop();
                    if closed.as_deref() == Some("Parameter") {
                        if let Some((name, line)) = self.param.take() {
                            return Err(self.err(
                                line,
                                format!("<ssv:Parameter name=\"{name}\">"),
                                "the parameter has no value element (ssv:Real, ssv:Integer or ssv:Boolean)",
                            ));
                        }
                    }
                }
                Event::Eof => break,
                _ => {}
            }
        }
        if !self.saw_system {
            return Err(self.err(1, "<ssd:SystemStructureDescription>".into(), "no <ssd:System> element"));
        }
        Ok(self.sys)
    }

    fn start(&mut self, e: &BytesStart, line: usize) -> Result<(), SspError> {
        let local = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let raw = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let mut attrs: Vec<(String, String)> = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|x| self.err(line, format!("<{raw}>"), format!("bad attribute: {x}")))?;
            let v = a
                .unescape_value()
                .map_err(|x| self.err(line, format!("<{raw}>"), format!("bad attribute value: {x}")))?;
            attrs.push((String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned(), v.into_owned()));
        }
        let shown = {
            let mut s = format!("<{raw}");
            for (k, v) in &attrs {
                if k != "xmlns" && !k.is_empty() {
                    let _ = write!(s, " {k}=\"{v}\"");
                }
            }
            s + ">"
        };
        let get = |k: &str| attrs.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone());
        let file = self.file.clone();
        let mk = |message: String| SspError { file: file.clone(), line, element: shown.clone(), message };
        let need = |k: &str| get(k).ok_or_else(|| mk(format!("missing attribute `{k}`")));
        let real = |k: &str, v: &str| -> Result<f64, SspError> {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| mk(format!("`{k}` = `{v}` is not a finite number")))
        };
        let parent = self.stack.last().map(String::as_str).unwrap_or("");
        match local.as_str() {
            "System" => {
                if self.saw_system {
                    return Err(self.err(
                        line,
                        shown,
                        "nested or second <ssd:System>: only one flat system of components is supported",
                    ));
                }
                self.saw_system = true;
                self.sys.name = get("name").unwrap_or_default();
            }
            "Component" => {
                let name = need("name")?;
                let source = need("source")?;
                if let Some(t) = get("type") {
                    if t != "application/x-fmu-sharedlibrary" {
                        return Err(self.err(
                            line,
                            shown,
                            format!("component type `{t}`: only FMUs (application/x-fmu-sharedlibrary) are supported"),
                        ));
                    }
                }
                self.sys.components.push(Component {
                    name,
                    source,
                    connectors: Vec::new(),
                    bindings: Vec::new(),
                    line,
                });
            }
            "Connector" if parent == "Connectors" => {
                let name = need("name")?;
                let kind_s = need("kind")?;
                let kind = Kind::parse(&kind_s).ok_or_else(|| {
                    self.err(
                        line,
                        shown.clone(),
                        format!(
                            "kind `{kind_s}` (allowed: input, output, parameter, calculatedParameter, inout)"
                        ),
                    )
                })?;
                let c = self.sys.components.last_mut().ok_or_else(|| SspError {
                    file: self.file.clone(),
                    line,
                    element: shown.clone(),
                    message: "connector outside a component (system-level connectors are not supported)"
                        .into(),
                })?;
                c.connectors.push(Connector { name, kind, ty: None, line });
            }
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" if parent == "Connector" => {
                let ty = Type::parse(&local).unwrap_or(Type::Real);
                if let Some(c) = self.sys.components.last_mut().and_then(|c| c.connectors.last_mut()) {
                    c.ty = Some(ty);
                }
            }
            "ParameterBinding" => {
                if let Some(src) = get("source") {
                    return Err(self.err(
                        line,
                        shown,
                        format!(
                            "external parameter file `{src}`: only inline ssd:ParameterValues are supported"
                        ),
                    ));
                }
                if self.sys.components.is_empty() || !self.stack.iter().any(|s| s == "Component") {
                    return Err(self.err(line, shown, "parameter binding outside a component"));
                }
            }
            "Parameter" if parent == "Parameters" => {
                self.param = Some((need("name")?, line));
            }
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" if parent == "Parameter" => {
                let Some((name, pline)) = self.param.take() else {
                    return Err(self.err(line, shown, "a second value element for one parameter"));
                };
                let v = need("value")?;
                let value = match local.as_str() {
                    "Real" => Value::Real(real("value", &v)?),
                    "Integer" => Value::Integer(v.trim().parse::<i64>().map_err(|_| {
                        self.err(line, shown.clone(), format!("`value` = `{v}` is not an integer"))
                    })?),
                    "Boolean" => Value::Boolean(match v.trim() {
                        "true" | "1" => true,
                        "false" | "0" => false,
                        _ => {
                            return Err(self.err(
                                line,
                                shown,
                                format!("`value` = `{v}` is not true or false"),
                            ))
                        }
                    }),
                    other => {
                        return Err(self.err(
                            line,
                            shown,
                            format!("ssv:{other} parameters are not supported (Real, Integer, Boolean)"),
                        ))
                    }
                };
                let c = self.sys.components.last_mut().ok_or_else(|| SspError {
                    file: self.file.clone(),
                    line,
                    element: shown.clone(),
                    message: "parameter outside a component".into(),
                })?;
                c.bindings.push(Binding { name, value, line: pline });
            }
            "Connection" => {
                self.sys.connections.push(Connection {
                    start_element: need("startElement")?,
                    start_connector: need("startConnector")?,
                    end_element: need("endElement")?,
                    end_connector: need("endConnector")?,
                    line,
                });
            }
            "DefaultExperiment" => {
                if let Some(v) = get("startTime") {
                    self.sys.start_time = real("startTime", &v)?;
                }
                if let Some(v) = get("stopTime") {
                    let s = real("stopTime", &v)?;
                    if s < self.sys.start_time {
                        return Err(self.err(line, shown, format!("stopTime = {s} is before startTime")));
                    }
                    self.sys.stop_time = Some(s);
                }
            }
            "FixedStepAlgorithm" => {
                let v = need("baseStepSize")?;
                let h = real("baseStepSize", &v)?;
                if h <= 0.0 {
                    return Err(self.err(line, shown, format!("baseStepSize = {h} must be > 0")));
                }
                self.sys.step_size = Some(h);
            }
            "SignalDictionaries" | "SignalDictionary" | "SignalDictionaryReference" => {
                return Err(self.err(line, shown, "signal dictionaries are not supported"));
            }
            _ => {}
        }
        Ok(())
    }
}
