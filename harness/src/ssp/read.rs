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
        let el = Element::read(e, line, &self.file)?;
        let parent = self.stack.last().map(String::as_str).unwrap_or("");
        match el.local.as_str() {
            "System" => {
                if self.saw_system {
                    return Err(el.err(
                        "nested or second <ssd:System>: only one flat system of components is supported",
                    ));
                }
                self.saw_system = true;
                self.sys.name = el.get("name").unwrap_or_default();
            }
            "Component" => self.component(&el)?,
            "Connector" if parent == "Connectors" => self.connector(&el)?,
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" if parent == "Connector" => {
                let ty = Type::parse(&el.local).unwrap_or(Type::Real);
                if let Some(c) = self.sys.components.last_mut().and_then(|c| c.connectors.last_mut()) {
                    c.ty = Some(ty);
                }
            }
            "ParameterBinding" => {
                if let Some(src) = el.get("source") {
                    return Err(el.err(format!(
                        "external parameter file `{src}`: only inline ssd:ParameterValues are supported"
                    )));
                }
                if self.sys.components.is_empty() || !self.stack.iter().any(|s| s == "Component") {
                    return Err(el.err("parameter binding outside a component"));
                }
            }
            "Parameter" if parent == "Parameters" => {
                self.param = Some((el.need("name")?, line));
            }
            "Real" | "Integer" | "Boolean" | "String" | "Enumeration" if parent == "Parameter" => {
                self.parameter_value(&el)?
            }
            "Connection" => {
                self.sys.connections.push(Connection {
                    start_element: el.need("startElement")?,
                    start_connector: el.need("startConnector")?,
                    end_element: el.need("endElement")?,
                    end_connector: el.need("endConnector")?,
                    line,
                });
            }
            "DefaultExperiment" => self.experiment(&el)?,
            "FixedStepAlgorithm" => {
                let h = el.real("baseStepSize", &el.need("baseStepSize")?)?;
                if h <= 0.0 {
                    return Err(el.err(format!("baseStepSize = {h} must be > 0")));
                }
                self.sys.step_size = Some(h);
            }
            "SignalDictionaries" | "SignalDictionary" | "SignalDictionaryReference" => {
                return Err(el.err("signal dictionaries are not supported"));
            }
            _ => {}
        }
        Ok(())
    }

    /// `<ssd:Component name source [type]>`: an FMU instance.
    fn component(&mut self, el: &Element) -> Result<(), SspError> {
        let name = el.need("name")?;
        let source = el.need("source")?;
        if let Some(t) = el.get("type") {
            if t != "application/x-fmu-sharedlibrary" {
                return Err(el.err(format!(
                    "component type `{t}`: only FMUs (application/x-fmu-sharedlibrary) are supported"
                )));
            }
        }
        self.sys.components.push(Component {
            name,
            source,
            connectors: Vec::new(),
            bindings: Vec::new(),
            line: el.line,
        });
        Ok(())
    }

    /// `<ssd:Connector name kind>` of the current component (its type element follows).
    fn connector(&mut self, el: &Element) -> Result<(), SspError> {
        let name = el.need("name")?;
        let kind_s = el.need("kind")?;
        let kind = Kind::parse(&kind_s).ok_or_else(|| {
            el.err(format!("kind `{kind_s}` (allowed: input, output, parameter, calculatedParameter, inout)"))
        })?;
        let c = self.sys.components.last_mut().ok_or_else(|| {
            el.err("connector outside a component (system-level connectors are not supported)")
        })?;
        c.connectors.push(Connector { name, kind, ty: None, line: el.line });
        Ok(())
    }

    /// The value element (`ssv:Real value=…` and its siblings) of the open `ssv:Parameter`.
    fn parameter_value(&mut self, el: &Element) -> Result<(), SspError> {
        let Some((name, pline)) = self.param.take() else {
            return Err(el.err("a second value element for one parameter"));
        };
        let v = el.need("value")?;
        let value = match el.local.as_str() {
            "Real" => Value::Real(el.real("value", &v)?),
            "Integer" => Value::Integer(
                v.trim().parse::<i64>().map_err(|_| el.err(format!("`value` = `{v}` is not an integer")))?,
            ),
            "Boolean" => Value::Boolean(match v.trim() {
                "true" | "1" => true,
                "false" | "0" => false,
                _ => return Err(el.err(format!("`value` = `{v}` is not true or false"))),
            }),
            other => {
                return Err(
                    el.err(format!("ssv:{other} parameters are not supported (Real, Integer, Boolean)"))
                )
            }
        };
        let c = self.sys.components.last_mut().ok_or_else(|| el.err("parameter outside a component"))?;
        c.bindings.push(Binding { name, value, line: pline });
        Ok(())
    }

    /// `<ssd:DefaultExperiment startTime stopTime>`.
    fn experiment(&mut self, el: &Element) -> Result<(), SspError> {
        if let Some(v) = el.get("startTime") {
            self.sys.start_time = el.real("startTime", &v)?;
        }
        if let Some(v) = el.get("stopTime") {
            let s = el.real("stopTime", &v)?;
            if s < self.sys.start_time {
                return Err(el.err(format!("stopTime = {s} is before startTime")));
            }
            self.sys.stop_time = Some(s);
        }
        Ok(())
    }
}

/// A start tag as read: its local name, line, attributes and how messages show it.
struct Element {
    local: String,
    line: usize,
    file: String,
    attrs: Vec<(String, String)>,
    /// The tag as written (without namespace declarations), for messages.
    shown: String,
}

impl Element {
    fn read(e: &BytesStart, line: usize, file: &str) -> Result<Element, SspError> {
        let local = String::from_utf8_lossy(e.local_name().as_ref()).into_owned();
        let raw = String::from_utf8_lossy(e.name().as_ref()).into_owned();
        let fail =
            |message: String| SspError { file: file.to_string(), line, element: format!("<{raw}>"), message };
        let mut attrs: Vec<(String, String)> = Vec::new();
        for a in e.attributes() {
            let a = a.map_err(|x| fail(format!("bad attribute: {x}")))?;
            let v = a.unescape_value().map_err(|x| fail(format!("bad attribute value: {x}")))?;
            attrs.push((String::from_utf8_lossy(a.key.local_name().as_ref()).into_owned(), v.into_owned()));
        }
        let mut shown = format!("<{raw}");
        for (k, v) in &attrs {
            if k != "xmlns" && !k.is_empty() {
                let _ = write!(shown, " {k}=\"{v}\"");
            }
        }
        shown += ">";
        Ok(Element { local, line, file: file.to_string(), attrs, shown })
    }

    fn err(&self, message: impl Into<String>) -> SspError {
        SspError {
            file: self.file.clone(),
            line: self.line,
            element: self.shown.clone(),
            message: message.into(),
        }
    }

    fn get(&self, k: &str) -> Option<String> {
        self.attrs.iter().find(|(n, _)| n == k).map(|(_, v)| v.clone())
    }

    fn need(&self, k: &str) -> Result<String, SspError> {
        self.get(k).ok_or_else(|| self.err(format!("missing attribute `{k}`")))
    }

    fn real(&self, k: &str, v: &str) -> Result<f64, SspError> {
        v.trim()
            .parse::<f64>()
            .ok()
            .filter(|x| x.is_finite())
            .ok_or_else(|| self.err(format!("`{k}` = `{v}` is not a finite number")))
    }
}
