//! The FMI 2.0 dialect of `modelDescription.xml`: `guid`, `<ScalarVariable>` elements with a
//! typed child, `<SimpleType><Enumeration>` type definitions and a model structure that refers
//! to variables by their 1-based index.
//!
//! The modes are `Integer` variables, not `Enumeration`: libcosim and Ecos ignore FMI 2.0
//! Enumeration variables (libcosim: "FMI 2.0 Enumeration variable type not supported,
//! variable … will be ignored"; Ecos: "No variable named 'defender.mode' of type int"), so
//! neither could set `defender.mode` or `leader.profile`. Their enumeration types are still
//! declared in `<TypeDefinitions>`, and which mode has which type is a vendor annotation,
//! `<VendorAnnotations><Tool name="SecureCaev"><EnumerationVariables><Variable
//! name="defender.mode" declaredType="DefenderMode"/>…`: the standard's place for tool data,
//! which every importer the tests use reads or skips (the `fmi` crate refuses `<Annotations>` in
//! a `<ScalarVariable>`, which the standard allows).

use crate::common::status::Version;
use crate::common::variables::{Variable, TABLE};
use crate::common::xml::{
    capitalized, document, guid, type_attributes, variable_attributes, Dialect, Xml, MODEL_IDENTIFIER,
};
use caev_core::enumeration::Table as EnumerationTable;

pub struct Fmi2;

/// The tool name of the vendor annotation that names the modes' enumeration types.
pub const TOOL: &str = "SecureCaev";

impl Dialect for Fmi2 {
    const VERSION: Version = Version::Fmi2;

    fn root_attributes(&self) -> Vec<(&'static str, String)> {
        vec![
            ("guid", guid().into()),
            ("description", crate::common::xml::DESCRIPTION.into()),
            ("version", env!("CARGO_PKG_VERSION").into()),
            ("license", env!("CARGO_PKG_LICENSE").into()),
            ("generationTool", concat!("caev-fmu ", env!("CARGO_PKG_VERSION")).into()),
            ("variableNamingConvention", "structured".into()),
            ("numberOfEventIndicators", "0".into()),
        ]
    }

    fn co_simulation(&self, x: &mut Xml) {
        x.empty(
            "CoSimulation",
            &[
                ("modelIdentifier", MODEL_IDENTIFIER.into()),
                ("needsExecutionTool", "false".into()),
                ("canHandleVariableCommunicationStepSize", "true".into()),
                ("canInterpolateInputs", "false".into()),
                ("maxOutputDerivativeOrder", "0".into()),
                ("canRunAsynchronuously", "false".into()),
                ("canBeInstantiatedOnlyOncePerProcess", "false".into()),
                ("canNotUseMemoryManagementFunctions", "true".into()),
                ("canGetAndSetFMUstate", "true".into()),
                ("canSerializeFMUstate", "true".into()),
                ("providesDirectionalDerivative", "false".into()),
            ],
        );
    }

    fn enumeration_type(&self, x: &mut Xml, t: &EnumerationTable) {
        x.start("SimpleType", &[("name", t.type_name.into()), ("description", capitalized(t.what))]);
        x.start("Enumeration", &[]);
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
        x.end("Enumeration");
        x.end("SimpleType");
    }

    fn variable(&self, x: &mut Xml, v: &Variable, index: usize) {
        x.comment(&format!(" index {index} "));
        x.start("ScalarVariable", &variable_attributes(v));
        x.empty(v.ty.name(Version::Fmi2), &type_attributes(v, Version::Fmi2));
        x.end("ScalarVariable");
    }

    fn unknown(
        &self,
        x: &mut Xml,
        v: &Variable,
        deps: Option<&[&Variable]>,
        _initial: bool,
        index: &dyn Fn(&Variable) -> usize,
    ) {
        let mut a = vec![("index", index(v).to_string())];
        if let Some(deps) = deps {
            a.push(("dependencies", deps.iter().map(|d| index(d).to_string()).collect::<Vec<_>>().join(" ")));
        }
        x.empty("Unknown", &a);
    }

    fn structure_groups(&self) -> Option<[&'static str; 2]> {
        Some(["Outputs", "InitialUnknowns"])
    }

    /// The modes' enumeration types (see the module documentation).
    fn before_variables(&self, x: &mut Xml) {
        x.start("VendorAnnotations", &[]);
        x.start("Tool", &[("name", TOOL.into())]);
        x.start("EnumerationVariables", &[]);
        for v in TABLE.vars.iter().filter(|v| v.declared_in(Version::Fmi2)) {
            if let Some(t) = v.enumeration {
                x.empty("Variable", &[("name", v.name.into()), ("declaredType", t.type_name.into())]);
            }
        }
        x.end("EnumerationVariables");
        x.end("Tool");
        x.end("VendorAnnotations");
    }
}

/// The FMI 2.0 `modelDescription.xml`.
pub fn model_description() -> String {
    document(&Fmi2)
}
