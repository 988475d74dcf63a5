//! SSP 1.0 (System Structure and Parameterization) packages: the `.ssd` system description's
//! data model, its writer and reader, the structural checks that need no FMU, and the `.ssp`
//! zip (`SystemStructure.ssd` at the root, FMUs under `resources/`).
//!
//! Every error names the file, the line and the `.ssd` element it is about, e.g.
//! `SystemStructure.ssd:41: <ssd:Connection startElement="follower1" startConnector="w"
//! endElement="follower9" endConnector="leader.w_c">: unknown instance `follower9``.
//!
//! The subset read is the one a fixed-step co-simulation of FMUs needs: one `ssd:System` of
//! `ssd:Component`s (no nested systems), their `ssd:Connectors`, inline
//! `ssd:ParameterBindings`, `ssd:Connections`, `ssd:DefaultExperiment` and OSP's
//! `osp:FixedStepAlgorithm baseStepSize` annotation (what libcosim reads for the step).
//! Anything outside it that would change the meaning (an external `.ssv` file, a nested
//! system, a signal dictionary) is refused with an error, never ignored.

pub mod master;

use quick_xml::events::{BytesStart, Event};
use quick_xml::Reader;
use std::collections::{HashMap, HashSet};
use std::fmt::Write as _;
use std::io::{Read, Write};
use std::path::Path;
use thiserror::Error;

/// The name of every inline parameter set written: Ecos applies the sets of one name
/// (`init(parameter_set=…)`), libcosim applies all of them.
pub const PARAMETER_SET: &str = "platoon";
/// The name of the system description inside a package.
pub const SSD_NAME: &str = "SystemStructure.ssd";
const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

/// A problem with a system description or package, located at an element of the `.ssd`.
#[derive(Debug, Error)]
#[error("{file}:{line}: {element}: {message}")]
pub struct SspError {
    pub file: String,
    /// 1-based line of the element's start tag (0: the package itself).
    pub line: usize,
    /// The element as written, e.g. `<ssd:Component name="follower2" …>`.
    pub element: String,
    pub message: String,
}

/// A connector's `kind` (SSP 1.0 §5.3.4).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    Input,
    Output,
    Parameter,
    CalculatedParameter,
    Inout,
}

impl Kind {
    pub fn name(self) -> &'static str {
        match self {
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::Parameter => "parameter",
            Kind::CalculatedParameter => "calculatedParameter",
            Kind::Inout => "inout",
        }
    }
    fn parse(s: &str) -> Option<Kind> {
        [Kind::Input, Kind::Output, Kind::Parameter, Kind::CalculatedParameter, Kind::Inout]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

/// A connector's or parameter's type element (`ssc:Real`, `ssv:Integer`, …).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

impl Type {
    pub fn name(self) -> &'static str {
        match self {
            Type::Real => "Real",
            Type::Integer => "Integer",
            Type::Boolean => "Boolean",
            Type::String => "String",
            Type::Enumeration => "Enumeration",
        }
    }
    fn parse(s: &str) -> Option<Type> {
        [Type::Real, Type::Integer, Type::Boolean, Type::String, Type::Enumeration]
            .into_iter()
            .find(|k| k.name() == s)
    }
}

/// One `ssd:Connector` of a component.
#[derive(Debug, Clone, PartialEq)]
pub struct Connector {
    pub name: String,
    pub kind: Kind,
    /// None until the type element is read; a connector without one is an error.
    pub ty: Option<Type>,
    pub line: usize,
}

/// A bound value (`ssv:Real value=…` and its siblings).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i64),
    Boolean(bool),
}

impl Value {
    pub fn ty(self) -> Type {
        match self {
            Value::Real(_) => Type::Real,
            Value::Integer(_) => Type::Integer,
            Value::Boolean(_) => Type::Boolean,
        }
    }
    /// The value as the importer's setters take it.
    pub fn as_f64(self) -> f64 {
        match self {
            Value::Real(x) => x,
            Value::Integer(i) => i as f64,
            Value::Boolean(b) => f64::from(u8::from(b)),
        }
    }
    fn text(self) -> String {
        match self {
            // `{:?}` prints the shortest string that reads back to the same f64.
            Value::Real(x) => format!("{x:?}"),
            Value::Integer(i) => i.to_string(),
            Value::Boolean(b) => b.to_string(),
        }
    }
}

