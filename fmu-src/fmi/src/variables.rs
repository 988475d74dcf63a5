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
//! - Inputs are the core's input table ([`caev_core::inputs`]): the attack signals, for the
//!   external leader the predecessor's speed and acceleration, and for the external defender
//!   the agent's action u_RL.
//! - Outputs are every signal of [`caev_core::SIGNALS`] except `time`.

use caev_core::inputs::inputs;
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
                    } else if x.abs() >= 1e16 {
                        format!("{x:e}")
                    } else {
                        format!("{x}")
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

/// Input names (also the names used in `depends_on`).
pub const IN_DELTA_A: &str = caev_core::inputs::DELTA_A;
pub const IN_DELTA_I: &str = caev_core::inputs::DELTA_I;
pub const IN_W_C: &str = caev_core::inputs::W_C;
pub const IN_A_C: &str = caev_core::inputs::A_C;
pub const IN_U_RL: &str = caev_core::inputs::U_RL;
const ALL_INPUTS: &[&str] = &[IN_DELTA_A, IN_DELTA_I, IN_W_C, IN_A_C, IN_U_RL];
/// The inputs that reach the algebraic power loop at the same instant (u_RL from the input
/// only acts through the next agent sample).
const LOOP_INPUTS: &[&str] = &[IN_DELTA_A, IN_DELTA_I, IN_W_C, IN_A_C];

/// Direct feedthrough of each output signal: which inputs change it at the same instant,
/// given the state. `None` for a signal this table does not know (treated as depending on
/// every input; a test fails until it is classified).
pub fn feedthrough(signal: &str) -> Option<&'static [&'static str]> {
    const NONE: &[&str] = &[];
    const LEADER: &[&str] = &[IN_W_C];
    Some(match signal {
        // States and quantities held between agent samples.
        "d" | "w" | "a" | "a_real" | "e" | "u_rl" | "soc" | "r_v_d" | "r_v_w" | "r_v" | "charge"
        | "unsafe_gap" | "collision" | "min_margin" => NONE,
        "e_dot" | "w_c" => LEADER,
        "a_c" => &[IN_A_C],
        "delta_a" => &[IN_DELTA_A],
        "delta_i" => &[IN_DELTA_I],
        // The CACC request.
        "u_req" | "u_cmd" | "p_req" => &[IN_DELTA_A, IN_W_C, IN_A_C],
        // Everything behind the algebraic power loop.
        "current" | "current_sensed" | "voltage" | "ocv" | "power" | "u" | "bms_limit" | "cs_anode"
        | "cs_cathode" | "r_b" | "v_hat" => LOOP_INPUTS,
        _ => return None,
    })
}

