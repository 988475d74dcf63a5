//! FMU states: what `GetFMUState` copies, and its serialized form (the same envelope in both
//! FMI versions; a state records the version of the instance it came from and is restored
//! only into an instance of that version).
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
//! | … | payload: interface GUID, FMI major version (2 or 3), FMI phase, flags, times, clock, host parameters and inputs, model parameters, model start time, model state |
//!
//! This module owns the envelope; the inputs and the model state are written and bounded by
//! the core's codec ([`caev_core::model::codec`]). A blob is untrusted input: [`deserialize`]
//! checks the tag, version, exact length and checksum, then bounds every field (phase code,
//! flags, each parameter against its range, times, the model state) before anything is used.

use super::clock::{time_tolerance, Clock};
use super::phase::Phase;
use super::status::Version;
use super::variables::{Access, TABLE};
use caev_core::model::codec::{self, Reader, Writer};
use caev_core::{Inputs, Params, State};

pub const TAG: &[u8; 8] = b"SCAEVST\0";
pub const VERSION: u32 = 6;
pub const HEADER_LEN: usize = 8 + 4 + 8 + 8;

/// Marks a live FMU state behind an `fmi2FMUstate` / `fmi3FMUState` handle.
pub const STATE_MAGIC: u64 = 0x4341_4556_5354_4154; // "CAEVSTAT"

/// Everything that defines an instance's future behaviour.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Snapshot {
    /// The FMI version of the instance the state was taken from.
    pub version: Version,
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

/// The object behind an FMU-state handle.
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

fn write_params(w: &mut Writer, p: &Params) {
    for v in TABLE.params() {
        if let Access::Param { get, .. } = v.access {
            w.f64(get(p));
        }
    }
}

