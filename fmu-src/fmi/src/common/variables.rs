//! The one variable table of the FMU, for both FMI versions.
//!
//! Every FMI variable is declared here once: name, value reference, type, causality,
//! variability, start, unit, description and allowed range, plus how to read or write it on
//! the model's data. The get/set dispatch ([`crate::instance`]), both `modelDescription.xml`
//! dialects ([`crate::xml`]), the documentation ([`crate::docs`]), the GUID and the FMU-state
//! format all come from this table, so value references can never drift between them.
//!
//! - `time` (value reference 0) is the independent variable, declared in FMI 3.0 (which
//!   requires one) and not in FMI 2.0 (where it is optional, and the FMI Library 2.0 inside
//!   libcosim logs an error for an independent variable without a start value, which the
//!   standard forbids it to have); [`Variable::declared_in`].
//! - Parameters are the core's parameter table ([`caev_core::parameters`]), in its order:
//!   named by the dotted path of the field of [`caev_core::Params`] they set (`cacc.h`,
//!   `battery.anode.radius`, …), with its units, ranges and descriptions; this table adds the
//!   FMI side (value reference, type, fixed or tunable). Their start values are
//!   `Params::default()`. The core's kind gives the type: a real is Real (FMI 3.0 `Float64`), a
//!   count or seed Integer (`Int32`), a switch Boolean (false = its first name), an enumeration
//!   Enumeration of the enumeration type named after the core's (`DefenderMode`), whose items
//!   are the core's coded variants. FMI 2.0 declares the enumerations as `Integer` variables
//!   (their types named in a vendor annotation): libcosim and Ecos ignore FMI 2.0 `Enumeration`
//!   variables (tested), so a platoon could not set `leader.profile` through them.
//! - Inputs are the core's input table ([`caev_core::inputs`]), with its units and ranges: the
//!   attack signals, for the external leader the predecessor's speed and acceleration, and for
//!   the external defender the agent's action u_RL.
//! - Outputs are every signal of [`caev_core::SIGNALS`] except `time`.

use super::status::Version;
use super::units::UNITS;
use caev_core::enumeration::Table as EnumerationTable;
use caev_core::inputs::{self, inputs};
use caev_core::model::dependencies;
use caev_core::parameters::{parameters, Kind};
use caev_core::{Inputs, Outputs, Params, Range, SIGNALS};
use std::sync::LazyLock;

/// FMI type of a variable. The instance holds every value as an `f64` (a Boolean as 0 or 1,
/// an enumeration as its code).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
    Boolean,
    Enumeration,
}

impl Type {
    /// The type element's name in `version`'s `modelDescription.xml`.
    pub fn name(self, version: Version) -> &'static str {
        match (self, version) {
            (Type::Real, Version::Fmi2) => "Real",
            (Type::Real, Version::Fmi3) => "Float64",
            (Type::Integer, Version::Fmi2) => "Integer",
            (Type::Integer, Version::Fmi3) => "Int32",
            (Type::Boolean, _) => "Boolean",
            (Type::Enumeration, Version::Fmi2) => "Integer",
            (Type::Enumeration, Version::Fmi3) => "Enumeration",
        }
    }
    /// Whether values are whole numbers (Integer, Boolean, Enumeration).
    pub fn is_discrete(self) -> bool {
        self != Type::Real
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
    /// `time`.
    Independent,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Independent => "independent",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variability {
    /// Set before initialization only.
    Fixed,
    /// May also be changed between steps.
    Tunable,
    Discrete,
    Continuous,
}

impl Variability {
    pub fn name(self) -> &'static str {
        match self {
            Variability::Fixed => "fixed",
            Variability::Tunable => "tunable",
            Variability::Discrete => "discrete",
            Variability::Continuous => "continuous",
        }
    }
}

/// `initial` attribute of a variable (the legal one for its causality, fixed by the table).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Initial {
    /// Parameters: `initial="exact"`.
    Exact,
    /// Outputs: `initial="calculated"` (no start value).
    Calculated,
    /// Inputs: no `initial` attribute (start value required); `time`: none allowed.
    Unspecified,
}

impl Initial {
    pub fn name(self) -> Option<&'static str> {
        match self {
            Initial::Exact => Some("exact"),
            Initial::Calculated => Some("calculated"),
            Initial::Unspecified => None,
        }
    }
}

/// How a variable reaches the model's data.
#[derive(Clone, Copy)]
pub enum Access {
    Param {
        get: fn(&Params) -> f64,
        set: fn(&mut Params, f64),
    },
    Input {
        get: fn(&Inputs) -> f64,
        set: fn(&mut Inputs, f64),
    },
    Output {
        get: fn(&Outputs) -> f64,
        /// The inputs this output depends on directly (same instant), by input name.
        depends_on: &'static [&'static str],
    },
    /// The independent variable: the instance's time.
    Time,
}

