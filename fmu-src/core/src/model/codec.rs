//! The serialized form of the model's plain-data [`State`] (and its [`Inputs`]): what an FMU
//! state blob carries for the model, field by field, little endian.
//!
//! [`encode`] writes every field of the state (in declaration order, nested types inline);
//! [`decode`] reads them back and bounds what the model relies on (finite times, continuous
//! state, derivatives, algebraic values, inputs and held noise, booleans 0 or 1, a reachable
//! noise-generator state, BMS limit sides in {−1, 0, 1}, inputs in their ranges, a reachable
//! packet-loss generator, a finite held packet and link offset, a valid input-history ring);
//! [`check_consistent`] then checks the state against the model it is restored into (its start
//! time and agent sample time, every shell concentration in [0, c_max]). A blob is untrusted
//! input: decoding never
//! panics, whatever the bytes. The layout is fixed: every encoded state is [`ENCODED_LEN`]
//! bytes long, and a change of it is a new format version of whoever embeds it.

use super::state::{shells, OBS_N, OBS_P, PLANT_N, PLANT_P};
use super::{Aux, Inputs, State, FAST, STATE_LEN};
use crate::battery::VoltageEval;
use crate::link::{History, LinkState, HISTORY};
use crate::metrics::Metrics;
use crate::noise::{NoiseState, CHANNELS};
use crate::Params;

/// Why bytes were not accepted as a state.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("{0}")]
pub struct CodecError(pub String);

impl From<String> for CodecError {
    fn from(s: String) -> Self {
        CodecError(s)
    }
}

impl From<&str> for CodecError {
    fn from(s: &str) -> Self {
        CodecError(s.to_string())
    }
}

/// Length of every encoded [`State`] [bytes].
pub const ENCODED_LEN: usize = {
    // t, x, inputs, t_inputs, u_rl, r_v_prev, i_guess, i_rate, k1, 20 aux values.
    let f64s_state = 1 + STATE_LEN + INPUTS_LEN / 8 + 3 + 2 + FAST + 20;
    // Held noise; metrics: margins and unsafe time, collision time, max |e| … reward,
    // peak |I|, limit time, limit side.
    let f64s_rest = CHANNELS + 3 + 1 + 4 + 1 + 1 + 1;
    // next_sample, window_violations, the generator, agent steps, engagements, stops.
    let u64s = 1 + 1 + 4 + 1 + 1 + 1;
    // aux_valid, collision, collision-time flag.
    let bools = 3;
    8 * (f64s_state + f64s_rest + u64s) + bools + LINK_LEN
};

/// Length of the encoded link state [bytes]: the generator, next slot, lost packets (u64s),
/// the held packet and the offset, the history ring (three arrays, head, length), and the
/// lost and dropped flags.
const LINK_LEN: usize = 8 * (4 + 1 + 1 + 2 + 1 + 3 * HISTORY + 2) + 2;

/// Length of encoded [`Inputs`] [bytes].
pub const INPUTS_LEN: usize = 12 * 8;

/// Appends little-endian fields to a byte buffer.
pub struct Writer<'a>(pub &'a mut Vec<u8>);

impl Writer<'_> {
    pub fn f64(&mut self, v: f64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u64(&mut self, v: u64) {
        self.0.extend_from_slice(&v.to_le_bytes());
    }
    pub fn u8(&mut self, v: u8) {
        self.0.push(v);
    }
    pub fn bool(&mut self, v: bool) {
        self.0.push(v as u8);
    }
    pub fn f64s(&mut self, v: &[f64]) {
        v.iter().for_each(|x| self.f64(*x));
    }
    pub fn bytes(&mut self, v: &[u8]) {
        self.0.extend_from_slice(v);
    }
}

/// Reads little-endian fields from a byte slice, failing (never panicking) where it ends.
pub struct Reader<'a> {
    b: &'a [u8],
    pos: usize,
}

