//! A fixed-step co-simulation master for SSP systems of FMI 2.0 CS FMUs, over the harness
//! importer: every component is an instance in this process.
//!
//! Semantics (the same as libcosim's fixed-step algorithm, so the two agree):
//! - **Initialisation**: bound parameters and start values are set on the instantiated FMU;
//!   then, in the connections' topological order, each instance enters initialisation mode,
//!   receives its inputs from its sources' initialisation-mode outputs, reports its own
//!   outputs and exits. (libcosim iterates set-inputs / get-outputs once per component over
//!   all components in initialisation mode; on an acyclic graph both end with the same
//!   inputs, which is why a cycle is refused.)
//! - **Step k** (t_k = t₀ + k·h): every instance steps [t_k, t_k + h] with the inputs it holds,
//!   in parallel (Jacobi); only when all have stepped are outputs copied along the
//!   connections. An input therefore holds its source's output at t_k during the step: one
//!   communication step of delay along every connection, whatever the order of the components.

use super::{io, Result, SystemError};
use super::{Component, Kind, Package, SspError, System, Type, Value};
use crate::importer::{Fmu, ImportError, Slave, VarType};
use rayon::prelude::*;
use std::path::Path;

/// A package resolved against its FMUs' model descriptions.
pub struct Loaded {
    pub package: Package,
    /// Distinct FMUs, opened once each.
    fmus: Vec<Fmu>,
    /// Per component (system order): index into `fmus`.
    comp_fmu: Vec<usize>,
    /// Topological order of the components.
    order: Vec<usize>,
}

fn causality_name<C: std::fmt::Debug>(c: &C) -> String {
    format!("{c:?}").to_ascii_lowercase()
}

fn type_matches(connector: Type, var: VarType) -> bool {
    matches!(
        (connector, var),
        (Type::Real, VarType::Real)
            | (Type::Integer, VarType::Integer)
            | (Type::Boolean, VarType::Boolean)
            | (Type::String, VarType::String)
            | (Type::Enumeration, VarType::Enumeration)
            | (Type::Integer, VarType::Enumeration)
    )
}

fn var_type_name(v: VarType) -> &'static str {
    match v {
        VarType::Real => "Real",
        VarType::Integer => "Integer",
        VarType::Boolean => "Boolean",
        VarType::String => "String",
        VarType::Enumeration => "Enumeration",
    }
}

impl Loaded {
    /// Open a `.ssp` (or `.ssd`), check its structure, open every FMU it names and check each
    /// connector, binding and connection against the FMU's variables.
    pub fn open(path: &Path) -> Result<Loaded> {
        let package = Package::open(path)?;
        let sys = &package.system;
        let order = sys.check()?;
        let mut sources: Vec<String> = Vec::new();
        let mut fmus = Vec::new();
        let mut comp_fmu = Vec::new();
        // One folder per call: several packages may be opened at once (threads, processes).
        static OPENED: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
        let serial = OPENED.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
        let tmp = std::env::temp_dir().join(format!("caev-ssp-{}-{serial}", std::process::id()));
        for c in &sys.components {
            if let Some(k) = sources.iter().position(|s| *s == c.source) {
                comp_fmu.push(k);
                continue;
            }
            let bytes = package.fmu_bytes(c)?;
            std::fs::create_dir_all(&tmp).map_err(io(format!("{}: cannot create", tmp.display())))?;
            let file = tmp.join(format!("{}.fmu", sources.len()));
            std::fs::write(&file, bytes).map_err(io(format!("{}: cannot write", file.display())))?;
            let fmu = Fmu::open(&file).map_err(|e| {
                sys.error(c.line, c.describe(), format!("`{}` is not a usable FMU: {e}", c.source))
            });
            let _ = std::fs::remove_file(&file);
            if fmu.is_err() {
                let _ = std::fs::remove_dir(&tmp);
            }
            fmus.push(fmu?);
            comp_fmu.push(sources.len());
            sources.push(c.source.clone());
        }
        let _ = std::fs::remove_dir(&tmp);
        let me = Loaded { package, fmus, comp_fmu, order };
        me.check_against_fmus()?;
        Ok(me)
    }

    pub fn fmu_of(&self, component: usize) -> &Fmu {
        &self.fmus[self.comp_fmu[component]]
    }

    /// The value a component's Real parameter takes: its binding, else the FMU's start value.
    pub fn real_parameter(&self, component: usize, name: &str) -> Option<f64> {
        let c = &self.package.system.components[component];
        match c.bindings.iter().find(|b| b.name == name) {
            Some(b) => Some(b.value.as_f64()),
            None => self.fmu_of(component).variable(name).ok().and_then(|v| v.start),
        }
    }

