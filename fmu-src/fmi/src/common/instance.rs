//! One FMU instance, the same for both FMI versions: its calls checked against the state
//! machine ([`crate::phase`]; the masks are the version's), time bookkeeping
//! ([`crate::clock`]) and the get/set dispatch over the variable table. No physics here: every
//! number comes from [`caev_core::Model`].

use super::clock::{time_tolerance, Clock};
use super::logging::{Category, Logger};
use super::phase::Phase;
use super::status::{Status, Version};
use super::variables::{Access, Causality, Type, Variable, TABLE};
use caev_core::{Inputs, Model, ModelError, Outputs, ParamError, Params};

/// Marks a live instance (first field, checked on every call).
pub const INSTANCE_MAGIC: u64 = 0x5345_4355_5245_4341; // "SECURECA"

/// Why a call failed: the status to return and the message to log.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    pub status: Status,
    pub message: String,
}

impl Failure {
    pub fn error(message: impl Into<String>) -> Failure {
        Failure { status: Status::Error, message: message.into() }
    }
    pub fn discard(message: impl Into<String>) -> Failure {
        Failure { status: Status::Discard, message: message.into() }
    }
    pub fn fatal(message: impl Into<String>) -> Failure {
        Failure { status: Status::Fatal, message: message.into() }
    }
    pub fn warning(message: impl Into<String>) -> Failure {
        Failure { status: Status::Warning, message: message.into() }
    }
}

impl From<ParamError> for Failure {
    fn from(e: ParamError) -> Failure {
        Failure::error(e.to_string())
    }
}

/// Building a model fails on its parameters (or a policy mode without a policy): an error.
impl From<ModelError> for Failure {
    fn from(e: ModelError) -> Failure {
        Failure::error(e.to_string())
    }
}

pub type Res<T = Status> = Result<T, Failure>;

/// A live FMU instance. `#[repr(C)]` so that `magic` is the first word behind the handle.
#[repr(C)]
pub struct Instance {
    magic: u64,
    /// The ABI the instance was created through.
    pub version: Version,
    pub name: String,
    pub logger: Logger,
    pub logging_on: bool,
    pub phase: Phase,
    /// Parameter values as the host set them.
    pub params: Params,
    /// Input values as the host set them.
    pub inputs: Inputs,
    pub t_start: f64,
    pub stop_time: Option<f64>,
    pub model: Model,
    /// `params` or `t_start` differ from what `model` was built with.
    pub model_stale: bool,
    /// `inputs` not yet handed to `model`.
    pub inputs_pending: bool,
    pub clock: Clock,
    pub last_successful_time: f64,
    outputs: Option<Outputs>,
}

impl Instance {
    pub fn new(version: Version, name: &str, logger: Logger, logging_on: bool) -> Res<Instance> {
        let model = Model::with_start(Params::default(), 0.0, None)
            .map_err(|e| Failure::fatal(format!("the default parameters are invalid: {e}")))?;
        Ok(Instance {
            magic: INSTANCE_MAGIC,
            version,
            name: name.to_string(),
            logger,
            logging_on,
            phase: Phase::Instantiated,
            params: Params::default(),
            inputs: start_inputs(),
            t_start: 0.0,
            stop_time: None,
            model,
            model_stale: false,
            inputs_pending: false,
            clock: Clock::new(0.0),
            last_successful_time: 0.0,
            outputs: None,
        })
    }

    /// The instance behind an FMI handle, if the handle is non-null, aligned and carries the
    /// instance mark.
    ///
    /// # Safety
    /// `c` must be null or a handle returned by an instantiate function and not yet freed.
    pub unsafe fn from_handle<'a>(c: *mut std::ffi::c_void) -> Option<&'a mut Instance> {
        let p = c as *mut Instance;
        if p.is_null() || !p.is_aligned() {
            return None;
        }
        // SAFETY: per the contract, p points to a live Instance; the magic check catches the
        // common host bugs (a stale or foreign handle whose memory was not yet reused).
        let inst = unsafe { &mut *p };
        (inst.magic == INSTANCE_MAGIC).then_some(inst)
    }

    /// Invalidate the handle's mark before the memory is freed.
    pub fn unmark(&mut self) {
        self.magic = 0;
    }

