//! FMU states: what `fmi2GetFMUstate` copies, and its serialized form.
//!
//! A [`Snapshot`] is plain data (the model's [`State`] is `Copy`), so getting and setting a
//! state is a copy and restoring then stepping gives bit-identical outputs.
//!
//! Serialized layout (little endian):
//!
//! | bytes | field |
//! |---|---|
//! | 8 | format tag `SCAEVST\0` |
//! | 4 | format version ([`VERSION`]) |
//! | 8 | payload length |
//! | 8 | checksum: FNV-1a 64 of the tag, version, length and payload |
//! | … | payload: interface GUID, FMI phase, host and model parameters, clock, model state |
//!
//! A blob is untrusted input: [`deserialize`] checks the tag, version, exact length and
//! checksum, then bounds every field (phase code, flags, each parameter against its range,
//! times, the agent-sample counter against the time) before anything is used.

use crate::instance::{time_tolerance, Clock, Phase};
use crate::variables::{Access, Type, TABLE};
use caev_core::battery::VoltageEval;
use caev_core::model::Aux;
use caev_core::noise::NoiseState;
use caev_core::{Inputs, Metrics, Params, State};

pub const TAG: &[u8; 8] = b"SCAEVST\0";
pub const VERSION: u32 = 4;
pub const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// Marks a live FMU state behind an `fmi2FMUstate` handle.
pub const STATE_MAGIC: u64 = 0x4341_4556_5354_4154; // "CAEVSTAT"

/// Everything that defines an instance's future behaviour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    pub phase: Phase,
    pub params: Params,
    pub inputs: Inputs,
    pub t_start: f64,
    pub stop_time: Option<f64>,
    pub clock: Clock,
    pub last_successful_time: f64,
    pub model_stale: bool,
    pub inputs_pending: bool,
    /// What the model was built with (may lag `params` until the next step).
    pub model_params: Params,
    pub model_t_start: f64,
    pub model_state: State,
}

/// The object behind an `fmi2FMUstate` handle.
#[repr(C)]
pub struct FmuState {
    pub magic: u64,
    pub snapshot: Snapshot,
}

impl FmuState {
    pub fn boxed(snapshot: Snapshot) -> Box<FmuState> {
        Box::new(FmuState { magic: STATE_MAGIC, snapshot })
    }

    /// The state behind a handle, if it is non-null, aligned and marked.
    ///
    /// # Safety
    /// `p` must be null or a handle this FMU returned and the host has not freed.
    pub unsafe fn from_handle<'a>(p: *mut std::ffi::c_void) -> Option<&'a mut FmuState> {
        let p = p as *mut FmuState;
        if p.is_null() || !p.is_aligned() {
            return None;
        }
        // SAFETY: per the contract; the mark catches stale and foreign handles.
        let s = unsafe { &mut *p };
        (s.magic == STATE_MAGIC).then_some(s)
    }
}

/// FNV-1a, 64 bit.
pub fn fnv1a64(chunks: &[&[u8]]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for c in chunks {
        for &b in *c {
            h ^= b as u64;
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    h
}

struct Writer(Vec<u8>);

impl Writer {
    fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    fn bool(&mut self, v: bool) {
        self.0.push(v as u8);
    }
    fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|x| self.f64(*x));
    }
    fn params(&mut self, p: &Params) {
        for v in TABLE.params() {
            if let Access::Param { get, .. } = v.access {
                self.f64(get(p));
            }
        }
    }
    fn inputs(&mut self, i: &Inputs) {
        let Inputs { delta_a, delta_i, w_c, a_c, u_rl } = *i;
        self.f64s(&[delta_a, delta_i, w_c, a_c, u_rl]);
    }
    fn state(&mut self, s: &State) {
        // Exhaustive destructuring: a new field in the core's State fails to compile here.
        let State {
            t,
            x,
            inputs,
            t_inputs,
            u_rl,
            r_v_prev,
            next_sample,
            i_guess,
            i_rate,
            k1,
            aux,
            aux_valid,
            window_violations,
            noise,
            metrics,
        } = s;
        self.f64(*t);
        self.f64s(x);
        self.inputs(inputs);
        self.f64s(&[*t_inputs, *u_rl, *r_v_prev]);
        self.u64(*next_sample);
        self.f64s(&[*i_guess, *i_rate]);
        self.f64s(k1);
        let Aux {
            w_c,
            a_c,
            e,
            e_dot,
            u_req,
            u_cmd,
            p_req,
            current,
            current_sensed,
            cell,
            power,
            u,
            v_hat,
            injection,
            a_real,
            limit,
        } = aux;
        self.f64s(&[*w_c, *a_c, *e, *e_dot, *u_req, *u_cmd, *p_req, *current, *current_sensed]);
        let VoltageEval { v, dv_di, cs_n, cs_p, ocv } = cell;
        self.f64s(&[*v, *dv_di, *cs_n, *cs_p, *ocv, *power, *u, *v_hat, *injection, *a_real, *limit]);
        self.bool(*aux_valid);
        self.u64(*window_violations);
        let NoiseState { rng, held } = noise;
        rng.iter().for_each(|r| self.u64(*r));
        self.f64s(held);
        let Metrics {
            min_margin,
            min_margin_time,
            unsafe_time,
            collision,
            collision_time,
            max_abs_e,
            time_e_within_1m,
            duration,
            reward,
            agent_steps,
            peak_abs_current,
            limit_time,
            limit_engagements,
            limit_side,
            stops,
        } = metrics;
        self.f64s(&[*min_margin, *min_margin_time, *unsafe_time]);
        self.bool(*collision);
        self.bool(collision_time.is_some());
        self.f64s(&[collision_time.unwrap_or(0.0), *max_abs_e, *time_e_within_1m, *duration, *reward]);
        self.u64(*agent_steps);
        self.f64(*peak_abs_current);
        self.f64(*limit_time);
        self.u64(*limit_engagements);
        self.f64(*limit_side);
        self.u64(*stops);
    }
}