    fn check_against_fmus(&self) -> Result<(), SspError> {
        let sys = &self.package.system;
        for (k, c) in sys.components.iter().enumerate() {
            let fmu = self.fmu_of(k);
            check_connectors(sys, c, fmu)?;
            check_bindings(sys, c, fmu)?;
        }
        for con in &sys.connections {
            let s = sys.component(&con.start_element).and_then(|c| c.connector(&con.start_connector));
            if s.and_then(|s| s.ty) != Some(Type::Real) {
                return Err(sys.error(
                    con.line,
                    con.describe(),
                    "only Real connections are supported by this master",
                ));
            }
        }
        Ok(())
    }
}

/// What to run.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    pub start: f64,
    pub stop: f64,
    /// Communication step [s].
    pub step: f64,
    /// Step the instances of one communication point on rayon's threads.
    pub parallel: bool,
}

/// How a run ended.
#[derive(Debug, Clone)]
pub struct Outcome {
    pub steps: usize,
    pub end_time: f64,
    /// The instance and message of a failed step (outputs before it were observed).
    pub error: Option<String>,
}

/// One instance and its buffers.
struct Unit<'a> {
    name: String,
    slave: Slave<'a>,
    in_vrs: Vec<u32>,
    in_vals: Vec<f64>,
    out_vrs: Vec<u32>,
    out_vals: Vec<f64>,
}

// SAFETY: FMI 2.0 lets an instance be called from any thread as long as calls to one instance
// never overlap; a `Unit` is only ever used by the one thread that holds `&mut` to it. The
// `Fmu` a slave borrows is only read (names, value references) while units are stepped.
unsafe impl Send for Unit<'_> {}

impl Unit<'_> {
    fn step(&mut self, t: f64, h: f64) -> Result<(), ImportError> {
        if !self.in_vrs.is_empty() {
            self.slave.set_reals(&self.in_vrs, &self.in_vals)?;
        }
        self.slave.do_step_at(t, h)?;
        self.slave.get_reals(&self.out_vrs, &mut self.out_vals)
    }
}

/// The recorded values at one communication point, by component (system order) and record index.
pub struct Frame<'a, 'b> {
    units: &'b [Unit<'a>],
}

impl Frame<'_, '_> {
    pub fn get(&self, component: usize, record: usize) -> f64 {
        self.units[component].out_vals[record]
    }
}

/// Run the system; `record` names Real variables read from every component after every step
/// (and at the start), handed to `observe(t, frame)`.
pub fn run(
    loaded: &Loaded,
    opts: &Options,
    record: &[&str],
    observe: impl FnMut(f64, &Frame) -> Result<()>,
) -> Result<Outcome> {
    run_driven(loaded, opts, &[], record, observe)
}

/// A time function the master feeds to an unconnected Real input of one component: the input
/// holds `value(t_k)` during step k (and `value(t₀)` in initialisation), as a connection's
/// input holds its source's output at t_k. This is not part of the package (SSP 1.0 has no
/// signal source): the caller that builds the run supplies it.
pub struct Source {
    /// Component index (system order).
    pub component: usize,
    /// The input's variable name.
    pub input: String,
    pub value: Box<dyn Fn(f64) -> f64 + Send + Sync>,
}

/// [`run`] with `sources` driving inputs of the components.
pub fn run_driven(
    loaded: &Loaded,
    opts: &Options,
    sources: &[Source],
    record: &[&str],
    mut observe: impl FnMut(f64, &Frame) -> Result<()>,
) -> Result<Outcome> {
    let n = steps(opts)?;
    let mut units = instantiate(loaded, record)?;
    let transfers = transfers(loaded, &units)?;
    let driven = drive(loaded, sources, &mut units)?;
    for &(s, u, p) in &driven {
        units[u].in_vals[p] = (sources[s].value)(opts.start);
    }
    initialise(loaded, opts, &mut units, &transfers)?;
    observe(opts.start, &Frame { units: &units })?;
    let min_len = (units.len() / (4 * rayon::current_num_threads().max(1))).max(1);
    for k in 0..n {
        let t = opts.start + k as f64 * opts.step;
        for &(s, u, p) in &driven {
            units[u].in_vals[p] = (sources[s].value)(t);
        }
        let res = if opts.parallel && units.len() > 1 {
            units
                .par_iter_mut()
                .with_min_len(min_len)
                .try_for_each(|u| u.step(t, opts.step).map_err(|e| format!("instance `{}`: {e}", u.name)))
        } else {
            units
                .iter_mut()
                .try_for_each(|u| u.step(t, opts.step).map_err(|e| format!("instance `{}`: {e}", u.name)))
        };
        if let Err(e) = res {
            return Ok(Outcome { steps: k, end_time: t, error: Some(e) });
        }
        for &(s, sp, d, dp) in &transfers {
            let v = units[s].out_vals[sp];
            units[d].in_vals[dp] = v;
        }
        observe(opts.start + (k + 1) as f64 * opts.step, &Frame { units: &units })?;
    }
    for u in &mut units {
        u.slave.terminate()?;
    }
    Ok(Outcome { steps: n, end_time: opts.stop, error: None })
}

