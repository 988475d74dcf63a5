//! The data model of an SSP 1.0 system description (`.ssd`): components (FMU instances) with
//! their connectors and parameter bindings, connections, the default experiment; and the error
//! every part of the SSP code reports, located at an element of the `.ssd`.

use thiserror::Error;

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
    pub(super) fn parse(s: &str) -> Option<Kind> {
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
    pub(super) fn parse(s: &str) -> Option<Type> {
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
    pub(super) fn text(self) -> String {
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
}
