//! Unit definitions of the variables (`<UnitDefinitions>`, the same in both versions): each
//! unit's SI base-unit exponents and its display units. A variable's default display unit is
//! its unit's first display unit ([`crate::variables::Variable::display_unit`]).

/// A display unit: `value_display = factor · value + offset` (the FMI convention).
pub struct DisplayUnit {
    pub name: &'static str,
    pub factor: f64,
    pub offset: f64,
}

/// A unit: its name, SI base-unit exponents and display units.
pub struct UnitDef {
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol; `None` when not expressible with integers.
    pub base: Option<[i32; 6]>,
    pub display: &'static [DisplayUnit],
}

/// The base units' attribute names, in [`UnitDef::base`] order.
pub const BASE_NAMES: [&str; 6] = ["kg", "m", "s", "A", "K", "mol"];

const fn unit(name: &'static str, base: [i32; 6]) -> UnitDef {
    UnitDef { name, base: Some(base), display: &[] }
}

pub const UNITS: &[UnitDef] = &[
    unit("1", [0, 0, 0, 0, 0, 0]),
    unit("s", [0, 0, 1, 0, 0, 0]),
    unit("1/s", [0, 0, -1, 0, 0, 0]),
    unit("1/s2", [0, 0, -2, 0, 0, 0]),
    unit("m", [0, 1, 0, 0, 0, 0]),
    // Vehicle speeds read in km/h.
    UnitDef {
        name: "m/s",
        base: Some([0, 1, -1, 0, 0, 0]),
        display: &[DisplayUnit { name: "km/h", factor: 3.6, offset: 0.0 }],
    },
    unit("m/s2", [0, 1, -2, 0, 0, 0]),
    unit("m2", [0, 2, 0, 0, 0, 0]),
    unit("m2/s", [0, 2, -1, 0, 0, 0]),
    unit("mol/m3", [0, -3, 0, 0, 0, 1]),
    unit("A", [0, 0, 0, 1, 0, 0]),
    unit("V", [1, 2, -3, -1, 0, 0]),
    unit("W", [1, 2, -3, 0, 0, 0]),
    // Cell charge reads in ampere-hours (1 A·h = 3600 C).
    UnitDef {
        name: "C",
        base: Some([0, 0, 1, 1, 0, 0]),
        display: &[DisplayUnit { name: "A.h", factor: 1.0 / 3600.0, offset: 0.0 }],
    },
    UnitDef {
        name: "K",
        base: Some([0, 0, 0, 0, 1, 0]),
        display: &[DisplayUnit { name: "degC", factor: 1.0, offset: -273.15 }],
    },
    unit("Ohm", [1, 2, -3, -2, 0, 0]),
    unit("A/W", [-1, -2, 3, 1, 0, 0]),
    unit("W.s2/m", [1, 1, -1, 0, 0, 0]),
    unit("1/(V.s)", [-1, -2, 2, 1, 0, 0]),
    // (A/m2)(m3/mol)^1.5 = A·m^2.5·mol^-1.5: half-integer exponents, so no <BaseUnit>.
    UnitDef { name: "A.m2.5/mol1.5", base: None, display: &[] },
];
