//! The one variable table of the FMU.
//!
//! Every FMI variable is declared here once: name, value reference, type, causality,
//! variability, start, unit, description and allowed range, plus how to read or write it on
//! the model's data. The get/set dispatch ([`crate::instance`]), `modelDescription.xml`
//! ([`crate::xml`]), the documentation ([`crate::docs`]), the GUID and the FMU-state format
//! all come from this table, so value references can never drift between them.
//!
//! - Parameters are the core's parameter table ([`caev_core::parameters`]), in its order:
//!   named by the dotted path of the field of [`caev_core::Params`] they set (`cacc.h`,
//!   `battery.anode.radius`, …), with its units, ranges and descriptions; this table adds the
//!   FMI side (value reference, Real or Integer, fixed or tunable). Their start values are
//!   `Params::default()`.
//! - Inputs are the core's input table ([`caev_core::inputs`]), with its units and ranges: the
//!   attack signals, for the external leader the predecessor's speed and acceleration, and for
//!   the external defender the agent's action u_RL.
//! - Outputs are every signal of [`caev_core::SIGNALS`] except `time`.

use caev_core::inputs::{self, inputs};
use caev_core::model::dependencies;
use caev_core::parameters::parameters;
use caev_core::{Inputs, Outputs, Params, Range, SIGNALS};
use std::sync::LazyLock;

/// FMI base type of a variable.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Type {
    Real,
    Integer,
}

impl Type {
    pub fn name(self) -> &'static str {
        match self {
            Type::Real => "Real",
            Type::Integer => "Integer",
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    Input,
    Output,
}

impl Causality {
    pub fn name(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::Input => "input",
            Causality::Output => "output",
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
    /// Inputs: no `initial` attribute (start value required).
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
    /// Unit name as declared in `<UnitDefinitions>` ("" = none; Integer variables have none).
    pub unit: &'static str,
    pub description: &'static str,
    /// Allowed values: checked on every set, written as min/max where finite.
    pub range: Option<Range>,
    /// Names of the integer codes (enumeration-like Integer parameters).
    pub codes: &'static [&'static str],
    pub access: Access,
}

impl Variable {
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
            Some(r) if self.ty == Type::Integer => {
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
        if self.ty == Type::Integer && v.fract() != 0.0 {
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
    /// 1-based position in `<ModelVariables>`.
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

fn build() -> Table {
    let defaults = Params::default();
    let mut vars = Vec::new();
    for (k, d) in parameters().iter().enumerate() {
        vars.push(Variable {
            name: d.name,
            vr: VR_PARAMS + k as u32,
            ty: if d.is_integer() { Type::Integer } else { Type::Real },
            causality: Causality::Parameter,
            variability: if d.tunable { Variability::Tunable } else { Variability::Fixed },
            initial: Initial::Exact,
            start: Some((d.get)(&defaults)),
            unit: d.unit,
            description: &d.description,
            range: Some(d.range),
            codes: d.codes(),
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
            description: &d.description,
            range: Some(d.range),
            codes: &[],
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
            description: s.description,
            range: None,
            codes: &[],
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

/// Unit definitions: name → SI base-unit exponents (kg, m, s, A, K, mol) and whether
/// the unit can be written with integer exponents at all.
pub struct UnitDef {
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol; `None` when not expressible with integers.
    pub base: Option<[i32; 6]>,
}

pub const UNITS: &[UnitDef] = &[
    UnitDef { name: "1", base: Some([0, 0, 0, 0, 0, 0]) },
    UnitDef { name: "s", base: Some([0, 0, 1, 0, 0, 0]) },
    UnitDef { name: "1/s", base: Some([0, 0, -1, 0, 0, 0]) },
    UnitDef { name: "1/s2", base: Some([0, 0, -2, 0, 0, 0]) },
    UnitDef { name: "m", base: Some([0, 1, 0, 0, 0, 0]) },
    UnitDef { name: "m/s", base: Some([0, 1, -1, 0, 0, 0]) },
    UnitDef { name: "m/s2", base: Some([0, 1, -2, 0, 0, 0]) },
    UnitDef { name: "m2", base: Some([0, 2, 0, 0, 0, 0]) },
    UnitDef { name: "m2/s", base: Some([0, 2, -1, 0, 0, 0]) },
    UnitDef { name: "mol/m3", base: Some([0, -3, 0, 0, 0, 1]) },
    UnitDef { name: "A", base: Some([0, 0, 0, 1, 0, 0]) },
    UnitDef { name: "V", base: Some([1, 2, -3, -1, 0, 0]) },
    UnitDef { name: "W", base: Some([1, 2, -3, 0, 0, 0]) },
    UnitDef { name: "C", base: Some([0, 0, 1, 1, 0, 0]) },
    UnitDef { name: "K", base: Some([0, 0, 0, 0, 1, 0]) },
    UnitDef { name: "Ohm", base: Some([1, 2, -3, -2, 0, 0]) },
    UnitDef { name: "A/W", base: Some([-1, -2, 3, 1, 0, 0]) },
    UnitDef { name: "W.s2/m", base: Some([1, 1, -1, 0, 0, 0]) },
    UnitDef { name: "1/(V.s)", base: Some([-1, -2, 2, 1, 0, 0]) },
    // (A/m2)(m3/mol)^1.5 = A·m^2.5·mol^-1.5: half-integer exponents, so no <BaseUnit>.
    UnitDef { name: "A.m2.5/mol1.5", base: None },
];