/// The serialized form of `s`.
pub fn serialize(s: &Snapshot) -> Vec<u8> {
    let mut w = Writer(Vec::with_capacity(10_000));
    w.0.extend_from_slice(&crate::xml::guid_bytes());
    w.u8(s.phase.code());
    w.u8(s.stop_time.is_some() as u8 | (s.model_stale as u8) << 1 | (s.inputs_pending as u8) << 2);
    w.f64s(&[s.t_start, s.stop_time.unwrap_or(0.0), s.clock.base, s.clock.h]);
    w.u64(s.clock.n);
    w.f64(s.last_successful_time);
    w.params(&s.params);
    w.inputs(&s.inputs);
    w.params(&s.model_params);
    w.f64(s.model_t_start);
    w.state(&s.model_state);
    let payload = w.0;
    let len = (payload.len() as u64).to_le_bytes();
    let ver = VERSION.to_le_bytes();
    let sum = fnv1a64(&[TAG, &ver, &len, &payload]).to_le_bytes();
    let mut out = Vec::with_capacity(HEADER_LEN + payload.len());
    out.extend_from_slice(TAG);
    out.extend_from_slice(&ver);
    out.extend_from_slice(&len);
    out.extend_from_slice(&sum);
    out.extend_from_slice(&payload);
    out
}

/// Length of every serialized state of this format version.
pub fn serialized_len() -> usize {
    static LEN: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *LEN.get_or_init(|| {
        let s = Snapshot {
            phase: Phase::Instantiated,
            params: Params::default(),
            inputs: Inputs::default(),
            t_start: 0.0,
            stop_time: None,
            clock: Clock::new(0.0),
            last_successful_time: 0.0,
            model_stale: false,
            inputs_pending: false,
            model_params: Params::default(),
            model_t_start: 0.0,
            model_state: zero_state(),
        };
        serialize(&s).len()
    })
}

fn zero_state() -> State {
    State::zeroed(0.0)
}

struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    fn take(&mut self, n: usize) -> Result<&'a [u8], String> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.b.len());
        match end {
            Some(e) => {
                let s = &self.b[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(format!("the payload ends at byte {} inside a field", self.b.len())),
        }
    }
    fn arr8(&mut self) -> Result<[u8; 8], String> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(a)
    }
    fn f64(&mut self) -> Result<f64, String> {
        Ok(f64::from_le_bytes(self.arr8()?))
    }
    fn u64(&mut self) -> Result<u64, String> {
        Ok(u64::from_le_bytes(self.arr8()?))
    }
    fn u8(&mut self) -> Result<u8, String> {
        Ok(self.take(1)?[0])
    }
    fn bool(&mut self, what: &str) -> Result<bool, String> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("{what} is {b}, not a boolean 0 or 1")),
        }
    }
    fn finite(&mut self, what: &str) -> Result<f64, String> {
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{what} = {v} is not finite"))
        }
    }
    fn f64s(&mut self, out: &mut [f64]) -> Result<(), String> {
        for v in out.iter_mut() {
            *v = self.f64()?;
        }
        Ok(())
    }
    fn params(&mut self, which: &str) -> Result<Params, String> {
        let mut p = Params::default();
        for v in TABLE.params() {
            let x = self.f64()?;
            if !v.accepts(x) {
                return Err(format!(
                    "{which} parameter `{}` = {x} is outside its allowed range {}",
                    v.name,
                    v.range_text()
                ));
            }
            if let Access::Param { set, .. } = v.access {
                set(&mut p, x);
            }
            debug_assert!(v.ty == Type::Real || x.fract() == 0.0);
        }
        Ok(p)
    }
    fn inputs(&mut self) -> Result<Inputs, String> {
        let mut i = Inputs::default();
        for (name, slot) in [
            ("delta_a", &mut i.delta_a),
            ("delta_i", &mut i.delta_i),
            ("w_c", &mut i.w_c),
            ("a_c", &mut i.a_c),
            ("u_rl", &mut i.u_rl),
        ] {
            *slot = self.finite(&format!("input {name}"))?;
        }
        Ok(i)
    }
    fn state(&mut self) -> Result<State, String> {
        let mut s = zero_state();
        s.t = self.finite("model time")?;
        self.f64s(&mut s.x)?;
        s.inputs = self.inputs()?;
        s.t_inputs = self.finite("input time")?;
        s.u_rl = self.f64()?;
        s.r_v_prev = self.f64()?;
        s.next_sample = self.u64()?;
        s.i_guess = self.f64()?;
        s.i_rate = self.f64()?;
        self.f64s(&mut s.k1)?;
        let a = &mut s.aux;
        for slot in [
            &mut a.w_c,
            &mut a.a_c,
            &mut a.e,
            &mut a.e_dot,
            &mut a.u_req,
            &mut a.u_cmd,
            &mut a.p_req,
            &mut a.current,
            &mut a.current_sensed,
            &mut a.cell.v,
            &mut a.cell.dv_di,
            &mut a.cell.cs_n,
            &mut a.cell.cs_p,
            &mut a.cell.ocv,
            &mut a.power,
            &mut a.u,
            &mut a.v_hat,
            &mut a.injection,
            &mut a.a_real,
            &mut a.limit,
        ] {
            *slot = self.f64()?;
        }
        s.aux_valid = self.bool("aux_valid")?;
        s.window_violations = self.u64()?;
        for r in s.noise.rng.iter_mut() {
            *r = self.u64()?;
        }
        if !s.noise.valid() {
            return Err("the noise generator's state is all zero (not a state xoshiro256** can reach)".into());
        }
        for (k, h) in s.noise.held.iter_mut().enumerate() {
            *h = self.finite(&format!("held noise of channel {k}"))?;
        }
        let m = &mut s.metrics;
        m.min_margin = self.f64()?;
        m.min_margin_time = self.f64()?;
        m.unsafe_time = self.f64()?;
        m.collision = self.bool("collision")?;
        let has_time = self.bool("collision_time flag")?;
        let time = self.f64()?;
        m.collision_time = has_time.then_some(time);
        m.max_abs_e = self.f64()?;
        m.time_e_within_1m = self.f64()?;
        m.duration = self.f64()?;
        m.reward = self.f64()?;
        m.agent_steps = self.u64()?;
        m.peak_abs_current = self.f64()?;
        m.limit_time = self.f64()?;
        m.limit_engagements = self.u64()?;
        m.limit_side = self.f64()?;
        if ![0.0, 1.0, -1.0].contains(&m.limit_side) || ![0.0, 1.0, -1.0].contains(&s.aux.limit) {
            return Err(format!("BMS limit side {} / {} is not -1, 0 or 1", m.limit_side, s.aux.limit));
        }
        m.stops = self.u64()?;
        Ok(s)
    }
}