/// One `ssv:Parameter` of an inline parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct Binding {
    pub name: String,
    pub value: Value,
    pub line: usize,
}

/// One `ssd:Component`: an FMU instance.
#[derive(Debug, Clone, PartialEq)]
pub struct Component {
    pub name: String,
    /// Path of the FMU inside the package, e.g. `resources/SecureCaev.fmu`.
    pub source: String,
    pub connectors: Vec<Connector>,
    pub bindings: Vec<Binding>,
    pub line: usize,
}

/// One `ssd:Connection`, output `start` → input `end`.
#[derive(Debug, Clone, PartialEq)]
pub struct Connection {
    pub start_element: String,
    pub start_connector: String,
    pub end_element: String,
    pub end_connector: String,
    pub line: usize,
}

/// A system description.
#[derive(Debug, Clone, PartialEq)]
pub struct System {
    pub name: String,
    pub components: Vec<Component>,
    pub connections: Vec<Connection>,
    /// `ssd:DefaultExperiment startTime`.
    pub start_time: f64,
    /// `ssd:DefaultExperiment stopTime`.
    pub stop_time: Option<f64>,
    /// OSP `FixedStepAlgorithm baseStepSize` [s].
    pub step_size: Option<f64>,
    /// The file the description came from (used in messages).
    pub file: String,
}

impl Component {
    pub fn describe(&self) -> String {
        format!("<ssd:Component name=\"{}\" source=\"{}\">", self.name, self.source)
    }
    pub fn connector(&self, name: &str) -> Option<&Connector> {
        self.connectors.iter().find(|c| c.name == name)
    }
}

impl Connector {
    pub fn describe(&self, component: &str) -> String {
        format!(
            "<ssd:Connector name=\"{}\" kind=\"{}\"> of component `{component}`",
            self.name,
            self.kind.name()
        )
    }
}

impl Binding {
    pub fn describe(&self, component: &str) -> String {
        format!(
            "<ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/> of component `{component}`",
            self.name,
            self.value.ty().name(),
            self.value.text()
        )
    }
}

impl Connection {
    pub fn describe(&self) -> String {
        format!(
            "<ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\">",
            self.start_element, self.start_connector, self.end_element, self.end_connector
        )
    }
}

impl System {
    /// An error at `line` about `element`.
    pub fn error(&self, line: usize, element: String, message: impl Into<String>) -> SspError {
        SspError { file: self.file.clone(), line, element, message: message.into() }
    }

    pub fn component(&self, name: &str) -> Option<&Component> {
        self.components.iter().find(|c| c.name == name)
    }