/// The serialized form of `s`.
pub fn serialize(s: &Snapshot) -> Vec<u8> {
    let mut payload = Vec::with_capacity(10_000);
    let w = &mut Writer(&mut payload);
    w.bytes(&crate::xml::guid_bytes());
    w.u8(s.version.major());
    w.u8(s.phase.code());
    w.u8(s.stop_time.is_some() as u8 | (s.model_stale as u8) << 1 | (s.inputs_pending as u8) << 2);
    w.f64s(&[s.t_start, s.stop_time.unwrap_or(0.0), s.clock.base, s.clock.h]);
    w.u64(s.clock.n);
    w.f64(s.last_successful_time);
    write_params(w, &s.params);
    codec::encode_inputs(&s.inputs, w);
    write_params(w, &s.model_params);
    w.f64(s.model_t_start);
    codec::encode(&s.model_state, w);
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

impl Snapshot {
    /// A snapshot of default parameters and inputs, started at t = 0, in `phase`, holding
    /// `model_state`.
    fn with_defaults(phase: Phase, model_state: State) -> Snapshot {
        Snapshot {
            version: Version::Fmi2,
            phase,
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
            model_state,
        }
    }
}

/// Length of every serialized state of this format version.
pub fn serialized_len() -> usize {
    static LEN: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *LEN.get_or_init(|| serialize(&Snapshot::with_defaults(Phase::Instantiated, State::zeroed(0.0))).len())
}

fn read_params(r: &mut Reader, which: &str) -> Result<Params, codec::CodecError> {
    let mut p = Params::default();
    for v in TABLE.params() {
        let x = r.f64()?;
        if !v.accepts(x) {
            return Err(format!(
                "{which} parameter `{}` = {x} is outside its allowed range {}",
                v.name,
                v.range_text()
            )
            .into());
        }
        if let Access::Param { set, .. } = v.access {
            set(&mut p, x);
        }
        debug_assert!(!v.ty.is_discrete() || x.fract() == 0.0);
    }
    Ok(p)
}

/// Parse and validate a serialized state for an instance of `version`. Never panics, whatever
/// the bytes.
pub fn deserialize(bytes: &[u8], version: Version) -> Result<Snapshot, String> {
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
    let format = u32::from_le_bytes([ver[0], ver[1], ver[2], ver[3]]);
    if format != VERSION {
        return Err(format!(
            "FMU state format version {format} is not supported (this FMU reads version {VERSION})"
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
    decode_payload(payload, version).map_err(|e| e.0)
}

fn decode_payload(payload: &[u8], version: Version) -> Result<Snapshot, codec::CodecError> {
    let mut r = Reader::new(payload);
    let guid = r.take(16)?;
    if guid != crate::xml::guid_bytes() {
        return Err(format!(
            "the state was saved by an FMU with another interface (GUID {}), not {}",
            crate::xml::format_guid(guid),
            crate::xml::guid()
        )
        .into());
    }
    let major = r.u8()?;
    let saved =
        Version::from_major(major).ok_or_else(|| format!("FMI major version {major} is not 2 or 3"))?;
    if saved != version {
        return Err(format!(
            "the state was saved by an {saved} instance; this instance uses {version} (states are \
             restored into the version they came from)"
        )
        .into());
    }
    let code = r.u8()?;
    let phase = Phase::from_code(code)
        .filter(|p| !matches!(p, Phase::Fatal | Phase::StepInProgress))
        .ok_or_else(|| format!("FMI state code {code} is not a state an FMU state can hold"))?;
    let flags = r.u8()?;
    if flags > 7 {
        return Err(format!("flag byte {flags:#04x} has unknown bits").into());
    }
    let t_start = r.finite("start time")?;
    let stop = r.finite("stop time")?;
    let stop_time = (flags & 1 != 0).then_some(stop);
    if stop_time.is_some_and(|s| s < t_start) {
        return Err(format!("stop time {stop} s is before the start time {t_start} s").into());
    }
    let clock = Clock { base: r.finite("clock base")?, h: r.finite("clock step")?, n: r.u64()? };
    if clock.h < 0.0 || (clock.n > 0 && clock.h == 0.0) {
        return Err(format!("clock step {} s is not > 0", clock.h).into());
    }
    let now = clock.now();
    if !now.is_finite() || now < t_start - time_tolerance(t_start, 0.0) {
        return Err(format!("clock time {now} s is not finite or before the start {t_start} s").into());
    }
    let last_successful_time = r.finite("last successful time")?;
    let params = read_params(&mut r, "host")?;
    let inputs = codec::decode_inputs(&mut r)?;
    let model_params = read_params(&mut r, "model")?;
    let model_t_start = r.finite("model start time")?;
    // The full check is building the model (it adds e.g. the RK4 stability limit).
    caev_core::Model::with_start(model_params, model_t_start, None)
        .map_err(|e| format!("the model's parameters are inconsistent: {e}"))?;
    let model_state = codec::decode(&mut r)?;
    if !r.is_done() {
        return Err("trailing bytes after the model state".into());
    }
    codec::check_consistent(&model_state, &model_params, model_t_start)?;
    let t = model_state.time();
    if phase == Phase::StepComplete && (t - now).abs() > time_tolerance(now, clock.h) {
        return Err(format!("model time {t} s does not match the clock's {now} s").into());
    }
    Ok(Snapshot {
        version,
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

#[cfg(test)]
mod tests {
    use super::*;

    fn blob(phase: Phase) -> Vec<u8> {
        let mut model = caev_core::Model::new(Params::default()).unwrap();
        model.initialize();
        serialize(&Snapshot::with_defaults(phase, model.snapshot()))
    }

    /// Set the byte after the 16-byte GUID plus `offset` (0: the FMI version, 1: the phase) and
    /// fix the checksum.
    fn with_byte(mut b: Vec<u8>, offset: usize, code: u8) -> Vec<u8> {
        b[HEADER_LEN + 16 + offset] = code;
        let sum = fnv1a64(&[&b[..20], &b[HEADER_LEN..]]);
        b[20..28].copy_from_slice(&sum.to_le_bytes());
        b
    }

    #[test]
    fn only_the_phases_a_state_can_hold_are_accepted() {
        let good = blob(Phase::StepComplete);
        assert_eq!(deserialize(&good, Version::Fmi2).unwrap().phase, Phase::StepComplete);
        for p in [Phase::Instantiated, Phase::InitializationMode, Phase::StepFailed, Phase::Terminated] {
            assert_eq!(deserialize(&with_byte(good.clone(), 1, p.code()), Version::Fmi2).unwrap().phase, p);
        }
        for code in [Phase::StepInProgress.code(), Phase::Fatal.code(), Phase::ALL.len() as u8, 255] {
            let e = deserialize(&with_byte(good.clone(), 1, code), Version::Fmi2).unwrap_err();
            assert!(e.contains(&format!("FMI state code {code}")), "{e}");
        }
    }

    /// A state restores only into an instance of the FMI version it was saved from.
    #[test]
    fn the_fmi_version_is_checked() {
        let fmi2 = blob(Phase::StepComplete);
        let e = deserialize(&fmi2, Version::Fmi3).unwrap_err();
        assert!(e.contains("saved by an FMI 2.0 instance; this instance uses FMI 3.0"), "{e}");
        let fmi3 = with_byte(fmi2, 0, 3);
        assert_eq!(deserialize(&fmi3, Version::Fmi3).unwrap().version, Version::Fmi3);
        for major in [0, 1, 4, 255] {
            let e = deserialize(&with_byte(fmi3.clone(), 0, major), Version::Fmi3).unwrap_err();
            assert!(e.contains(&format!("FMI major version {major}")), "{e}");
        }
    }
}