    /// Run one FMI call: state check, body, and the status/phase bookkeeping of failures.
    pub fn call(&mut self, func: &str, allowed: u32, body: impl FnOnce(&mut Self) -> Res) -> Status {
        #[cfg(test)]
        crate::test_hooks::maybe_panic(func);
        if self.logger.enabled(Category::All) {
            let state = self.phase.label(self.version);
            self.logger.log(Status::Ok, Category::All, &format!("{func} (state {state})"));
        }
        if self.phase == Phase::Fatal {
            let f = Failure::error(format!(
                "{func}: the instance had a fatal error; only {} is possible",
                self.version.func("FreeInstance")
            ));
            return self.fail(func, f);
        }
        if allowed & self.phase.bit() == 0 {
            let f = Failure::error(format!(
                "illegal call sequence: {func} is not allowed in state {}",
                self.phase.label(self.version)
            ));
            return self.fail(func, f);
        }
        match body(self) {
            Ok(s) => s,
            Err(f) => self.fail(func, f),
        }
    }

    /// Log a failure and apply its consequence: an error moves the instance to Terminated,
    /// a fatal error ends it.
    pub fn fail(&mut self, func: &str, f: Failure) -> Status {
        let msg =
            if f.message.starts_with(func) { f.message.clone() } else { format!("{func}: {}", f.message) };
        self.logger.log(f.status, Category::for_status(f.status), &msg);
        match f.status {
            Status::Error if self.phase != Phase::Fatal => self.phase = Phase::Terminated,
            Status::Fatal => self.phase = Phase::Fatal,
            _ => {}
        }
        f.status
    }

    pub fn event(&self, message: &str) {
        self.logger.log(Status::Ok, Category::Events, message);
    }

    /// Back to the state right after instantiation.
    pub fn reset(&mut self) -> Res<()> {
        let fresh = Instance::new(self.version, &self.name, Logger::silent(self.version), self.logging_on)?;
        self.phase = fresh.phase;
        self.params = fresh.params;
        self.inputs = fresh.inputs;
        self.t_start = fresh.t_start;
        self.stop_time = fresh.stop_time;
        self.model = fresh.model;
        self.model_stale = false;
        self.inputs_pending = false;
        self.clock = fresh.clock;
        self.last_successful_time = fresh.last_successful_time;
        self.outputs = None;
        self.logger.reset(self.logging_on);
        Ok(())
    }

    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Res<()> {
        if !start.is_finite() {
            return Err(Failure::error(format!("startTime = {start} must be finite")));
        }
        if let Some(s) = stop {
            if !(s.is_finite() && s >= start) {
                return Err(Failure::error(format!(
                    "stopTime = {s} must be finite and >= startTime = {start}"
                )));
            }
        }
        if start != self.t_start {
            self.t_start = start;
            self.model_stale = true;
        }
        self.stop_time = stop;
        self.clock = Clock::new(start);
        self.last_successful_time = start;
        Ok(())
    }

    pub fn exit_initialization_mode(&mut self) -> Res<()> {
        self.sync()?;
        self.model
            .outputs()
            .map_err(|e| Failure::error(format!("the initial state cannot be evaluated: {e}")))?;
        self.phase = Phase::StepComplete;
        self.clock = Clock::new(self.t_start);
        self.last_successful_time = self.t_start;
        Ok(())
    }

    /// Bring the model up to date with the host's parameters and inputs.
    fn sync(&mut self) -> Res<()> {
        if self.model_stale {
            let mut model = Model::with_start(self.params, self.t_start, None)?;
            if self.phase.initialized() {
                // A tunable parameter changed: keep the trajectory, re-derive the rest.
                model.restore(&self.model.snapshot().with_stale_aux());
            } else {
                self.inputs_pending = true;
            }
            self.model = model;
            self.model_stale = false;
            self.outputs = None;
        }
        if self.inputs_pending {
            self.model.set_inputs(self.inputs).map_err(|e| Failure::error(e.to_string()))?;
            if !self.phase.initialized() {
                // The initial state depends on the inputs (the external leader's speed).
                self.model.initialize();
            }
            self.inputs_pending = false;
            self.outputs = None;
        }
        Ok(())
    }

    fn outputs(&mut self) -> Res<&Outputs> {
        if self.outputs.is_none() {
            self.sync()?;
            let o = self.model.outputs().map_err(|e| {
                Failure::error(format!("the outputs cannot be evaluated at t = {} s: {e}", self.model.time()))
            })?;
            self.outputs = Some(o);
        }
        // Just filled above.
        self.outputs.as_ref().ok_or_else(|| Failure::fatal("output cache empty"))
    }

