//! Random call sequences through both ABIs against a reference automaton written from the
//! standards' state tables (not from the FMU's masks): every call returns the status the
//! automaton predicts (OK, or Error for a call out of sequence or with a bad argument), an error
//! leaves the instance in Terminated, nothing ever comes back Fatal, and reset starts afresh.

mod common;

use common::fmi3::Fmu3;
use common::*;
use proptest::prelude::*;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initialization,
    Step,
    Terminated,
}

#[derive(Debug, Clone)]
enum Call {
    Enter,
    Exit,
    /// A step from the expected time by 0.01 s.
    Step,
    /// A step from the wrong time, by a negative step, or by NaN.
    BadStep(u8),
    /// A fixed parameter (`cacc.kp`), a tunable one (`defender.mode`), an input.
    SetFixed,
    SetTunable(u8),
    SetInput(f64),
    /// A value out of its range (`battery.shells = 99`).
    SetOutOfRange,
    GetOutput,
    GetParameter,
    Terminate,
    Reset,
    /// Get, set and free an FMU state.
    StateRoundTrip,
    /// Get, serialize, deserialize, set and free.
    BlobRoundTrip,
}

fn call() -> impl Strategy<Value = Call> {
    prop_oneof![
        3 => Just(Call::Enter),
        3 => Just(Call::Exit),
        8 => Just(Call::Step),
        1 => (0u8..3).prop_map(Call::BadStep),
        1 => Just(Call::SetFixed),
        1 => (0u8..6).prop_map(Call::SetTunable),
        2 => (-5.0..5.0f64).prop_map(Call::SetInput),
        1 => Just(Call::SetOutOfRange),
        2 => Just(Call::GetOutput),
        2 => Just(Call::GetParameter),
        1 => Just(Call::Terminate),
        1 => Just(Call::Reset),
        1 => Just(Call::StateRoundTrip),
        1 => Just(Call::BlobRoundTrip),
    ]
}

/// The reference automaton: whether `call` is legal in `phase` with its arguments, and where it
/// leads. Getting a parameter in Instantiated is legal in FMI 3.0 only (start values); an
/// error leads to Terminated.
fn predict(phase: Phase, call: &Call, fmi3: bool) -> (bool, Phase) {
    use Phase::*;
    let ok = |to: Phase| (true, to);
    let error = (false, Terminated);
    match (call, phase) {
        (Call::Enter, Instantiated) => ok(Initialization),
        (Call::Exit, Initialization) => ok(Step),
        (Call::Step, Step) => ok(Step),
        (Call::SetFixed, Instantiated | Initialization) => ok(phase),
        (Call::SetTunable(_) | Call::SetInput(_), Instantiated | Initialization | Step) => ok(phase),
        (Call::GetOutput, Initialization | Step | Terminated) => ok(phase),
        (Call::GetParameter, Initialization | Step | Terminated) => ok(phase),
        (Call::GetParameter, Instantiated) if fmi3 => ok(phase),
        (Call::Terminate, Step) => ok(Terminated),
        (Call::Reset, _) => ok(Instantiated),
        (Call::StateRoundTrip | Call::BlobRoundTrip, _) => ok(phase),
        _ => error,
    }
}

/// Run `calls`, checking every status; `steps` counts the successful steps since the start.
fn run<H: Host>(calls: &[Call], fmi3: bool) -> Result<(), TestCaseError> {
    let f = H::new("seq");
    let (mut phase, mut steps) = (Phase::Instantiated, 0u32);
    const H: f64 = 0.01;
    for (k, c) in calls.iter().enumerate() {
        let t = steps as f64 * H;
        let status = match c {
            Call::Enter => f.enter_init(),
            Call::Exit => f.exit_init(),
            Call::Step => f.step(t, H),
            Call::BadStep(0) => f.step(t + 1.0, H),
            Call::BadStep(1) => f.step(t, -H),
            Call::BadStep(_) => f.step(t, f64::NAN),
            Call::SetFixed => f.set("cacc.kp", 0.5),
            Call::SetTunable(m) => f.set("defender.mode", f64::from(*m)),
            Call::SetInput(x) => f.set("attack.delta_a", *x),
            Call::SetOutOfRange => f.set("battery.shells", 99.0),
            Call::GetOutput => f.get_real("d").0,
            Call::GetParameter => f.get_real("cacc.h").0,
            Call::Terminate => f.terminate(),
            Call::Reset => f.reset(),
            Call::StateRoundTrip => {
                let s = f.get_state();
                let r = f.set_state(s);
                f.free_state(s);
                r
            }
            Call::BlobRoundTrip => {
                let s = f.get_state();
                let blob = f.serialize(s);
                f.free_state(s);
                let (st, s2) = f.deserialize(&blob);
                prop_assert_eq!(st, OK, "{:?}", f.messages());
                let r = f.set_state(s2);
                f.free_state(s2);
                r
            }
        };
        let bad_argument = matches!(c, Call::BadStep(_) | Call::SetOutOfRange);
        let (legal, next) = predict(phase, c, fmi3);
        let (want, next) = if legal && !bad_argument { (OK, next) } else { (ERROR, Phase::Terminated) };
        prop_assert_eq!(
            status,
            want,
            "{} call {} {:?} in {:?} (after {:?}): {:?}",
            H::NAME,
            k,
            c,
            phase,
            &calls[..k],
            f.last_message()
        );
        if matches!(c, Call::Step) && status == OK {
            steps += 1;
        }
        if matches!(c, Call::Reset) {
            steps = 0;
        }
        phase = next;
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn random_call_sequences_follow_the_state_machine(calls in proptest::collection::vec(call(), 1..40)) {
        run::<Fmu>(&calls, false)?;
        run::<Fmu3>(&calls, true)?;
    }
}