impl<'a> Reader<'a> {
    pub fn new(b: &'a [u8]) -> Reader<'a> {
        Reader { b, pos: 0 }
    }
    /// Bytes read so far.
    pub fn pos(&self) -> usize {
        self.pos
    }
    /// Whether every byte has been read.
    pub fn is_done(&self) -> bool {
        self.pos == self.b.len()
    }
    pub fn take(&mut self, n: usize) -> Result<&'a [u8], CodecError> {
        let end = self.pos.checked_add(n).filter(|e| *e <= self.b.len());
        match end {
            Some(e) => {
                let s = &self.b[self.pos..e];
                self.pos = e;
                Ok(s)
            }
            None => Err(format!("the payload ends at byte {} inside a field", self.b.len()).into()),
        }
    }
    fn arr8(&mut self) -> Result<[u8; 8], CodecError> {
        let mut a = [0u8; 8];
        a.copy_from_slice(self.take(8)?);
        Ok(a)
    }
    pub fn f64(&mut self) -> Result<f64, CodecError> {
        Ok(f64::from_le_bytes(self.arr8()?))
    }
    pub fn u64(&mut self) -> Result<u64, CodecError> {
        Ok(u64::from_le_bytes(self.arr8()?))
    }
    pub fn u8(&mut self) -> Result<u8, CodecError> {
        Ok(self.take(1)?[0])
    }
    /// A boolean written as 0 or 1; `what` names it in the error.
    pub fn bool(&mut self, what: &str) -> Result<bool, CodecError> {
        match self.u8()? {
            0 => Ok(false),
            1 => Ok(true),
            b => Err(format!("{what} is {b}, not a boolean 0 or 1").into()),
        }
    }
    /// A finite value; `what` names it in the error.
    pub fn finite(&mut self, what: &str) -> Result<f64, CodecError> {
        let v = self.f64()?;
        if v.is_finite() {
            Ok(v)
        } else {
            Err(format!("{what} = {v} is not finite").into())
        }
    }
    pub fn f64s(&mut self, out: &mut [f64]) -> Result<(), CodecError> {
        for v in out.iter_mut() {
            *v = self.f64()?;
        }
        Ok(())
    }
    /// Finite values; `what` names them in the error (with the index of the first bad one).
    pub fn finite_f64s(&mut self, out: &mut [f64], what: &str) -> Result<(), CodecError> {
        for (k, v) in out.iter_mut().enumerate() {
            *v = self.f64()?;
            if !v.is_finite() {
                return Err(format!("{what}[{k}] = {v} is not finite").into());
            }
        }
        Ok(())
    }
}

/// Append the inputs ([`INPUTS_LEN`] bytes), in the order of the input table.
pub fn encode_inputs(i: &Inputs, w: &mut Writer) {
    // Exhaustive destructuring: a new input fails to compile here.
    let Inputs {
        delta_a,
        delta_i,
        w_c,
        a_c,
        u_rl,
        delta_w,
        delta_v,
        delta_kp,
        delta_kd,
        delta_h,
        loss,
        delay,
    } = *i;
    w.f64s(&[delta_a, delta_i, w_c, a_c, u_rl, delta_w, delta_v, delta_kp, delta_kd, delta_h, loss, delay]);
}

/// Read inputs; each must be finite and inside its range ([`crate::inputs`]).
pub fn decode_inputs(r: &mut Reader) -> Result<Inputs, CodecError> {
    let mut i = Inputs::default();
    for d in crate::inputs::inputs() {
        let v = r.finite(&format!("input {}", d.name))?;
        if !d.range.contains(v) {
            return Err(format!("input {} = {v} is outside its allowed range {}", d.name, d.range).into());
        }
        (d.set)(&mut i, v);
    }
    Ok(i)
}

