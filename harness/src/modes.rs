//! The core's enumerations as the harness uses them: the subsets its commands accept, their
//! command-line parsers and the one lookup of a mode's FMU code ([`code`], with the forms the
//! start values and the result files write, [`start`] and [`key`]). Names, codes and
//! descriptions come from `caev_core` (declared once there); the FMU parameter is set with
//! [`crate::importer::Slave::set_enum`].

use caev_core::enumeration::{Enumeration, UnknownName};
use caev_core::leader::LeaderProfile;
use caev_core::DefenderMode;

/// A mode without an FMU code (an in-process policy): it cannot be set through the FMU.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{what} `{name}` has no FMU code (it cannot be set through the FMU)")]
pub struct NoCode {
    pub what: &'static str,
    pub name: &'static str,
}

/// The FMU code of a mode (the value of its enumeration-like Integer parameter).
pub fn code<T: Enumeration>(v: T) -> Result<u32, NoCode> {
    v.code().ok_or(NoCode { what: T::WHAT, name: v.name() })
}

/// The start value `(name, code)` that sets the parameter `name` to the mode `v`.
pub fn start<T: Enumeration>(name: &str, v: T) -> Result<(String, f64), NoCode> {
    Ok((name.to_string(), f64::from(code(v)?)))
}

/// A mode as the result files and resume keys write it: its code, or its name where it has
/// none.
pub fn key<T: Enumeration>(v: T) -> String {
    code(v).map_or_else(|_| v.name().to_string(), |c| c.to_string())
}

/// Defender modes a run through the FMU can use on its own: every coded mode except
/// `external`, which needs an agent at the `u_rl` input.
pub fn unattended(m: DefenderMode) -> bool {
    m.code().is_some() && m != DefenderMode::External
}

/// Defender modes the FMU can select (every coded mode, `external` included).
pub fn in_fmu(m: DefenderMode) -> bool {
    m.code().is_some()
}

/// The FMU's built-in leaders (drive cycles and the constant leader), not `external`.
pub fn built_in(p: LeaderProfile) -> bool {
    p.code().is_some() && p != LeaderProfile::External
}

/// Names of the variants `keep` admits, comma-separated (for messages).
pub fn names<T: Enumeration>(keep: fn(T) -> bool) -> String {
    T::all().filter(|v| keep(*v)).map(|v| v.name()).collect::<Vec<_>>().join(", ")
}

/// The variant named `s` (case-insensitive), if `keep` admits it; the error calls it a `what`
/// and lists the admitted names.
pub fn parse<T: Enumeration>(s: &str, what: &'static str, keep: fn(T) -> bool) -> Result<T, UnknownName> {
    T::from_name(s).filter(|v| keep(*v)).ok_or_else(|| UnknownName {
        what,
        given: s.to_string(),
        allowed: names(keep),
    })
}

/// A clap parser for the variants `keep` admits (case-insensitive; help: each variant's
/// description, from its `clap::ValueEnum`).
pub fn value_parser<T>(keep: fn(T) -> bool) -> impl clap::builder::TypedValueParser<Value = T>
where
    T: Enumeration + clap::ValueEnum + Send + Sync,
{
    use clap::builder::TypedValueParser as _;
    let values = T::all().filter(move |v| keep(*v)).filter_map(|v| v.to_possible_value());
    clap::builder::PossibleValuesParser::new(values)
        .map(|s| T::from_name(&s).expect("a possible value is a variant's name"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn subsets_and_parsing() {
        assert_eq!(names(unattended), "off, baseline, oracle, ppo, ppo_paper");
        assert_eq!(names(in_fmu), "off, baseline, oracle, ppo, external, ppo_paper");
        assert_eq!(names(built_in), "us06, udds, hwfet, constant");
        assert_eq!(parse("PPO_paper", "defender", unattended), Ok(DefenderMode::PpoPaper));
        assert_eq!(parse("US06", "leader", built_in), Ok(LeaderProfile::Us06));
        let e = parse::<DefenderMode>("external", "defender", unattended).unwrap_err().to_string();
        assert_eq!(e, "unknown defender `external` (allowed: off, baseline, oracle, ppo, ppo_paper)");
        assert!(parse::<LeaderProfile>("external", "leader", built_in).is_err());
        assert!(parse::<DefenderMode>("policy", "defender", in_fmu).is_err());
        assert_eq!(parse("External", "defender", in_fmu), Ok(DefenderMode::External));
    }

    #[test]
    fn codes_start_values_and_keys() {
        assert_eq!(code(DefenderMode::PpoPaper), Ok(5));
        assert_eq!(start("defender.mode", LeaderProfile::Hwfet), Ok(("defender.mode".to_string(), 2.0)));
        let e = code(DefenderMode::Policy).unwrap_err();
        assert_eq!(
            e.to_string(),
            "defender mode `policy` has no FMU code (it cannot be set through the FMU)"
        );
        assert_eq!((key(DefenderMode::Oracle), key(DefenderMode::Policy)), ("2".into(), "policy".into()));
    }
}