/// Dependencies of each output's initial value (after initialization, before the first step)
/// on the knowns: parameters and inputs, by name. Exact: the initial state puts the follower at
/// e = ė = 0 behind the leader with the estimator and the observer equal to the plant, so many
/// outputs are identically zero there and depend on nothing. `None` for a signal this table
/// does not know (a test fails until it is classified).
pub fn initial_dependencies(signal: &str) -> Option<&'static [&'static str]> {
    // The leader's initial speed w₀ and slope a_c(t₀).
    const W0: &[&str] = &["leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C];
    const A0: &[&str] = &["leader.profile", "leader.time_offset", IN_A_C];
    const GAP: &[&str] =
        &["cacc.h", "cacc.dr", "leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C];
    const MARGIN: &[&str] =
        &["cacc.h", "leader.profile", "leader.time_offset", "leader.initial_speed", IN_W_C];
    // u_req = k_p·0 + k_d·0 + a_c + Δa.
    const REQUEST: &[&str] = &["leader.profile", "leader.time_offset", IN_A_C, IN_DELTA_A];
    const POWER: &[&str] = &["leader.profile", "leader.time_offset", IN_A_C, IN_DELTA_A, "bms.kappa"];
    // The power loop at the uniform initial concentrations: every cell parameter that shapes
    // V(I) (the surface concentration's response to I goes through R_p/M, D, L, ε_s, A).
    macro_rules! power_loop {
        ($($extra:expr),*) => {
            &[
                "leader.profile",
                "leader.time_offset",
                IN_A_C,
                IN_DELTA_A,
                "bms.kappa",
                "bms.mode",
                "bms.kb",
                IN_DELTA_I,
                "battery.anode.radius",
                "battery.anode.diffusivity",
                "battery.anode.c_max",
                "battery.anode.thickness",
                "battery.anode.active_fraction",
                "battery.anode.c_init",
                "battery.anode.m_ref",
                "battery.cathode.radius",
                "battery.cathode.diffusivity",
                "battery.cathode.c_max",
                "battery.cathode.thickness",
                "battery.cathode.active_fraction",
                "battery.cathode.c_init",
                "battery.cathode.m_ref",
                "battery.area",
                "battery.c_electrolyte",
                "battery.temperature",
                "battery.contact_resistance",
                "battery.shells",
                $($extra,)*
            ]
        };
    }
    const LOOP: &[&str] = power_loop!();
    // The battery observer reads the current sensor (with its bias) and r_b the measured voltage.
    const OBSERVER: &[&str] = power_loop!("noise.current.bias");
    const BATTERY_RESIDUAL: &[&str] = power_loop!("noise.current.bias", "noise.voltage.bias");
    // SOC = (θ̄_n − θ_n,0%)/(θ_n,100% − θ_n,0%): the window ends lie on the lithium-inventory
    // line (capacities ε_s·L·c_max) where the OCV reaches v_min and v_max.
    const SOC: &[&str] = &[
        "battery.anode.c_max",
        "battery.anode.thickness",
        "battery.anode.active_fraction",
        "battery.anode.c_init",
        "battery.cathode.c_max",
        "battery.cathode.thickness",
        "battery.cathode.active_fraction",
        "battery.cathode.c_init",
        "battery.v_min",
        "battery.v_max",
    ];
    const NONE: &[&str] = &[];
    Some(match signal {
        // Identically zero at the start: a, e, ė, u_RL (no agent sample yet), the residuals
        // (estimator = plant), ∫I dt, the collision flag (set by the first recorded step).
        // The realised acceleration is 0 with a = 0 in either brake model; the BMS window is not
        // reached at any initial point.
        "a" | "a_real" | "e" | "e_dot" | "u_rl" | "charge" | "collision" | "bms_limit" => NONE,
        // Before the first sensor sample the measured channels carry their biases only.
        "r_v_d" => &["noise.gap.bias"],
        "r_v_w" => &["noise.speed.bias"],
        "r_v" => &["noise.accel.bias"],
        "d" => GAP,
        "w" | "w_c" => W0,
        // 1 iff d < d_r, i.e. w₀ < 0: only an external leader can start backwards.
        "unsafe_gap" => &["leader.profile", IN_W_C],
        "min_margin" => MARGIN,
        "a_c" => A0,
        "delta_a" => &[IN_DELTA_A],
        "delta_i" => &[IN_DELTA_I],
        "u_req" | "u_cmd" => REQUEST,
        "p_req" => POWER,
        "current" | "current_sensed" | "voltage" | "ocv" | "power" | "u" | "cs_anode" | "cs_cathode" => LOOP,
        "v_hat" => OBSERVER,
        "r_b" => BATTERY_RESIDUAL,
        "soc" => SOC,
        _ => return None,
    })
}

/// Output signals that only change at discrete instants.
fn is_discrete_signal(signal: &str) -> bool {
    matches!(signal, "u_rl" | "unsafe_gap" | "collision")
}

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
            range: Some(Range::finite()),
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
            variability: if is_discrete_signal(s.name) {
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
            access: Access::Output { get: s.get, depends_on: feedthrough(s.name).unwrap_or(ALL_INPUTS) },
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