/// Append the link state ([`LINK_LEN`] bytes).
fn encode_link(l: &LinkState, w: &mut Writer) {
    let LinkState { rng, next_packet, lost, lost_packets, held, drift, history } = l;
    rng.iter().for_each(|r| w.u64(*r));
    w.u64(*next_packet);
    w.u64(*lost_packets);
    w.f64s(held);
    w.f64(*drift);
    let History { t, w: speed, a, head, len, dropped } = history;
    w.f64s(t);
    w.f64s(speed);
    w.f64s(a);
    w.u64(*head);
    w.u64(*len);
    w.bool(*lost);
    w.bool(*dropped);
}

/// Read a link state, bounding what the model relies on.
fn decode_link(r: &mut Reader) -> Result<LinkState, CodecError> {
    let mut l = LinkState::default();
    for g in l.rng.iter_mut() {
        *g = r.u64()?;
    }
    if l.rng == [0; 4] {
        return Err(
            "the packet-loss generator's state is all zero (not a state xoshiro256** can reach)".into()
        );
    }
    l.next_packet = r.u64()?;
    l.lost_packets = r.u64()?;
    l.held = [r.finite("held packet speed")?, r.finite("held packet acceleration")?];
    l.drift = r.finite("coordinated speed offset")?;
    let h = &mut l.history;
    r.f64s(&mut h.t)?;
    r.f64s(&mut h.w)?;
    r.f64s(&mut h.a)?;
    h.head = r.u64()?;
    h.len = r.u64()?;
    l.lost = r.bool("link lost flag")?;
    h.dropped = r.bool("link history dropped flag")?;
    h.valid()?;
    Ok(l)
}

/// Append the state ([`ENCODED_LEN`] bytes).
pub fn encode(s: &State, w: &mut Writer) {
    // Exhaustive destructuring: a new field in State fails to compile here.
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
        link,
    } = s;
    w.f64(*t);
    w.f64s(x);
    encode_inputs(inputs, w);
    w.f64s(&[*t_inputs, *u_rl, *r_v_prev]);
    w.u64(*next_sample);
    w.f64s(&[*i_guess, *i_rate]);
    w.f64s(k1);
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
    w.f64s(&[*w_c, *a_c, *e, *e_dot, *u_req, *u_cmd, *p_req, *current, *current_sensed]);
    let VoltageEval { v, dv_di, cs_n, cs_p, ocv } = cell;
    w.f64s(&[*v, *dv_di, *cs_n, *cs_p, *ocv, *power, *u, *v_hat, *injection, *a_real, *limit]);
    w.bool(*aux_valid);
    w.u64(*window_violations);
    let NoiseState { rng, held } = noise;
    rng.iter().for_each(|r| w.u64(*r));
    w.f64s(held);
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
    w.f64s(&[*min_margin, *min_margin_time, *unsafe_time]);
    w.bool(*collision);
    w.bool(collision_time.is_some());
    w.f64s(&[collision_time.unwrap_or(0.0), *max_abs_e, *time_e_within_1m, *duration, *reward]);
    w.u64(*agent_steps);
    w.f64(*peak_abs_current);
    w.f64(*limit_time);
    w.u64(*limit_engagements);
    w.f64(*limit_side);
    w.u64(*stops);
    encode_link(link, w);
}