/// One FMI variable.
#[derive(Clone)]
pub struct Variable {
    pub name: &'static str,
    pub vr: u32,
    pub ty: Type,
    pub causality: Causality,
    pub variability: Variability,
    pub initial: Initial,
    /// Start value (parameters and inputs); `None` for calculated outputs.
    pub start: Option<f64>,
    /// Unit name as declared in `<UnitDefinitions>` ("" = none; only Real variables have one).
    pub unit: &'static str,
    /// The default display unit ([`crate::units`]: the unit's first display unit, if any).
    pub display_unit: Option<&'static str>,
    pub description: &'static str,
    /// Allowed values: checked on every set, written as min/max where finite.
    pub range: Option<Range>,
    /// Names of the codes: of a switch (false, true) or an enumeration (0, 1, …).
    pub codes: &'static [&'static str],
    /// The enumeration type of an Enumeration variable (the core's table).
    pub enumeration: Option<&'static EnumerationTable>,
    pub access: Access,
}

impl Variable {
    /// Whether `version`'s `modelDescription.xml` declares it (and its ABI reaches it): all
    /// but `time` in FMI 2.0 (see the module documentation).
    pub fn declared_in(&self, version: Version) -> bool {
        self.causality != Causality::Independent || version == Version::Fmi3
    }
    pub fn is_settable_before_init(&self) -> bool {
        matches!(self.causality, Causality::Parameter | Causality::Input)
    }
    /// Whether the host may set it after `fmi2ExitInitializationMode`.
    pub fn is_settable_after_init(&self) -> bool {
        self.causality == Causality::Input || self.variability == Variability::Tunable
    }
    /// The range as text for messages and docs, with integer codes where there are any.
    pub fn range_text(&self) -> String {
        match self.range {
            None => "any finite value".into(),
            Some(_) if self.ty == Type::Boolean => {
                let names = match self.codes {
                    [f, t] => format!(" (false={f}, true={t})"),
                    _ => String::new(),
                };
                format!("{{false, true}}{names}")
            }
            Some(r) if self.ty.is_discrete() => {
                let mut s = format!("{{{}..{}}}", r.min, r.max);
                if !self.codes.is_empty() {
                    let names: Vec<String> =
                        self.codes.iter().enumerate().map(|(k, n)| format!("{k}={n}")).collect();
                    s.push_str(&format!(" ({})", names.join(", ")));
                }
                s
            }
            Some(r) => {
                let show = |x: f64| {
                    if x == f64::INFINITY {
                        "+inf".to_string()
                    } else if x == f64::NEG_INFINITY {
                        "-inf".to_string()
                    } else {
                        caev_core::error::short(x)
                    }
                };
                let l = if r.min_open { '(' } else { '[' };
                let h = if r.max_open { ')' } else { ']' };
                format!("{l}{}, {}{h} (finite)", show(r.min), show(r.max))
            }
        }
    }
    /// Whether `v` is an allowed value.
    pub fn accepts(&self, v: f64) -> bool {
        if !v.is_finite() {
            return false;
        }
        if self.ty.is_discrete() && v.fract() != 0.0 {
            return false;
        }
        match self.range {
            Some(r) => r.contains(v),
            None => true,
        }
    }
}

/// The table, with a dense value-reference index.
pub struct Table {
    pub vars: Vec<Variable>,
    index: Vec<Option<u16>>,
}

impl Table {
    /// The variable with value reference `vr`.
    #[inline]
    pub fn get(&self, vr: u32) -> Option<&Variable> {
        let k = (*self.index.get(vr as usize)?)?;
        self.vars.get(k as usize)
    }
    pub fn params(&self) -> impl Iterator<Item = &Variable> {
        self.vars.iter().filter(|v| v.causality == Causality::Parameter)
    }
    pub fn inputs(&self) -> impl Iterator<Item = &Variable> {
        self.vars.iter().filter(|v| v.causality == Causality::Input)
    }
    pub fn outputs(&self) -> impl Iterator<Item = &Variable> {
        self.vars.iter().filter(|v| v.causality == Causality::Output)
    }
    /// 1-based position in the table (the order of `<ModelVariables>` in both dialects).
    pub fn position(&self, vr: u32) -> Option<usize> {
        self.index.get(vr as usize).copied().flatten().map(|k| k as usize + 1)
    }
    pub fn by_name(&self, name: &str) -> Option<&Variable> {
        self.vars.iter().find(|v| v.name == name)
    }
}

