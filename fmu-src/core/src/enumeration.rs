//! Named, coded enumerations: every mode of the model (defender, leader profile, power loop,
//! voltage-window policy, policy structure and base) declares its variants **once**, here in
//! the core, with a name (scenario files, CLI, CSV), an optional integer code (the FMU's
//! enumeration-like Integer parameters) and a one-line description (docs, CLI help, FMU
//! descriptions). Everything that shows or parses a mode — serde, `FromStr`, the FMI tables,
//! the documentation page, the harness and its CLI (clap `ValueEnum`, feature `clap`) —
//! reads the [`Enumeration`] table instead of spelling names again.
//!
//! Codes are dense: the variants listed before the `;` of an [`enumeration!`] carry the codes
//! 0, 1, 2, … in declaration order; those after it (a mode that cannot be selected by code,
//! such as a caller-supplied policy) have none.

/// One variant's declaration.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Variant<T: 'static> {
    pub value: T,
    /// The name used in scenario files, on the command line and in CSV output.
    pub name: &'static str,
    /// The integer code (FMU parameters); `None` where the variant has no code.
    pub code: Option<u32>,
    pub description: &'static str,
}

/// One coded variant without its Rust type, for generators that list every mode of every
/// enumeration (the FMU's enumeration types).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Item {
    pub name: &'static str,
    pub code: u32,
    pub description: &'static str,
}

/// An enumeration's coded variants as plain data (its [`Enumeration::TABLE`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Table {
    /// The Rust type's name (`DefenderMode`).
    pub type_name: &'static str,
    /// What the type is ([`Enumeration::WHAT`]).
    pub what: &'static str,
    /// The coded variants, in code order.
    pub items: &'static [Item],
    /// Their names, indexed by code ([`Enumeration::CODE_NAMES`]).
    pub code_names: &'static [&'static str],
}

/// A named, coded enumeration (implemented by [`enumeration!`]).
pub trait Enumeration: Copy + Eq + Default + Sized + 'static {
    /// What the type is, for messages ("defender mode").
    const WHAT: &'static str;
    /// The coded variants as plain data.
    const TABLE: Table;
    /// Every variant in declaration order: the coded ones first, in code order.
    const VARIANTS: &'static [Variant<Self>];
    /// Every name, in declaration order.
    const NAMES: &'static [&'static str];
    /// The names of the coded variants, indexed by code.
    const CODE_NAMES: &'static [&'static str];

    /// Position in [`Enumeration::VARIANTS`].
    fn index(self) -> usize;

    fn variant(self) -> &'static Variant<Self> {
        &Self::VARIANTS[self.index()]
    }
    fn name(self) -> &'static str {
        self.variant().name
    }
    fn code(self) -> Option<u32> {
        self.variant().code
    }
    fn description(self) -> &'static str {
        self.variant().description
    }
    /// Every variant's value, in declaration order.
    fn all() -> impl Iterator<Item = Self> {
        Self::VARIANTS.iter().map(|v| v.value)
    }
    /// The variant of a name (case-insensitive).
    fn from_name(s: &str) -> Option<Self> {
        Self::VARIANTS.iter().find(|v| v.name.eq_ignore_ascii_case(s)).map(|v| v.value)
    }
    /// The variant of an integer code.
    fn from_code(code: i64) -> Option<Self> {
        usize::try_from(code).ok().filter(|&k| k < Self::CODE_NAMES.len()).map(|k| Self::VARIANTS[k].value)
    }
    /// `"0=off, 1=baseline, …"`: the codes as text for messages and documentation.
    fn codes_text() -> String {
        let names: Vec<String> =
            Self::CODE_NAMES.iter().enumerate().map(|(k, n)| format!("{k}={n}")).collect();
        names.join(", ")
    }
    /// `"off, baseline, …"`: the names as text for messages.
    fn names_text() -> String {
        Self::NAMES.join(", ")
    }
}

/// The error of parsing an unknown name: it lists the allowed ones.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown {what} `{given}` (allowed: {allowed})")]
pub struct UnknownName {
    pub what: &'static str,
    pub given: String,
    pub allowed: String,
}