/// Each source's (source, unit, position in its in_vals): the input is added to the unit's
/// inputs; it must be a Real input of the component's FMU that no connection ends at.
fn drive(loaded: &Loaded, sources: &[Source], units: &mut [Unit<'_>]) -> Result<Vec<(usize, usize, usize)>> {
    let sys = &loaded.package.system;
    let mut driven = Vec::with_capacity(sources.len());
    for (k, s) in sources.iter().enumerate() {
        let c = sys.components.get(s.component).ok_or_else(|| {
            SystemError::Invalid(format!(
                "a driven input names component {} of a system of {}",
                s.component,
                sys.components.len()
            ))
        })?;
        let v = loaded.fmu_of(s.component).variable(&s.input)?;
        let input = matches!(v.causality, crate::importer::Causality::Input);
        if v.kind != VarType::Real || !input {
            return Err(SystemError::Invalid(format!(
                "`{}` of `{}` is driven by the master, so it must be a Real input (it is {} {})",
                s.input,
                c.name,
                var_type_name(v.kind),
                causality_name(&v.causality)
            )));
        }
        let u = &mut units[s.component];
        if u.in_vrs.contains(&v.value_reference) {
            return Err(SystemError::Invalid(format!(
                "`{}` of `{}` is driven twice (by a connection or another source)",
                s.input, c.name
            )));
        }
        u.in_vrs.push(v.value_reference);
        u.in_vals.push(0.0);
        driven.push((k, s.component, u.in_vrs.len() - 1));
    }
    Ok(driven)
}

/// The number of communication steps, which must fill [start, stop] exactly.
fn steps(opts: &Options) -> Result<usize> {
    crate::limits::check_step("step", opts.step).map_err(SystemError::Invalid)?;
    let span = opts.stop - opts.start;
    crate::limits::check_run("the co-simulation", span, opts.step, usize::MAX)
        .map_err(SystemError::Invalid)?;
    let n = (span / opts.step).round();
    if !(span >= 0.0) || (n * opts.step - span).abs() > 1e-9 * span.abs().max(1.0) {
        return Err(SystemError::Invalid(format!(
            "stop time {} s − start {} s is not a whole number of steps of {} s",
            opts.stop, opts.start, opts.step
        )));
    }
    Ok(n as usize)
}

/// One instance per component with its bindings set, and its buffers: the recorded outputs and
/// those its connections start at, the inputs they end at.
fn instantiate<'a>(loaded: &'a Loaded, record: &[&str]) -> Result<Vec<Unit<'a>>> {
    let sys = &loaded.package.system;
    let mut units = Vec::with_capacity(sys.components.len());
    for (k, c) in sys.components.iter().enumerate() {
        let fmu = loaded.fmu_of(k);
        let mut slave =
            fmu.instantiate(&c.name, false).map_err(|e| sys.error(c.line, c.describe(), e.to_string()))?;
        for b in &c.bindings {
            slave
                .set(&b.name, b.value.as_f64())
                .map_err(|e| sys.error(b.line, b.describe(&c.name), e.to_string()))?;
        }
        let mut out_vrs =
            slave.real_refs(record).map_err(|e| sys.error(c.line, c.describe(), e.to_string()))?;
        for con in sys.connections.iter().filter(|x| x.start_element == c.name) {
            let vr = fmu.variable(&con.start_connector)?.value_reference;
            if !out_vrs.contains(&vr) {
                out_vrs.push(vr);
            }
        }
        let in_vrs: Vec<u32> = sys
            .connections
            .iter()
            .filter(|x| x.end_element == c.name)
            .map(|x| fmu.variable(&x.end_connector).map(|v| v.value_reference))
            .collect::<Result<_, _>>()?;
        units.push(Unit {
            name: c.name.clone(),
            slave,
            in_vals: vec![0.0; in_vrs.len()],
            in_vrs,
            out_vals: vec![0.0; out_vrs.len()],
            out_vrs,
        });
    }
    Ok(units)
}

/// A connection's copy: (source unit, position in its out_vals, destination unit, position in
/// its in_vals).
type Transfer = (usize, usize, usize, usize);