/// Read a state written by [`encode`], bounding each field the model relies on.
pub fn decode(r: &mut Reader) -> Result<State, CodecError> {
    let mut s = State::zeroed(0.0);
    s.t = r.finite("model time")?;
    r.finite_f64s(&mut s.x, "continuous state")?;
    s.inputs = decode_inputs(r)?;
    s.t_inputs = r.finite("input time")?;
    s.u_rl = r.finite("held action u_RL")?;
    s.r_v_prev = r.finite("previous motion residual")?;
    s.next_sample = r.u64()?;
    s.i_guess = r.finite("current guess")?;
    s.i_rate = r.finite("current rate")?;
    r.finite_f64s(&mut s.k1, "state derivative k1")?;
    let a = &mut s.aux;
    let names = super::Aux::NAMES;
    for (slot, name) in [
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
    ]
    .into_iter()
    .zip(names)
    {
        *slot = r.finite(name)?;
    }
    s.aux_valid = r.bool("aux_valid")?;
    s.window_violations = r.u64()?;
    for g in s.noise.rng.iter_mut() {
        *g = r.u64()?;
    }
    if !s.noise.valid() {
        return Err("the noise generator's state is all zero (not a state xoshiro256** can reach)".into());
    }
    for (k, h) in s.noise.held.iter_mut().enumerate() {
        *h = r.finite(&format!("held noise of channel {k}"))?;
    }
    let m = &mut s.metrics;
    // +inf until the first point is recorded.
    m.min_margin = r.f64()?;
    if m.min_margin.is_nan() || m.min_margin == f64::NEG_INFINITY {
        return Err(format!("metric min_margin = {} is neither finite nor +inf", m.min_margin).into());
    }
    m.min_margin_time = r.finite("metric min_margin_time")?;
    m.unsafe_time = r.finite("metric unsafe_time")?;
    m.collision = r.bool("collision")?;
    let has_time = r.bool("collision_time flag")?;
    let time = r.finite("metric collision_time")?;
    m.collision_time = has_time.then_some(time);
    m.max_abs_e = r.finite("metric max_abs_e")?;
    m.time_e_within_1m = r.finite("metric time_e_within_1m")?;
    m.duration = r.finite("metric duration")?;
    m.reward = r.finite("metric reward")?;
    m.agent_steps = r.u64()?;
    m.peak_abs_current = r.finite("metric peak_abs_current")?;
    m.limit_time = r.finite("metric limit_time")?;
    m.limit_engagements = r.u64()?;
    m.limit_side = r.f64()?;
    if ![0.0, 1.0, -1.0].contains(&m.limit_side) || ![0.0, 1.0, -1.0].contains(&s.aux.limit) {
        return Err(format!("BMS limit side {} / {} is not -1, 0 or 1", m.limit_side, s.aux.limit).into());
    }
    m.stops = r.u64()?;
    s.link = decode_link(r)?;
    Ok(s)
}

