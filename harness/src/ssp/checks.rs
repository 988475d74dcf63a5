//! The structural checks of a system that need no FMU, and the order they give.

use super::model::{Connection, Kind, SspError, System, Type};
use std::collections::{HashMap, HashSet};

impl System {
    /// The structural checks that need no FMU: unique names, connections between declared
    /// connectors of existing components, output → input, equal types, one source per input,
    /// and no cycle (the master initialises the components in the connections' topological
    /// order). Returns that order (indices into `components`).
    pub fn check(&self) -> Result<Vec<usize>, SspError> {
        let index = self.check_components()?;
        let mut driven: HashMap<(&str, &str), &Connection> = HashMap::new();
        let mut edges: Vec<Vec<(usize, &Connection)>> = vec![Vec::new(); self.components.len()];
        for con in &self.connections {
            let (s, e) = self.check_connection(con, &index)?;
            if let Some(prev) = driven.insert((con.end_element.as_str(), con.end_connector.as_str()), con) {
                return Err(self.error(
                    con.line,
                    con.describe(),
                    format!(
                        "input `{}.{}` is already driven by {} (line {})",
                        con.end_element,
                        con.end_connector,
                        prev.describe(),
                        prev.line
                    ),
                ));
            }
            edges[s].push((e, con));
        }
        self.topological_order(&edges)
    }

    /// Unique, non-empty component names; per component unique, typed connectors and
    /// parameters bound once. Returns each component's index by name.
    fn check_components(&self) -> Result<HashMap<&str, usize>, SspError> {
        let mut index = HashMap::new();
        for (k, c) in self.components.iter().enumerate() {
            if c.name.is_empty() {
                return Err(self.error(c.line, c.describe(), "empty component name"));
            }
            if index.insert(c.name.as_str(), k).is_some() {
                return Err(self.error(
                    c.line,
                    c.describe(),
                    format!("duplicate component name `{}`", c.name),
                ));
            }
            let mut seen = HashSet::new();
            for con in &c.connectors {
                if !seen.insert(con.name.as_str()) {
                    return Err(self.error(con.line, con.describe(&c.name), "duplicate connector name"));
                }
                if con.ty.is_none() {
                    return Err(self.error(
                        con.line,
                        con.describe(&c.name),
                        "the connector has no type element (ssc:Real, ssc:Integer, ssc:Boolean, ssc:String)",
                    ));
                }
            }
            let mut seen = HashSet::new();
            for b in &c.bindings {
                if !seen.insert(b.name.as_str()) {
                    return Err(self.error(b.line, b.describe(&c.name), "the parameter is bound twice"));
                }
            }
        }
        Ok(index)
    }

    /// A connection between declared connectors of existing components, output → input, of
    /// equal types. Returns the (start, end) component indices.
    fn check_connection(
        &self,
        con: &Connection,
        index: &HashMap<&str, usize>,
    ) -> Result<(usize, usize), SspError> {
        let el = || con.describe();
        let s = *index.get(con.start_element.as_str()).ok_or_else(|| {
            self.error(con.line, el(), format!("unknown instance `{}` (startElement)", con.start_element))
        })?;
        let e = *index.get(con.end_element.as_str()).ok_or_else(|| {
            self.error(con.line, el(), format!("unknown instance `{}` (endElement)", con.end_element))
        })?;
        let sc = self.components[s].connector(&con.start_connector).ok_or_else(|| {
            self.error(
                con.line,
                el(),
                format!("component `{}` declares no connector `{}`", con.start_element, con.start_connector),
            )
        })?;
        let ec = self.components[e].connector(&con.end_connector).ok_or_else(|| {
            self.error(
                con.line,
                el(),
                format!("component `{}` declares no connector `{}`", con.end_element, con.end_connector),
            )
        })?;
        if !matches!(sc.kind, Kind::Output | Kind::Inout | Kind::CalculatedParameter) {
            return Err(self.error(
                con.line,
                el(),
                format!(
                    "causality mismatch: the start connector `{}.{}` is an {} (a connection starts at an output)",
                    con.start_element,
                    con.start_connector,
                    sc.kind.name()
                ),
            ));
        }
        if !matches!(ec.kind, Kind::Input | Kind::Inout) {
            return Err(self.error(
                con.line,
                el(),
                format!(
                    "causality mismatch: the end connector `{}.{}` is a {} (a connection ends at an input)",
                    con.end_element,
                    con.end_connector,
                    ec.kind.name()
                ),
            ));
        }
        if sc.ty != ec.ty {
            return Err(self.error(
                con.line,
                el(),
                format!(
                    "type mismatch: `{}.{}` is {} but `{}.{}` is {}",
                    con.start_element,
                    con.start_connector,
                    sc.ty.map_or("untyped", Type::name),
                    con.end_element,
                    con.end_connector,
                    ec.ty.map_or("untyped", Type::name)
                ),
            ));
        }
        Ok((s, e))
    }

    /// Depth-first topological sort; a back edge is a cycle, reported with its connections.
    fn topological_order(&self, edges: &[Vec<(usize, &Connection)>]) -> Result<Vec<usize>, SspError> {
        #[derive(Clone, Copy, PartialEq)]
        enum Mark {
            New,
            Open,
            Done,
        }
        let n = self.components.len();
        let mut mark = vec![Mark::New; n];
        let mut order = Vec::with_capacity(n);
        // Iterative DFS: (node, next edge, edge that led here).
        for root in 0..n {
            if mark[root] != Mark::New {
                continue;
            }
            let mut stack: Vec<(usize, usize, Option<&Connection>)> = vec![(root, 0, None)];
            mark[root] = Mark::Open;
            while let Some(top) = stack.last_mut() {
                let (v, k) = (top.0, top.1);
                if k < edges[v].len() {
                    top.1 += 1;
                    let (w, con) = edges[v][k];
                    match mark[w] {
                        Mark::New => {
                            mark[w] = Mark::Open;
                            stack.push((w, 0, Some(con)));
                        }
                        Mark::Open => {
                            // The cycle: the path from w's frame to the top, closed by `con`.
                            let from = stack.iter().position(|f| f.0 == w).unwrap_or(0);
                            let mut path: Vec<&Connection> =
                                stack[from + 1..].iter().filter_map(|f| f.2).collect();
                            path.push(con);
                            let mut names = vec![self.components[w].name.clone()];
                            for c in &path {
                                names.push(c.end_element.clone());
                            }
                            let lines: Vec<String> = path.iter().map(|c| c.line.to_string()).collect();
                            return Err(self.error(
                                con.line,
                                con.describe(),
                                format!(
                                    "the connections form a cycle {} (connections on lines {}); the master \
                                     initialises components in the connections' order, which a cycle does not have",
                                    names.join(" → "),
                                    lines.join(", ")
                                ),
                            ));
                        }
                        Mark::Done => {}
                    }
                } else {
                    mark[v] = Mark::Done;
                    order.push(v);
                    stack.pop();
                }
            }
        }
        order.reverse();
        Ok(order)
    }
}