/// The copies the connections make after every step.
fn transfers(loaded: &Loaded, units: &[Unit<'_>]) -> Result<Vec<Transfer>> {
    let sys = &loaded.package.system;
    let mut transfers = Vec::with_capacity(sys.connections.len());
    for con in &sys.connections {
        let s = sys.components.iter().position(|c| c.name == con.start_element).unwrap_or(0);
        let d = sys.components.iter().position(|c| c.name == con.end_element).unwrap_or(0);
        let svr = loaded.fmu_of(s).variable(&con.start_connector)?.value_reference;
        let dvr = loaded.fmu_of(d).variable(&con.end_connector)?.value_reference;
        let sp = units[s].out_vrs.iter().position(|&v| v == svr).unwrap_or(0);
        let dp = units[d].in_vrs.iter().position(|&v| v == dvr).unwrap_or(0);
        transfers.push((s, sp, d, dp));
    }
    Ok(transfers)
}

/// Initialisation in the connections' topological order: each instance gets its sources'
/// initial outputs as inputs before it leaves initialisation mode.
fn initialise(loaded: &Loaded, opts: &Options, units: &mut [Unit<'_>], transfers: &[Transfer]) -> Result<()> {
    for &k in &loaded.order {
        let Unit { slave, in_vrs, in_vals, out_vrs, out_vals, name } = &mut units[k];
        slave
            .initialize(opts.start, Some(opts.stop), |s| {
                if !in_vrs.is_empty() {
                    s.set_reals(in_vrs, in_vals)?;
                }
                s.get_reals(out_vrs, out_vals)
            })
            .map_err(|source| SystemError::Initialise { name: name.clone(), source })?;
        for &(s, sp, d, dp) in transfers.iter().filter(|x| x.0 == k) {
            let v = units[s].out_vals[sp];
            units[d].in_vals[dp] = v;
        }
    }
    Ok(())
}

/// Each connector of `c` is a variable of its FMU with the same causality and a matching type.
fn check_connectors(sys: &System, c: &Component, fmu: &Fmu) -> Result<(), SspError> {
    for con in &c.connectors {
        let el = con.describe(&c.name);
        let v = fmu.variable(&con.name).map_err(|_| {
            sys.error(
                con.line,
                el.clone(),
                format!("unknown variable: `{}` has no variable `{}`", c.source, con.name),
            )
        })?;
        let caus = causality_name(&v.causality);
        let want = match con.kind {
            Kind::Input => "input",
            Kind::Output => "output",
            Kind::Parameter => "parameter",
            Kind::CalculatedParameter => "calculatedparameter",
            Kind::Inout => "(none: FMI 2.0 has no inout variables)",
        };
        if caus != want {
            return Err(sys.error(
                con.line,
                el,
                format!(
                    "causality mismatch: kind `{}` but the FMU's `{}` has causality {caus}",
                    con.kind.name(),
                    con.name
                ),
            ));
        }
        let ty = con.ty.unwrap_or(Type::Real);
        if !type_matches(ty, v.kind) {
            return Err(sys.error(
                con.line,
                el,
                format!(
                    "type mismatch: the connector is ssc:{} but the FMU's `{}` is {}",
                    ty.name(),
                    con.name,
                    var_type_name(v.kind)
                ),
            ));
        }
    }
    Ok(())
}

/// Each binding of `c` sets a parameter or input of its FMU with a value of its type.
fn check_bindings(sys: &System, c: &Component, fmu: &Fmu) -> Result<(), SspError> {
    for b in &c.bindings {
        let el = b.describe(&c.name);
        let v = fmu.variable(&b.name).map_err(|_| {
            sys.error(
                b.line,
                el.clone(),
                format!("unknown variable: `{}` has no variable `{}`", c.source, b.name),
            )
        })?;
        let caus = causality_name(&v.causality);
        if caus != "parameter" && caus != "input" {
            return Err(sys.error(
                b.line,
                el,
                format!(
                    "causality mismatch: `{}` has causality {caus}; only parameters and inputs take a value",
                    b.name
                ),
            ));
        }
        if !type_matches(b.value.ty(), v.kind) {
            return Err(sys.error(
                b.line,
                el,
                format!(
                    "type mismatch: bound as ssv:{} but the FMU's `{}` is {}",
                    b.value.ty().name(),
                    b.name,
                    var_type_name(v.kind)
                ),
            ));
        }
        if let Value::Real(x) = b.value {
            if !x.is_finite() {
                return Err(sys.error(b.line, el, "the value must be finite"));
            }
        }
    }
    Ok(())
}