/// Declares a fieldless enum together with its [`Enumeration`] table, `Serialize`/
/// `Deserialize` by name (exact, as serde's `rename_all` would), `FromStr` (case-insensitive),
/// `Display` (the name), `Default` (the variant marked `#[default]`) and, with the `clap`
/// feature, `clap::ValueEnum` (help text = the description). Each variant's documentation
/// is its description.
///
/// ```text
/// enumeration! {
///     /// Which defender acts.
///     pub enum DefenderMode: "defender mode" {
///         #[default]
///         Off = "off": "u_RL ≡ 0.",          // code 0
///         Baseline = "baseline": "…",         // code 1
///         ;
///         Policy = "policy": "…",             // no code
///     }
/// }
/// ```
#[macro_export]
macro_rules! enumeration {
    (
        $(#[$meta:meta])*
        $vis:vis enum $T:ident : $what:literal {
            $( $(#[$vm:meta])* $V:ident = $name:literal : $desc:literal, )+
            $( ; $( $(#[$um:meta])* $U:ident = $uname:literal : $udesc:literal, )+ )?
        }
    ) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
        $vis enum $T {
            $( $(#[$vm])* #[doc = $desc] $V, )+
            $( $( $(#[$um])* #[doc = $udesc] $U, )+ )?
        }

        impl $crate::enumeration::Enumeration for $T {
            const WHAT: &'static str = $what;
            // Coded variants come first, so their discriminant is their code.
            const VARIANTS: &'static [$crate::enumeration::Variant<Self>] = &[
                $( $crate::enumeration::Variant {
                    value: $T::$V, name: $name, code: Some($T::$V as u32), description: $desc,
                }, )+
                $( $( $crate::enumeration::Variant {
                    value: $T::$U, name: $uname, code: None, description: $udesc,
                }, )+ )?
            ];
            const NAMES: &'static [&'static str] = &[$( $name, )+ $( $( $uname, )+ )?];
            const CODE_NAMES: &'static [&'static str] = &[$( $name, )+];
            const TABLE: $crate::enumeration::Table = $crate::enumeration::Table {
                type_name: stringify!($T),
                what: $what,
                items: &[$( $crate::enumeration::Item {
                    name: $name, code: $T::$V as u32, description: $desc,
                }, )+],
                code_names: &[$( $name, )+],
            };
            fn index(self) -> usize {
                self as usize
            }
        }

        /// Inherent shortcuts to the [`Enumeration`] table (no import needed).
        #[allow(dead_code)]
        impl $T {
            /// The name (scenario files, CLI, CSV).
            pub fn name(self) -> &'static str {
                $crate::enumeration::Enumeration::name(self)
            }
            /// The integer code (FMU parameters), where it has one.
            pub fn code(self) -> Option<u32> {
                $crate::enumeration::Enumeration::code(self)
            }
            /// The one-line description.
            pub fn description(self) -> &'static str {
                $crate::enumeration::Enumeration::description(self)
            }
            /// The variant of a name (case-insensitive).
            pub fn from_name(s: &str) -> Option<Self> {
                <Self as $crate::enumeration::Enumeration>::from_name(s)
            }
        }

        impl ::std::fmt::Display for $T {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                f.write_str($crate::enumeration::Enumeration::name(*self))
            }
        }

        impl ::std::str::FromStr for $T {
            type Err = $crate::enumeration::UnknownName;
            fn from_str(s: &str) -> Result<Self, Self::Err> {
                <$T as $crate::enumeration::Enumeration>::from_name(s).ok_or_else(|| {
                    $crate::enumeration::UnknownName {
                        what: $what,
                        given: s.to_string(),
                        allowed: <$T as $crate::enumeration::Enumeration>::names_text(),
                    }
                })
            }
        }

        impl ::serde::Serialize for $T {
            fn serialize<S: ::serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                s.serialize_str($crate::enumeration::Enumeration::name(*self))
            }
        }

        impl<'de> ::serde::Deserialize<'de> for $T {
            fn deserialize<D: ::serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
                let s = <::std::borrow::Cow<'de, str> as ::serde::Deserialize>::deserialize(d)?;
                <$T as $crate::enumeration::Enumeration>::VARIANTS
                    .iter()
                    .find(|v| v.name == s)
                    .map(|v| v.value)
                    .ok_or_else(|| {
                        <D::Error as ::serde::de::Error>::unknown_variant(
                            &s,
                            <$T as $crate::enumeration::Enumeration>::NAMES,
                        )
                    })
            }
        }

        $crate::__enumeration_clap!($T; $( $V )+ $( $( $U )+ )?);
    };
}

#[cfg(test)]
mod tests {
    use super::*;

    crate::enumeration! {
        /// A test enumeration.
        enum Mode: "test mode" {
            #[default]
            A = "a": "The first.",
            B = "b_b": "The second.",
            ;
            C = "c": "No code.",
        }
    }

    #[test]
    fn table_names_codes_and_round_trips() {
        assert_eq!(Mode::default(), Mode::A);
        assert_eq!(Mode::NAMES, &["a", "b_b", "c"]);
        assert_eq!(Mode::CODE_NAMES, &["a", "b_b"]);
        assert_eq!(Mode::B.code(), Some(1));
        assert_eq!(Mode::C.code(), None);
        assert_eq!(Mode::from_code(1), Some(Mode::B));
        assert_eq!(Mode::from_code(2), None);
        assert_eq!(Mode::from_code(-1), None);
        assert_eq!(Mode::from_name("B_B"), Some(Mode::B));
        assert_eq!(Mode::codes_text(), "0=a, 1=b_b");
        assert_eq!(Mode::C.description(), "No code.");
        assert_eq!(Mode::TABLE.type_name, "Mode");
        assert_eq!(Mode::TABLE.code_names, Mode::CODE_NAMES);
        let items: Vec<(&str, u32)> = Mode::TABLE.items.iter().map(|i| (i.name, i.code)).collect();
        assert_eq!(items, [("a", 0), ("b_b", 1)], "the coded variants only, in code order");
        assert_eq!(Mode::TABLE.items[1].description, "The second.");
        for m in Mode::all() {
            assert_eq!(m.variant().value, m);
            assert_eq!(m.to_string().parse::<Mode>(), Ok(m));
            let json = serde_json::to_string(&m).unwrap();
            assert_eq!(serde_json::from_str::<Mode>(&json).unwrap(), m);
        }
        let e = "z".parse::<Mode>().unwrap_err();
        assert_eq!(e.to_string(), "unknown test mode `z` (allowed: a, b_b, c)");
        // serde stays exact (as `rename_all` was) and names what it expects.
        let e = serde_json::from_str::<Mode>("\"B_B\"").unwrap_err().to_string();
        assert!(e.contains("unknown variant `B_B`, expected one of `a`, `b_b`, `c`"), "{e}");
    }
}
