//! Writing a system description as `.ssd` text.

use super::model::{Component, System, Type};
use std::fmt::Write as _;

/// The name of every inline parameter set written: Ecos applies the sets of one name
/// (`init(parameter_set=…)`), libcosim applies all of them.
pub const PARAMETER_SET: &str = "platoon";
/// The `generationTool` of the descriptions written.
const GENERATION_TOOL: &str = "caev platoon";
const NS_SSD: &str = "http://ssp-standard.org/SSP1/SystemStructureDescription";
const NS_SSC: &str = "http://ssp-standard.org/SSP1/SystemStructureCommon";
const NS_SSV: &str = "http://ssp-standard.org/SSP1/SystemStructureParameterValues";
const NS_OSP: &str = "http://opensimulationplatform.com/SSP/OSPAnnotations";

impl System {
    /// The `.ssd` text.
    pub fn to_xml(&self) -> String {
        let mut s = String::new();
        let esc = |x: &str| quick_xml::escape::escape(x).into_owned();
        // Writing into a String cannot fail.
        let _ = writeln!(s, "<?xml version=\"1.0\" encoding=\"UTF-8\"?>");
        let _ = writeln!(
            s,
            "<ssd:SystemStructureDescription xmlns:ssd=\"{NS_SSD}\" xmlns:ssc=\"{NS_SSC}\" xmlns:ssv=\"{NS_SSV}\" \
             xmlns:osp=\"{NS_OSP}\" version=\"1.0\" name=\"{}\" generationTool=\"{GENERATION_TOOL}\">",
            esc(&self.name)
        );
        let _ = writeln!(s, "  <ssd:System name=\"{}\">", esc(&self.name));
        let _ = writeln!(s, "    <ssd:Elements>");
        for c in &self.components {
            component_xml(&mut s, c);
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
        self.experiment_xml(&mut s);
        let _ = writeln!(s, "</ssd:SystemStructureDescription>");
        s
    }

    /// `ssd:DefaultExperiment`, with OSP's fixed step as an annotation when there is one.
    fn experiment_xml(&self, s: &mut String) {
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
    }
}

/// One `ssd:Component` with its connectors and its inline parameter set.
fn component_xml(s: &mut String, c: &Component) {
    let esc = |x: &str| quick_xml::escape::escape(x).into_owned();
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
        let _ = writeln!(s, "              <ssv:ParameterSet version=\"1.0\" name=\"{PARAMETER_SET}\">");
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