    /// The variable behind `vr`, if its type is one the calling function (`accessor`, e.g.
    /// `fmi2GetInteger`, which reads Integer and Enumeration variables) accepts.
    fn lookup(&self, vr: u32, accepts: &[Type], accessor: &str) -> Res<&'static Variable> {
        let v = TABLE
            .get(vr)
            .filter(|v| v.declared_in(self.version))
            .ok_or_else(|| Failure::error(format!("value reference {vr} is not a variable of this FMU")))?;
        if !accepts.contains(&v.ty) {
            let types: Vec<&str> = accepts.iter().map(|t| t.name(self.version)).collect();
            return Err(Failure::error(format!(
                "`{}` (value reference {vr}) is of type {}; {accessor} reads and writes {} variables",
                v.name,
                v.ty.name(self.version),
                types.join(" and ")
            )));
        }
        Ok(v)
    }

    /// The instance's time: the model's once initialized, else the start time.
    pub fn time(&self) -> f64 {
        if self.phase.initialized() {
            self.model.time()
        } else {
            self.t_start
        }
    }

    /// Read variables as f64 (Integer, Boolean and Enumeration variables hold exact small
    /// integers). Before initialization the calculated outputs have no value (FMI 3.0 allows
    /// reading start values in Instantiated).
    pub fn get(
        &mut self,
        vrs: &[u32],
        accepts: &[Type],
        accessor: &str,
        out: &mut dyn FnMut(usize, f64),
    ) -> Res {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.lookup(vr, accepts, accessor)?;
            let x = match v.access {
                Access::Param { get, .. } => get(&self.params),
                Access::Input { get, .. } => get(&self.inputs),
                Access::Output { .. } if self.phase == Phase::Instantiated => {
                    return Err(Failure::error(format!(
                        "output `{}` (value reference {vr}) is calculated in initialization and has \
                         no value before {}",
                        v.name,
                        self.version.func("EnterInitializationMode")
                    )))
                }
                Access::Output { get, .. } => get(self.outputs()?),
                Access::Time => self.time(),
            };
            out(k, x);
        }
        Ok(Status::Ok)
    }

    /// Write variables, checking causality, the phase and each value's range.
    pub fn set(
        &mut self,
        vrs: &[u32],
        accepts: &[Type],
        accessor: &str,
        value: &dyn Fn(usize) -> f64,
    ) -> Res {
        for (k, &vr) in vrs.iter().enumerate() {
            let v = self.lookup(vr, accepts, accessor)?;
            let x = value(k);
            let kind = v.causality.name();
            if !v.is_settable_before_init() {
                let article = if kind.starts_with(['a', 'e', 'i', 'o', 'u']) { "an" } else { "a" };
                return Err(Failure::error(format!(
                    "`{}` (value reference {vr}) is {article} {kind} variable and cannot be set",
                    v.name
                )));
            }
            if self.phase.initialized() && !v.is_settable_after_init() {
                return Err(Failure::error(format!(
                    "{kind} `{}` (value reference {vr}) is {} and cannot be set after \
                     initialization",
                    v.name,
                    v.variability.name()
                )));
            }
            if !v.accepts(x) {
                let why = if v.causality == Causality::Input && !x.is_finite() {
                    "is not finite".to_string()
                } else {
                    format!("is outside its allowed range {}", v.range_text())
                };
                return Err(Failure::error(format!(
                    "{kind} `{}` (value reference {vr}) = {} {why}",
                    v.name,
                    caev_core::error::short(x)
                )));
            }
            match v.access {
                Access::Param { get, set } => {
                    if get(&self.params) != x {
                        set(&mut self.params, x);
                        self.model_stale = true;
                        self.outputs = None;
                    }
                }
                Access::Input { set, .. } => {
                    set(&mut self.inputs, x);
                    self.inputs_pending = true;
                    self.outputs = None;
                }
                Access::Output { .. } | Access::Time => {}
            }
        }
        Ok(Status::Ok)
    }

    /// `DoStep`: advance the model from `t` by `h`. A model failure is a `Discard` that leaves
    /// the instance in `StepFailed` with `last_successful_time` where the model stopped (each
    /// version's shim maps it to its API).
    pub fn do_step(&mut self, t: f64, h: f64) -> Res {
        if !t.is_finite() {
            return Err(Failure::error(format!("currentCommunicationPoint = {t} is not finite")));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Failure::error(format!("communicationStepSize = {h} must be finite and > 0")));
        }
        let now = self.clock.now();
        if (t - now).abs() > time_tolerance(now, h) {
            return Err(Failure::error(format!(
                "currentCommunicationPoint = {t} s does not match the FMU's time {now} s"
            )));
        }
        let next = self.clock.advanced(h);
        let t_end = next.now();
        if let Some(stop) = self.stop_time {
            if t_end > stop + time_tolerance(stop, h) {
                return Err(Failure::error(format!("a step to {t_end} s goes past stopTime = {stop} s")));
            }
        }
        self.sync()?;
        self.outputs = None;
        let engaged_before = self.model.metrics().limit_engagements;
        let result = self.model.advance_to(t_end);
        let m = self.model.metrics();
        if m.limit_engagements > engaged_before && self.logger.enabled(Category::BmsLimit) {
            let side = match m.limit_side {
                s if s > 0.0 => "now on the discharge side",
                s if s < 0.0 => "now on the charge side",
                _ => "released again by the end of the step",
            };
            let count = m.limit_engagements - engaged_before;
            self.logger.log(
                Status::Warning,
                Category::BmsLimit,
                &format!(
                    "BMS current window engaged {count} time(s) in the step from {now} s to {t_end} s ({side}; the current saturates at the window's edge and the vehicle gets the power the cell can deliver)"
                ),
            );
        }
        match result {
            Ok(()) => {
                self.clock = next;
                self.last_successful_time = t_end;
                Ok(Status::Ok)
            }
            Err(e) => {
                self.last_successful_time = self.model.time();
                // A model condition the host may retry differently (SPEC §11) is a discard; anything
                // else (a non-finite value, bounded work, the time grid, bad input) an error.
                let status = match e {
                    ModelError::Stoichiometry { .. }
                    | ModelError::VoltageWindow { .. }
                    | ModelError::NoPowerSolution { .. }
                    | ModelError::LinkHistory { .. } => Status::Discard,
                    _ => Status::Error,
                };
                if status == Status::Discard {
                    self.phase = Phase::StepFailed;
                }
                Err(Failure {
                    status,
                    message: format!(
                        "the step from {now} s to {t_end} s failed (last successful time {} s): {e}",
                        self.last_successful_time
                    ),
                })
            }
        }
    }

    /// Everything a snapshot needs, for [`crate::snapshot`].
    pub fn snapshot(&self) -> crate::snapshot::Snapshot {
        crate::snapshot::Snapshot {
            version: self.version,
            phase: self.phase,
            params: self.params,
            inputs: self.inputs,
            t_start: self.t_start,
            stop_time: self.stop_time,
            clock: self.clock,
            last_successful_time: self.last_successful_time,
            model_stale: self.model_stale,
            inputs_pending: self.inputs_pending,
            model_params: *self.model.params(),
            model_t_start: self.model.start_time(),
            model_state: self.model.snapshot(),
        }
    }

    pub fn restore(&mut self, s: &crate::snapshot::Snapshot) -> Res<()> {
        if s.version != self.version {
            return Err(Failure::error(format!(
                "the FMU state was taken from an {} instance; this instance uses {}",
                s.version, self.version
            )));
        }
        if *self.model.params() != s.model_params || self.model.start_time() != s.model_t_start {
            self.model = Model::with_start(s.model_params, s.model_t_start, None)?;
        }
        self.model.restore(&s.model_state);
        self.phase = s.phase;
        self.params = s.params;
        self.inputs = s.inputs;
        self.t_start = s.t_start;
        self.stop_time = s.stop_time;
        self.clock = s.clock;
        self.last_successful_time = s.last_successful_time;
        self.model_stale = s.model_stale;
        self.inputs_pending = s.inputs_pending;
        self.outputs = None;
        Ok(())
    }
}

/// The inputs' start values from the table.
pub fn start_inputs() -> Inputs {
    let mut i = Inputs::default();
    for v in TABLE.inputs() {
        if let (Access::Input { set, .. }, Some(s)) = (v.access, v.start) {
            set(&mut i, s);
        }
    }
    i
}