/// The FMU's variables, built once per process (immutable: instances share nothing mutable).
pub static TABLE: LazyLock<Table> = LazyLock::new(build);

/// First value reference of each group.
pub const VR_PARAMS: u32 = 1;
pub const VR_INPUTS: u32 = 100;
pub const VR_OUTPUTS: u32 = 1000;

/// The value reference of `time`.
pub const VR_TIME: u32 = 0;

/// What every output depends on at once when the core does not know the signal (a test fails
/// until it is classified).
const ALL_INPUTS: &[&str] = &[
    inputs::DELTA_A,
    inputs::DELTA_I,
    inputs::W_C,
    inputs::A_C,
    inputs::U_RL,
    inputs::DELTA_W,
    inputs::DELTA_V,
    inputs::DELTA_KP,
    inputs::DELTA_KD,
    inputs::DELTA_H,
    inputs::LOSS,
    inputs::DELAY,
];

/// The FMI type of a parameter of the core's `kind`, with its enumeration table.
fn parameter_type(kind: Kind) -> (Type, Option<&'static EnumerationTable>) {
    match kind {
        Kind::Real => (Type::Real, None),
        Kind::Integer => (Type::Integer, None),
        Kind::Switch(_) => (Type::Boolean, None),
        Kind::Enumeration(t) => (Type::Enumeration, Some(t)),
    }
}

fn build() -> Table {
    let defaults = Params::default();
    let mut vars = vec![Variable {
        name: "time",
        vr: VR_TIME,
        ty: Type::Real,
        causality: Causality::Independent,
        variability: Variability::Continuous,
        initial: Initial::Unspecified,
        start: None,
        unit: "s",
        display_unit: None,
        description: "Simulation time",
        range: None,
        codes: &[],
        enumeration: None,
        access: Access::Time,
    }];
    for (k, d) in parameters().iter().enumerate() {
        let (ty, enumeration) = parameter_type(d.kind);
        vars.push(Variable {
            name: d.name,
            vr: VR_PARAMS + k as u32,
            ty,
            causality: Causality::Parameter,
            variability: if d.tunable { Variability::Tunable } else { Variability::Fixed },
            initial: Initial::Exact,
            start: Some((d.get)(&defaults)),
            unit: d.unit,
            display_unit: display_unit(d.unit),
            description: &d.description,
            range: Some(d.range),
            codes: d.codes(),
            enumeration,
            access: Access::Param { get: d.get, set: d.set },
        });
    }
    let start_inputs = Inputs::default();
    for (k, d) in inputs().iter().enumerate() {
        vars.push(Variable {
            name: d.name,
            vr: VR_INPUTS + k as u32,
            ty: Type::Real,
            causality: Causality::Input,
            variability: Variability::Continuous,
            initial: Initial::Unspecified,
            start: Some((d.get)(&start_inputs)),
            unit: d.unit,
            display_unit: display_unit(d.unit),
            description: &d.description,
            range: Some(d.range),
            codes: &[],
            enumeration: None,
            access: Access::Input { get: d.get, set: d.set },
        });
    }
    for (k, s) in SIGNALS.iter().filter(|s| s.name != "time").enumerate() {
        vars.push(Variable {
            name: s.name,
            vr: VR_OUTPUTS + k as u32,
            ty: Type::Real,
            causality: Causality::Output,
            variability: if dependencies::is_discrete(s.name) {
                Variability::Discrete
            } else {
                Variability::Continuous
            },
            initial: Initial::Calculated,
            start: None,
            unit: s.unit,
            display_unit: display_unit(s.unit),
            description: s.description,
            range: None,
            codes: &[],
            enumeration: None,
            access: Access::Output {
                get: s.get,
                depends_on: dependencies::feedthrough(s.name).unwrap_or(ALL_INPUTS),
            },
        });
    }
    let max_vr = vars.iter().map(|v| v.vr).max().unwrap_or(0) as usize;
    let mut index = vec![None; max_vr + 1];
    for (k, v) in vars.iter().enumerate() {
        index[v.vr as usize] = Some(k as u16);
    }
    Table { vars, index }
}

/// The default display unit of variables in `unit`.
fn display_unit(unit: &str) -> Option<&'static str> {
    UNITS.iter().find(|u| u.name == unit).and_then(|u| u.display.first()).map(|d| d.name)
}

/// The enumeration types the variables use, each once, in order of first use.
pub fn enumeration_types() -> Vec<&'static EnumerationTable> {
    let mut out: Vec<&'static EnumerationTable> = Vec::new();
    for t in TABLE.vars.iter().filter_map(|v| v.enumeration) {
        if !out.iter().any(|o| o.type_name == t.type_name) {
            out.push(t);
        }
    }
    out
}