/// Check a decoded state against the model it is to be restored into (built with `params`
/// from `t_start`): not before the start, the agent-sample counter, which sizes a loop in the
/// model, in agreement with the time, and every shell concentration (plant and observer) in
/// [0, c_max]. (Not the held action against [a_min, a_max]: those bounds are tunable, and the
/// action held since before a change is a valid state until the next sample.)
pub fn check_consistent(s: &State, params: &Params, t_start: f64) -> Result<(), CodecError> {
    let t = s.t;
    if t < t_start {
        return Err(format!("model time {t} s is before its start {t_start} s").into());
    }
    let m = params.battery.shells;
    let (cn, cp) = (params.battery.anode.c_max, params.battery.cathode.c_max);
    for (k, what, hi) in [
        (PLANT_N, "plant anode", cn),
        (PLANT_P, "plant cathode", cp),
        (OBS_N, "observer anode", cn),
        (OBS_P, "observer cathode", cp),
    ] {
        if let Some((i, c)) = shells(&s.x, m, k).iter().enumerate().find(|(_, c)| !(**c >= 0.0 && **c <= hi))
        {
            return Err(
                format!("{what} shell {i} concentration {c} mol/m3 is outside [0, {hi}] mol/m3").into()
            );
        }
    }
    let ts = params.defender.sample_time;
    let due = (t - t_start) / ts;
    let k = s.next_sample as f64;
    if !(k <= due + 2.0 && k + 2.0 >= due) {
        return Err(format!(
            "agent-sample counter {} does not match the time {t} s (about {due:.0} samples)",
            s.next_sample
        )
        .into());
    }
    // The packet-slot counter lags while the link cannot lose packets, never leads.
    let slots = (t - t_start) / params.link.packet_period;
    if !(s.link.next_packet as f64 <= slots + 2.0) {
        return Err(format!(
            "packet-slot counter {} is ahead of the time {t} s (about {slots:.0} slots)",
            s.link.next_packet
        )
        .into());
    }
    if s.inputs.delay > params.link.max_delay {
        return Err(format!(
            "input attack.delay = {} exceeds link.max_delay = {}",
            s.inputs.delay, params.link.max_delay
        )
        .into());
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Model;

    fn encoded(s: &State) -> Vec<u8> {
        let mut b = Vec::new();
        encode(s, &mut Writer(&mut b));
        b
    }

    fn under_way() -> Model {
        let mut m = Model::new(Params::default()).unwrap();
        m.set_inputs(Inputs::attack(10.0, -2.0)).unwrap();
        m.advance_to(3.0).unwrap();
        m
    }

    #[test]
    fn a_state_round_trips_bit_for_bit_at_the_declared_length() {
        let m = under_way();
        let s = m.snapshot();
        let b = encoded(&s);
        assert_eq!(b.len(), ENCODED_LEN);
        let mut r = Reader::new(&b);
        let back = decode(&mut r).unwrap();
        assert!(r.is_done());
        assert_eq!(encoded(&back), b);
        assert_eq!(back, s);
        check_consistent(&back, m.params(), 0.0).unwrap();
        assert!(check_consistent(&back, m.params(), 5.0).is_err(), "before the start");
        let mut far = back;
        far.next_sample += 10;
        assert!(check_consistent(&far, m.params(), 0.0).is_err(), "sample counter off");
    }

    #[test]
    fn every_prefix_fails_and_bad_fields_are_named() {
        let b = encoded(&under_way().snapshot());
        for n in 0..b.len() {
            let e = decode(&mut Reader::new(&b[..n])).unwrap_err();
            assert!(e.0.contains("ends at byte"), "prefix of {n} bytes: {e}");
        }
        let e = decode(&mut Reader::new(&encoded(&State::zeroed(0.0)))).unwrap_err();
        assert!(e.0.contains("all zero"), "{e}");
        let mut s = under_way().snapshot();
        s.metrics.limit_side = 0.5;
        let e = decode(&mut Reader::new(&encoded(&s))).unwrap_err();
        assert!(e.0.contains("BMS limit side 0.5"), "{e}");
        s.metrics.limit_side = 0.0;
        s.t = f64::NAN;
        let e = decode(&mut Reader::new(&encoded(&s))).unwrap_err();
        assert!(e.0.contains("model time"), "{e}");
    }

    #[test]
    fn link_fields_are_bounded() {
        let mut s = under_way().snapshot();
        s.link.rng = [0; 4];
        assert!(decode(&mut Reader::new(&encoded(&s))).unwrap_err().0.contains("packet-loss generator"));
        let mut s = under_way().snapshot();
        s.link.held[1] = f64::INFINITY;
        assert!(decode(&mut Reader::new(&encoded(&s))).unwrap_err().0.contains("held packet acceleration"));
        let mut s = under_way().snapshot();
        s.link.history.len = HISTORY as u64 + 1;
        assert!(decode(&mut Reader::new(&encoded(&s))).unwrap_err().0.contains("link history counters"));
        let mut s = under_way().snapshot();
        s.inputs.loss = 1.5;
        assert!(decode(&mut Reader::new(&encoded(&s))).unwrap_err().0.contains("input attack.loss = 1.5"));
        let mut s = under_way().snapshot();
        s.link.next_packet = 1000;
        let m = under_way();
        assert!(check_consistent(&s, m.params(), 0.0).unwrap_err().0.contains("packet-slot counter"));
        let mut s = under_way().snapshot();
        s.inputs.delay = 3.0;
        assert!(check_consistent(&s, m.params(), 0.0).unwrap_err().0.contains("link.max_delay"));
    }
}