    /// The structural checks that need no FMU: unique names, connections between declared
    /// connectors of existing components, output → input, equal types, one source per input,
    /// and no cycle (the master initialises the components in the connections' topological
    /// order). Returns that order (indices into `components`).
    pub fn check(&self) -> Result<Vec<usize>, SspError> {
        let mut index = HashMap::new();
        for (k, c) in self.components.iter().enumerate() {
            if c.name.is_empty() {
                return Err(self.error(c.line, c.describe(), "empty component name"));
            }
            if index.insert(c.name.as_str(), k).is_some() {
                return Err(self.error(
                    c.line,
                    c.describe(),
                    format!("duplicate component name `{}`", c.name),
                ));
            }
            let mut seen = HashSet::new();
            for con in &c.connectors {
                if !seen.insert(con.name.as_str()) {
                    return Err(self.error(con.line, con.describe(&c.name), "duplicate connector name"));
                }
                if con.ty.is_none() {
                    return Err(self.error(
                        con.line,
                        con.describe(&c.name),
                        "the connector has no type element (ssc:Real, ssc:Integer, ssc:Boolean, ssc:String)",
                    ));
                }
            }
            let mut seen = HashSet::new();
            for b in &c.bindings {
                if !seen.insert(b.name.as_str()) {
                    return Err(self.error(b.line, b.describe(&c.name), "the parameter is bound twice"));
                }
            }
        }
        let mut driven: HashMap<(&str, &str), &Connection> = HashMap::new();
        let mut edges: Vec<Vec<(usize, &Connection)>> = vec![Vec::new(); self.components.len()];
        for con in &self.connections {
            let el = || con.describe();
            let s = *index.get(con.start_element.as_str()).ok_or_else(|| {
                self.error(con.line, el(), format!("unknown instance `{}` (startElement)", con.start_element))
            })?;
            let e = *index.get(con.end_element.as_str()).ok_or_else(|| {
                self.error(con.line, el(), format!("unknown instance `{}` (endElement)", con.end_element))
            })?;
            let sc = self.components[s].connector(&con.start_connector).ok_or_else(|| {
                self.error(
                    con.line,
                    el(),
                    format!(
                        "component `{}` declares no connector `{}`",
                        con.start_element, con.start_connector
                    ),
                )
            })?;
            let ec = self.components[e].connector(&con.end_connector).ok_or_else(|| {
                self.error(
                    con.line,
                    el(),
                    format!("component `{}` declares no connector `{}`", con.end_element, con.end_connector),
                )
            })?;
            if !matches!(sc.kind, Kind::Output | Kind::Inout | Kind::CalculatedParameter) {
                return Err(self.error(
                    con.line,
                    el(),
                    format!(
                        "causality mismatch: the start connector `{}.{}` is an {} (a connection starts at an output)",
                        con.start_element,
                        con.start_connector,
                        sc.kind.name()
                    ),
                ));
            }
            if !matches!(ec.kind, Kind::Input | Kind::Inout) {
                return Err(self.error(
                    con.line,
                    el(),
                    format!(
                        "causality mismatch: the end connector `{}.{}` is a {} (a connection ends at an input)",
                        con.end_element,
                        con.end_connector,
                        ec.kind.name()
                    ),
                ));
            }
            if sc.ty != ec.ty {
                return Err(self.error(
                    con.line,
                    el(),
                    format!(
                        "type mismatch: `{}.{}` is {} but `{}.{}` is {}",
                        con.start_element,
                        con.start_connector,
                        sc.ty.map_or("untyped", Type::name),
                        con.end_element,
                        con.end_connector,
                        ec.ty.map_or("untyped", Type::name)
                    ),
                ));
            }
            if let Some(prev) = driven.insert((con.end_element.as_str(), con.end_connector.as_str()), con) {
                return Err(self.error(
                    con.line,
                    el(),
                    format!(
                        "input `{}.{}` is already driven by {} (line {})",
                        con.end_element,
                        con.end_connector,
                        prev.describe(),
                        prev.line
                    ),
                ));
            }
            edges[s].push((e, con));
        }
        self.topological_order(&edges)
    }

    /// Depth-first topological sort; a back edge is a cycle, reported with its connections.
    fn topological_order(&self, edges: &[Vec<(usize, &Connection)>]) -> Result<Vec<usize>, SspError> {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        let n = self.components.len();
        let mut mark = vec![Mark::New; n];
        let mut order = Vec::with_capacity(n);
        // Iterative DFS: (node, next edge, edge that led here).
        for root in 0..n {
            if mark[root] != Mark::New {
                continue;
            }
            let mut stack: Vec<(usize, usize, Option<&Connection>)> = vec![(root, 0, None)];
            mark[root] = Mark::Open;
            while let Some(top) = stack.last_mut() {
                let (v, k) = (top.0, top.1);
                if k < edges[v].len() {
                    top.1 += 1;
                    let (w, con) = edges[v][k];
                    match mark[w] {
                        Mark::New => {
                            mark[w] = Mark::Open;
                            stack.push((w, 0, Some(con)));
                        }
                        Mark::Open => {
                            // The cycle: the path from w's frame to the top, closed by `con`.
                            let from = stack.iter().position(|f| f.0 == w).unwrap_or(0);
                            let mut path: Vec<&Connection> =
                                stack[from + 1..].iter().filter_map(|f| f.2).collect();
                            path.push(con);
                            let mut names = vec![self.components[w].name.clone()];
                            for c in &path {
                                names.push(c.end_element.clone());
                            }
                            let lines: Vec<String> = path.iter().map(|c| c.line.to_string()).collect();
                            return Err(self.error(
                                con.line,
                                con.describe(),
                                format!(
                                    "the connections form a cycle {} (connections on lines {}); the master \
                                     initialises components in the connections' order, which a cycle does not have",
                                    names.join(" → "),
                                    lines.join(", ")
                                ),
                            ));
                        }
                        Mark::Done => {}
                    }
                } else {
                    mark[v] = Mark::Done;
                    order.push(v);
                    stack.pop();
                }
            }
        }
        order.reverse();
        Ok(order)
    }

