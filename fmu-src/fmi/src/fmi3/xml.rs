//! The FMI 3.0 dialect of `modelDescription.xml`: `instantiationToken`, one element per
//! variable named by its type (`Float64`, `Int32`, `Boolean`, `Enumeration`),
//! `<EnumerationType>` type definitions and a model structure that refers to variables by value
//! reference.
//!
//! Optional Co-Simulation features, each declared `false` (the tests check that the FMU
//! behaves accordingly):
//! - event mode (`hasEventMode`): the agent sample is a time event inside the model, handled in
//!   `fmi3DoStep` exactly as in FMI 2.0; inputs are held over a communication step, so an
//!   importer that wants to act at the samples chooses communication points on the sample grid
//!   (`defender.sample_time`), which event mode would not improve on. `eventModeUsed = true`
//!   is refused at instantiation.
//! - early return (`mightReturnEarlyFromDoStep`, `canReturnEarlyAfterIntermediateUpdate`):
//!   `fmi3DoStep` always completes the step or stops the simulation; `earlyReturn` is always
//!   `false`, with or without `earlyReturnAllowed`.
//! - intermediate update (`providesIntermediateUpdate`): the callback is never called.
//! - directional and adjoint derivatives, output derivatives (`maxOutputDerivativeOrder = 0`):
//!   the functions log why and return `fmi3Error`.

use crate::common::status::Version;
use crate::common::variables::Variable;
use crate::common::xml::{capitalized, document, guid, type_attributes, variable_attributes, Dialect, Xml};
use crate::common::xml::{DESCRIPTION, MODEL_IDENTIFIER};
use caev_core::enumeration::Table as EnumerationTable;

pub struct Fmi3;

impl Dialect for Fmi3 {
    const VERSION: Version = Version::Fmi3;

    fn root_attributes(&self) -> Vec<(&'static str, String)> {
        vec![
            ("instantiationToken", guid().into()),
            ("description", DESCRIPTION.into()),
            ("version", env!("CARGO_PKG_VERSION").into()),
            ("license", env!("CARGO_PKG_LICENSE").into()),
            ("generationTool", concat!("caev-fmu ", env!("CARGO_PKG_VERSION")).into()),
            ("variableNamingConvention", "structured".into()),
        ]
    }

    fn co_simulation(&self, x: &mut Xml) {
        x.empty(
            "CoSimulation",
            &[
                ("modelIdentifier", MODEL_IDENTIFIER.into()),
                ("needsExecutionTool", "false".into()),
                ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
                ("canGetAndSetFMUState", "true".into()),
                ("canSerializeFMUState", "true".into()),
                ("providesDirectionalDerivatives", "false".into()),
                ("providesAdjointDerivatives", "false".into()),
                ("providesPerElementDependencies", "false".into()),
                ("canHandleVariableCommunicationStepSize", "true".into()),
                ("maxOutputDerivativeOrder", "0".into()),
                ("providesIntermediateUpdate", "false".into()),
                ("mightReturnEarlyFromDoStep", "false".into()),
                ("canReturnEarlyAfterIntermediateUpdate", "false".into()),
                ("hasEventMode", "false".into()),
                ("providesEvaluateDiscreteStates", "false".into()),
            ],
        );
    }

    fn enumeration_type(&self, x: &mut Xml, t: &EnumerationTable) {
        x.start("EnumerationType", &[("name", t.type_name.into()), ("description", capitalized(t.what))]);
        for i in t.items {
            x.empty(
                "Item",
                &[
                    ("name", i.name.into()),
                    ("value", i.code.to_string()),
                    ("description", i.description.into()),
                ],
            );
        }
        x.end("EnumerationType");
    }

    fn variable(&self, x: &mut Xml, v: &Variable, _index: usize) {
        let mut attrs = variable_attributes(v);
        attrs.extend(type_attributes(v, Version::Fmi3));
        x.empty(v.ty.name(Version::Fmi3), &attrs);
    }

    fn unknown(
        &self,
        x: &mut Xml,
        v: &Variable,
        deps: Option<&[&Variable]>,
        initial: bool,
        _index: &dyn Fn(&Variable) -> usize,
    ) {
        let mut a = vec![("valueReference", v.vr.to_string())];
        if let Some(deps) = deps {
            a.push(("dependencies", deps.iter().map(|d| d.vr.to_string()).collect::<Vec<_>>().join(" ")));
        }
        x.empty(if initial { "InitialUnknown" } else { "Output" }, &a);
    }

    fn structure_groups(&self) -> Option<[&'static str; 2]> {
        None
    }
}

/// The FMI 3.0 `modelDescription.xml`.
pub fn model_description() -> String {
    document(&Fmi3)
}