/// Parse and validate a serialized state. Never panics, whatever the bytes.
pub fn deserialize(bytes: &[u8]) -> Result<Snapshot, String> {
    if bytes.len() < HEADER_LEN {
        return Err(format!(
            "a serialized FMU state of {} bytes is shorter than the {HEADER_LEN}-byte header",
            bytes.len()
        ));
    }
    let (head, payload) = bytes.split_at(HEADER_LEN);
    let (tag, rest) = head.split_at(8);
    let (ver, rest) = rest.split_at(4);
    let (len, sum) = rest.split_at(8);
    if tag != TAG {
        return Err(format!(
            "not a SecureCaev FMU state: format tag {:?} instead of {:?}",
            String::from_utf8_lossy(tag),
            String::from_utf8_lossy(TAG)
        ));
    }
    let version = u32::from_le_bytes([ver[0], ver[1], ver[2], ver[3]]);
    if version != VERSION {
        return Err(format!(
            "FMU state format version {version} is not supported (this FMU reads version {VERSION})"
        ));
    }
    let mut len8 = [0u8; 8];
    len8.copy_from_slice(len);
    let declared = u64::from_le_bytes(len8);
    if declared != payload.len() as u64 {
        return Err(format!(
            "the length field says {declared} payload bytes but {} follow the header",
            payload.len()
        ));
    }
    let expected = serialized_len() - HEADER_LEN;
    if payload.len() != expected {
        return Err(format!(
            "a version-{VERSION} state has {expected} payload bytes, this one {}",
            payload.len()
        ));
    }
    let mut sum8 = [0u8; 8];
    sum8.copy_from_slice(sum);
    let stored = u64::from_le_bytes(sum8);
    let actual = fnv1a64(&[tag, ver, len, payload]);
    if stored != actual {
        return Err(format!(
            "checksum mismatch (stored {stored:016x}, computed {actual:016x}): the state is corrupted"
        ));
    }
    let mut r = Reader { b: payload, pos: 0 };
    let guid = r.take(16)?;
    if guid != crate::xml::guid_bytes() {
        return Err(format!(
            "the state was saved by an FMU with another interface (GUID {}), not {}",
            crate::xml::format_guid(guid),
            crate::xml::guid()
        ));
    }
    let code = r.u8()?;
    let phase = Phase::from_code(code)
        .filter(|p| !matches!(p, Phase::Fatal | Phase::StepInProgress))
        .ok_or_else(|| format!("FMI state code {code} is not a state an FMU state can hold"))?;
    let flags = r.u8()?;
    if flags > 7 {
        return Err(format!("flag byte {flags:#04x} has unknown bits"));
    }
    let t_start = r.finite("start time")?;
    let stop = r.finite("stop time")?;
    let stop_time = (flags & 1 != 0).then_some(stop);
    if stop_time.is_some_and(|s| s < t_start) {
        return Err(format!("stop time {stop} s is before the start time {t_start} s"));
    }
    let clock = Clock { base: r.finite("clock base")?, h: r.finite("clock step")?, n: r.u64()? };
    if clock.h < 0.0 || (clock.n > 0 && clock.h == 0.0) {
        return Err(format!("clock step {} s is not > 0", clock.h));
    }
    let now = clock.now();
    if !now.is_finite() || now < t_start - time_tolerance(t_start, 0.0) {
        return Err(format!("clock time {now} s is not finite or before the start {t_start} s"));
    }
    let last_successful_time = r.finite("last successful time")?;
    let params = r.params("host")?;
    let inputs = r.inputs()?;
    let model_params = r.params("model")?;
    let model_t_start = r.finite("model start time")?;
    // The full check is building the model (it adds e.g. the RK4 stability limit).
    caev_core::Model::with_start(model_params, model_t_start, None)
        .map_err(|e| format!("the model's parameters are inconsistent: {e}"))?;
    let model_state = r.state()?;
    if r.pos != payload.len() {
        return Err("trailing bytes after the model state".into());
    }
    let t = model_state.t;
    if t < model_t_start {
        return Err(format!("model time {t} s is before its start {model_t_start} s"));
    }
    if phase == Phase::StepComplete && (t - now).abs() > time_tolerance(now, clock.h) {
        return Err(format!("model time {t} s does not match the clock's {now} s"));
    }
    // The agent-sample counter sizes a loop in the model: it must agree with the time.
    let ts = model_params.defender.sample_time;
    let due = (t - model_t_start) / ts;
    let k = model_state.next_sample as f64;
    if !(k <= due + 2.0 && k + 2.0 >= due) {
        return Err(format!(
            "agent-sample counter {} does not match the time {t} s (about {due:.0} samples)",
            model_state.next_sample
        ));
    }
    Ok(Snapshot {
        phase,
        params,
        inputs,
        t_start,
        stop_time,
        clock,
        last_successful_time,
        model_stale: flags & 2 != 0,
        inputs_pending: flags & 4 != 0,
        model_params,
        model_t_start,
        model_state,
    })
}