    /// The `.ssd` text.
    pub fn to_xml(&self) -> String {
        let mut s = String::new();
        let esc = |x: &str| quick_xml::escape::escape(x).into_owned();
        // Writing into a String cannot fail.
        let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
        let _ = writeln!(
            s,
            "<ssd:SystemStructureDescription xmlns:ssd=\"{NS_SSD}\" xmlns:ssc=\"{NS_SSC}\" xmlns:ssv=\"{NS_SSV}\" \
             xmlns:osp=\"{NS_OSP}\" version=\"1.0\" name=\"{}\" generationTool=\"caev platoon\">",
            esc(&self.name)
        );
        let _ = writeln!(s, "  <ssd:System name=\"{}\">", esc(&self.name));
        let _ = writeln!(s, "    <ssd:Elements>");
        for c in &self.components {
            let _ = writeln!(
                s,
                "      <ssd:Component name=\"{}\" type=\"application/x-fmu-sharedlibrary\" source=\"{}\">",
                esc(&c.name),
                esc(&c.source)
            );
            if !c.connectors.is_empty() {
                let _ = writeln!(s, "        <ssd:Connectors>");
                for k in &c.connectors {
                    let _ = writeln!(
                        s,
                        "          <ssd:Connector name=\"{}\" kind=\"{}\"><ssc:{}/></ssd:Connector>",
                        esc(&k.name),
                        k.kind.name(),
                        k.ty.unwrap_or(Type::Real).name()
                    );
                }
                let _ = writeln!(s, "        </ssd:Connectors>");
            }
            if !c.bindings.is_empty() {
                let _ = writeln!(s, "        <ssd:ParameterBindings>");
                let _ = writeln!(s, "          <ssd:ParameterBinding>");
                let _ = writeln!(s, "            <ssd:ParameterValues>");
                let _ =
                    writeln!(s, "              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">");
                let _ = writeln!(s, "                <ssv:Parameters>");
                for b in &c.bindings {
                    let _ = writeln!(
                        s,
                        "                  <ssv:Parameter name=\"{}\"><ssv:{} value=\"{}\"/></ssv:Parameter>",
                        esc(&b.name),
                        b.value.ty().name(),
                        b.value.text()
                    );
                }
                let _ = writeln!(s, "                </ssv:Parameters>");
                let _ = writeln!(s, "              </ssv:ParameterSet>");
                let _ = writeln!(s, "            </ssd:ParameterValues>");
                let _ = writeln!(s, "          </ssd:ParameterBinding>");
                let _ = writeln!(s, "        </ssd:ParameterBindings>");
            }
            let _ = writeln!(s, "      </ssd:Component>");
        }
        let _ = writeln!(s, "    </ssd:Elements>");
        if !self.connections.is_empty() {
            let _ = writeln!(s, "    <ssd:Connections>");
            for c in &self.connections {
                let _ = writeln!(
                    s,
                    "      <ssd:Connection startElement=\"{}\" startConnector=\"{}\" endElement=\"{}\" endConnector=\"{}\"/>",
                    esc(&c.start_element),
                    esc(&c.start_connector),
                    esc(&c.end_element),
                    esc(&c.end_connector)
                );
            }
            let _ = writeln!(s, "    </ssd:Connections>");
        }
        let _ = writeln!(s, "  </ssd:System>");
        let stop = self.stop_time.map(|t| format!(" stopTime=\"{t:?}\"")).unwrap_or_default();
        match self.step_size {
            Some(h) => {
                let _ = writeln!(s, "  <ssd:DefaultExperiment startTime=\"{:?}\"{stop}>", self.start_time);
                let _ = writeln!(s, "    <ssd:Annotations>");
                let _ = writeln!(s, "      <ssc:Annotation type=\"com.opensimulationplatform\">");
                let _ = writeln!(
                    s,
                    "        <osp:Algorithm><osp:FixedStepAlgorithm baseStepSize=\"{h:?}\"/></osp:Algorithm>"
                );
                let _ = writeln!(s, "      </ssc:Annotation>");
                let _ = writeln!(s, "    </ssd:Annotations>");
                let _ = writeln!(s, "  </ssd:DefaultExperiment>");
            }
            None => {
                let _ = writeln!(s, "  <ssd:DefaultExperiment startTime=\"{:?}\"{stop}/>", self.start_time);
            }
        }
        let _ = writeln!(s, "</ssd:SystemStructureDescription>");
        s
    }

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

/// Write a package: the description plus each `(path inside the package, file)`.
pub fn write_package(
    path: &Path,
    system: &System,
    resources: &[(String, &Path)],
) -> crate::platoon::Result<()> {
    use crate::platoon::{io, zip_err};
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(io(format!("{}: cannot create", dir.display())))?;
    }
    let file = std::fs::File::create(path).map_err(io(format!("{}: cannot create", path.display())))?;
    let mut zip = zip::ZipWriter::new(file);
    let deflate =
        zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // The FMUs are zips already.
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    zip.start_file(SSD_NAME, deflate).map_err(zip_err(format!("{}: zip", path.display())))?;
    zip.write_all(system.to_xml().as_bytes()).map_err(io(format!("{}: write", path.display())))?;
    for (inner, src) in resources {
        let bytes = std::fs::read(src).map_err(io(format!("{}: cannot read", src.display())))?;
        zip.start_file(inner.as_str(), stored).map_err(zip_err(format!("{}: zip", path.display())))?;
        zip.write_all(&bytes).map_err(io(format!("{}: write", path.display())))?;
    }
    zip.finish().map_err(zip_err(format!("{}: cannot finish the zip", path.display())))?;
    Ok(())
}

/// An opened package: its description and its files in memory.
pub struct Package {
    pub system: System,
    files: HashMap<String, Vec<u8>>,
}

impl Package {
    /// Read a `.ssp` zip, or a `.ssd` file whose sources are relative to its folder.
    pub fn open(path: &Path) -> crate::platoon::Result<Package> {
        use crate::platoon::{io, zip_err};
        let shown = path.display().to_string();
        if path.extension().is_some_and(|e| e == "ssd") {
            let text = std::fs::read_to_string(path).map_err(io(format!("{shown}: cannot read")))?;
            let system = System::parse(&text, &shown)?;
            let dir = path.parent().unwrap_or(Path::new("."));
            let mut files = HashMap::new();
            for c in &system.components {
                if let Ok(b) = std::fs::read(dir.join(&c.source)) {
                    files.insert(c.source.clone(), b);
                }
            }
            return Ok(Package { system, files });
        }
        let f = std::fs::File::open(path).map_err(io(format!("{shown}: cannot read")))?;
        let mut zip =
            zip::ZipArchive::new(f).map_err(zip_err(format!("{shown}: not an SSP package (zip)")))?;
        let mut text = String::new();
        zip.by_name(SSD_NAME)
            .map_err(zip_err(format!("{shown}: no {SSD_NAME} at the package root")))?
            .read_to_string(&mut text)
            .map_err(io(format!("{shown}: {SSD_NAME}: cannot read")))?;
        let system = System::parse(&text, &format!("{shown}!/{SSD_NAME}"))?;
        let mut files = HashMap::new();
        for c in &system.components {
            if files.contains_key(&c.source) {
                continue;
            }
            if let Ok(mut entry) = zip.by_name(&c.source) {
                let mut b = Vec::new();
                entry.read_to_end(&mut b).map_err(io(format!("{shown}: {}: cannot read", c.source)))?;
                files.insert(c.source.clone(), b);
            }
        }
        Ok(Package { system, files })
    }

    /// The bytes of a component's FMU, or an error naming the component.
    pub fn fmu_bytes(&self, c: &Component) -> Result<&[u8], SspError> {
        self.files.get(&c.source).map(Vec::as_slice).ok_or_else(|| {
            self.system.error(
                c.line,
                c.describe(),
                format!("missing FMU: the package has no file `{}`", c.source),
            )
        })
    }
}
