//! `fmi2DeSerializeFMUstate` and `fmi3DeserializeFMUState` never crash and accept nothing but
//! intact blobs.

mod common;

use common::fmi3::Fmu3;
use common::*;
use proptest::prelude::*;
use std::sync::OnceLock;

fn saved<H: Host>() -> Vec<u8> {
    let f = start::<H>("src", &[], &[("attack.delta_a", 10.0), ("attack.delta_i", -2.0)]);
    for n in 0..200 {
        assert_eq!(f.step(n as f64 * 0.01, 0.01), OK);
    }
    assert_eq!(f.last_successful_time(), T_SAVED);
    let s = f.get_state();
    let b = f.serialize(s);
    f.free_state(s);
    b
}

/// A valid blob from a run that is well under way, per version.
fn valid_blob<H: Host>() -> &'static [u8] {
    static FMI2: OnceLock<Vec<u8>> = OnceLock::new();
    static FMI3: OnceLock<Vec<u8>> = OnceLock::new();
    match H::NAME {
        "FMI 2.0" => FMI2.get_or_init(saved::<H>),
        _ => FMI3.get_or_init(saved::<H>),
    }
}

#[derive(Debug, Clone)]
enum Mutation {
    Flip { at: usize, bit: u8 },
    Set { at: usize, byte: u8 },
    Truncate { len: usize },
    Extend { bytes: Vec<u8> },
    Insert { at: usize, byte: u8 },
    Remove { at: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    prop_oneof![
        (any::<usize>(), 0u8..8).prop_map(|(at, bit)| Mutation::Flip { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Set { at, byte }),
        any::<usize>().prop_map(|len| Mutation::Truncate { len }),
        proptest::collection::vec(any::<u8>(), 1..64).prop_map(|bytes| Mutation::Extend { bytes }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Mutation::Insert { at, byte }),
        any::<usize>().prop_map(|at| Mutation::Remove { at }),
    ]
}

fn apply(b: &mut Vec<u8>, m: &Mutation) {
    let n = b.len();
    match m {
        Mutation::Flip { at, bit } => b[at % n] ^= 1 << bit,
        Mutation::Set { at, byte } => b[at % n] = *byte,
        Mutation::Truncate { len } => b.truncate(len % n),
        Mutation::Extend { bytes } => b.extend_from_slice(bytes),
        Mutation::Insert { at, byte } => b.insert(at % n, *byte),
        Mutation::Remove { at } => {
            b.remove(at % n);
        }
    }
}

/// After a restored state, a step may fail in an orderly way (a model failure is a discard, an
/// illegal call an error) but never with fmi2Fatal, which is also what a panic inside comes back
/// as.
fn assert_orderly<H: Host>(status: i32, f: &H) {
    assert!([OK, WARNING, DISCARD, ERROR].contains(&status), "step status {status}: {:?}", f.messages());
}

/// The time the valid blob was saved at (200 steps of 0.01 s).
const T_SAVED: f64 = 2.0;

fn check<H: Host>(bytes: &[u8]) {
    let f = H::new("dst");
    let (st, s) = f.deserialize(bytes);
    if bytes == valid_blob::<H>() {
        // The intact blob is accepted, restores and steps on normally.
        assert_eq!(st, OK);
        assert_eq!(f.set_state(s), OK, "{:?}", f.messages());
        assert_eq!(f.step(T_SAVED, 0.01), OK, "{:?}", f.messages());
        f.free_state(s);
        return;
    }
    assert_eq!(st, ERROR, "a changed blob was accepted");
    assert!(s.is_null());
    let m = f.last_message();
    assert!(m.contains("rejected serialized FMU state"), "{m}");
}

#[test]
fn the_intact_blob_is_accepted_and_steps_on() {
    check::<Fmu>(valid_blob::<Fmu>());
    check::<Fmu3>(valid_blob::<Fmu3>());
}

fn mutated<H: Host>(ms: &[Mutation]) {
    let mut b = valid_blob::<H>().to_vec();
    for m in ms {
        if b.is_empty() {
            break;
        }
        apply(&mut b, m);
    }
    check::<H>(&b);
}

fn forged<H: Host>(at: usize, byte: u8) -> Result<(), TestCaseError> {
    let mut b = valid_blob::<H>().to_vec();
    let at = at.min(b.len() - 1);
    b[at] = byte;
    let sum = secure_caev::snapshot::fnv1a64(&[&b[..20], &b[28..]]);
    b[20..28].copy_from_slice(&sum.to_le_bytes());
    let f = H::new("forged");
    let (st, s) = f.deserialize(&b);
    if st == OK {
        // Accepted: it must then also be usable without crashing or hanging, and the
        // unchanged blob (the byte written was the one there) steps normally.
        prop_assert_eq!(f.set_state(s), OK, "{:?}", f.messages());
        let status = f.step(T_SAVED, 0.01);
        assert_orderly(status, &f);
        if b == valid_blob::<H>() {
            prop_assert_eq!(status, OK, "{:?}", f.messages());
        }
        f.free_state(s);
    } else {
        prop_assert_eq!(st, ERROR);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_blobs_are_rejected(ms in proptest::collection::vec(mutation(), 1..6)) {
        mutated::<Fmu>(&ms);
        mutated::<Fmu3>(&ms);
    }

    #[test]
    fn random_bytes_are_rejected(b in proptest::collection::vec(any::<u8>(), 0..12_000)) {
        check::<Fmu>(&b);
        check::<Fmu3>(&b);
    }

    /// A forged blob with a *valid* checksum but hostile fields is still bounded.
    #[test]
    fn forged_fields_with_a_valid_checksum_never_crash(at in 28usize..4000, byte in any::<u8>()) {
        forged::<Fmu>(at, byte)?;
        forged::<Fmu3>(at, byte)?;
    }
}

/// The blob of `H` with `value` written over the model's continuous state x[k] and the
/// checksum recomputed (payload: GUID, FMI major version, phase, flags, 4 times, clock count,
/// last time, host parameters, every input, model parameters, model start time, then the model
/// state: its time, then x).
fn with_state_value<H: Host>(k: usize, value: f64) -> Vec<u8> {
    let params = secure_caev::variables::TABLE.params().count();
    let inputs = caev_core::inputs::inputs().len();
    let x0 = 28 + 16 + 3 + 4 * 8 + 8 + 8 + 8 * params + 8 * inputs + 8 * params + 8 + 8;
    let mut b = valid_blob::<H>().to_vec();
    b[x0 + 8 * k..x0 + 8 * k + 8].copy_from_slice(&value.to_le_bytes());
    let sum = secure_caev::snapshot::fnv1a64(&[&b[..20], &b[28..]]);
    b[20..28].copy_from_slice(&sum.to_le_bytes());
    b
}

fn forged_state_values_are_refused<H: Host>() {
    // The forged blob (NaN in the continuous state, checksum recomputed) was accepted
    // and the next step returned OK with NaN `soc` and `r_v`.
    let f = H::new("nan");
    let (st, s) = f.deserialize(&with_state_value::<H>(0, 10.0));
    assert_eq!(st, OK, "{}: a finite gap is a valid state: {:?}", H::NAME, f.messages());
    f.free_state(s);
    for (k, v, what) in [
        (0, f64::NAN, "continuous state[0] = NaN"),
        (12, f64::INFINITY, "continuous state[12] = inf"),
        (11, 1e9, "plant anode shell 0 concentration 1000000000"),
    ] {
        let f = H::new("forged");
        let (st, s) = f.deserialize(&with_state_value::<H>(k, v));
        assert_eq!(st, ERROR, "{}: {what}", H::NAME);
        assert!(s.is_null());
        let m = f.last_message();
        assert!(m.contains("rejected serialized FMU state") && m.contains(what), "{}: {m}", H::NAME);
    }
}

#[test]
fn a_forged_state_with_a_valid_checksum_and_nan_or_impossible_values_is_refused() {
    forged_state_values_are_refused::<Fmu>();
    forged_state_values_are_refused::<Fmu3>();
}
