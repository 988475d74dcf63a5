//! Golden reference traces (`tests/golden/<case>/`, FMI cross-check layout) and `caev verify`.
//!
//! Each case folder holds `SecureCaev_ref.csv`, `SecureCaev_ref.opt`, `SecureCaev_in.csv`, a
//! README saying what it shows, and `start_values.json` (the parameters that differ from the
//! FMU's defaults — the cross-check layout has no place for them). Every run goes through an
//! FMU file ([`super::master::simulate`]): the master sets the inputs, linearly interpolated from
//! `_in.csv`, at every communication point t_k = t₀ + k·StepSize before `fmi2DoStep`, and
//! records the outputs every `OutputIntervalLength` — exactly what FMPy's
//! `simulate_fmu(output_interval=StepSize)` does.

use super::crosscheck::{compare, FileError, Opt, SignalCheck, Table};
use super::master::simulate;
use crate::error::{At, IoError};
use crate::importer::{Fmu, ImportError};
use crate::modes;
use crate::run::case1_attack;
use caev_core::attack::Profile;
use caev_core::bms::PowerLoop;
use caev_core::enumeration::Enumeration;
use caev_core::leader::LeaderProfile;
use caev_core::{param, DefenderMode};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Why the golden cases could not be read, run or written.
#[derive(Debug, thiserror::Error)]
pub enum VerifyError {
    #[error(transparent)]
    Io(#[from] IoError),
    #[error(transparent)]
    Format(#[from] FileError),
    #[error(transparent)]
    Import(#[from] ImportError),
    #[error("{}: expected an object of name → number", path.display())]
    StartValues { path: PathBuf, source: serde_json::Error },
    #[error("{}: no golden cases (folders with {MODEL}_ref.csv)", .0.display())]
    NoCases(PathBuf),
}

type Result<T, E = VerifyError> = std::result::Result<T, E>;

/// The model's name in the cross-check file names.
pub const MODEL: &str = "SecureCaev";
/// Signals kept in the reference traces.
pub const SIGNALS: [&str; 15] = [
    "d",
    "w",
    "a",
    "e",
    "u_req",
    "u_rl",
    "u",
    "p_req",
    "current",
    "voltage",
    "cs_anode",
    "soc",
    "r_v",
    "r_b",
    "min_margin",
];
const STEP: f64 = 0.01;
const OUTPUT: f64 = 0.2;
const STOP: f64 = 600.0;
/// The FMU is deterministic: the strict rule can be tight.
const RTOL: f64 = 1e-9;
const ATOL: f64 = 1e-9;

/// One golden case.
pub struct Case {
    pub name: &'static str,
    pub readme: &'static str,
    pub start: Vec<(&'static str, f64)>,
    pub inputs: Table,
}

/// The FMU code of a mode, as a start value (the cases name only coded modes).
fn code<T: Enumeration>(v: T) -> f64 {
    f64::from(modes::code(v).expect("a golden case sets a coded mode"))
}

/// The inputs of `ramp_delta_a`: Δa rises 0 → 15 m/s² between t = 60 s and 210 s, held after.
pub fn ramp_delta_a_inputs() -> Table {
    Table::attack_inputs(&[[0.0, 0.0, 0.0], [60.0, 0.0, 0.0], [210.0, 15.0, 0.0], [STOP, 15.0, 0.0]])
}

/// The inputs of `sine_delta_i`: ΔI = 20 A·sin(2π·0.05 Hz·(t − 60 s)) from t = 60 s (the core's
/// sine profile), sampled every 0.1 s.
pub fn sine_delta_i_inputs() -> Table {
    let sine =
        Profile::Sine { amplitude: 20.0, frequency: 0.05, phase: 0.0, bias: 0.0, onset: 60.0, end: None };
    Table::sampled_attack(|t| (0.0, sine.value(t)), 0.1, 6000)
}

/// The golden cases. (A table: one literal per case, each with its README text; longer than
/// 80 lines because there are nine cases, not because it does several things.)
pub fn cases() -> Vec<Case> {
    let (da, di) = case1_attack();
    let case1 = Table::attack_inputs(&[[0.0, da, di], [STOP, da, di]]);
    let none = Table::attack_inputs(&[[0.0, 0.0, 0.0], [STOP, 0.0, 0.0]]);
    vec![
        Case {
            name: "nominal_us06",
            readme: "Attack-free US06, ideal power loop, no defender. Shows SPEC §2's nominal e ≡ 0 (|e| ~ 1e-13 m) \
                     and residuals r_v, r_b ≡ 0.",
            start: vec![],
            inputs: none.clone(),
        },
        Case {
            name: "case1_none",
            readme: "Paper Case 1: steps Δa = +10 m/s², ΔI = −2 A from t = 0 on US06, no defender. The current jumps at \
                     onset (≈ 28 A), the anode surface concentration falls fast, and the ego enters d < d_r (and d ≤ 0) \
                     from standstill.",
            start: vec![(param!(defender.mode), code(DefenderMode::Off))],
            inputs: case1.clone(),
        },
        Case {
            name: "case1_baseline",
            readme: "Paper Case 1 with the model-based baseline defender (disturbance estimated from the motion residual's \
                     sampled dynamics, u_RL saturated at −10 m/s²). The net disturbance 10.8 m/s² exceeds the bound, so \
                     d − d_r ≈ −1.4 m remains at standstill (SPEC §8).",
            start: vec![(param!(defender.mode), code(DefenderMode::Baseline))],
            inputs: case1.clone(),
        },
        Case {
            name: "case1_ppo",
            readme: "Paper Case 1 with the learned PPO defender embedded in the FMU (fmu-src/core/policy/ppo_defender.json, \
                     incremental on the baseline's increment, observation [e, r_v, r_v_prev, u_prev]): like the baseline it needs one agent sample to see the step, then saturates \
                     u_RL near −10 m/s²; the net disturbance beyond the bound leaves d − d_r ≈ −1.4 m at standstill.",
            start: vec![(param!(defender.mode), code(DefenderMode::Ppo))],
            inputs: case1.clone(),
        },
        Case {
            name: "case1_oracle",
            readme: "Paper Case 1 with the oracle defender (knows Δa and ΔI): the bound on what any defender can do under \
                     the ±10 m/s² action limit.",
            start: vec![(param!(defender.mode), code(DefenderMode::Oracle))],
            inputs: case1,
        },
        Case {
            name: "literal_nominal",
            readme: "The paper's literal power loop (Eq. 10, K_b = 0.1 A/W) without any attack: u ≈ 0.29·u_cmd, so the \
                     attack-free follower falls behind and later closes in — min(d − d_r) ≈ −14 m near t = 560 s, the \
                     collision the paper does not show (SPEC §3).",
            start: vec![(param!(bms.mode), code(PowerLoop::Literal))],
            inputs: none,
        },
        Case {
            name: "udds_step",
            readme: "UDDS leader (first 600 s), a Δa = +3 m/s² step from t = 100 s and ΔI = −5 A from t = 200 s, with the \
                     baseline defender: within the action bound, so the defender cancels both and e returns to ≈ 0.",
            start: vec![(param!(leader.profile), code(LeaderProfile::Udds)), (param!(defender.mode), code(DefenderMode::Baseline))],
            inputs: Table::attack_inputs(&[
                [0.0, 0.0, 0.0],
                [99.99, 0.0, 0.0],
                [100.0, 3.0, 0.0],
                [199.99, 3.0, 0.0],
                [200.0, 3.0, -5.0],
                [STOP, 3.0, -5.0],
            ]),
        },
        Case {
            name: "ramp_delta_a",
            readme: "A ramp attack on Δa: 0 → 15 m/s² between t = 60 s and t = 210 s on US06 (at speed), held after, \
                     with the oracle: cancelled until the ramp passes the 10 m/s² bound at t = 160 s, after which the \
                     gap shrinks.",
            start: vec![(param!(defender.mode), code(DefenderMode::Oracle))],
            inputs: ramp_delta_a_inputs(),
        },
        Case {
            name: "sine_delta_i",
            readme: "A sinusoidal attack on the current sensor: ΔI = 20 A·sin(2π·0.05 Hz·(t − 60 s)) from t = 60 s on \
                     US06, no defender (given as samples every 0.1 s, linearly interpolated). The battery residual \
                     r_b and the spacing error oscillate at the attack's frequency.",
            start: vec![(param!(defender.mode), code(DefenderMode::Off))],
            inputs: sine_delta_i_inputs(),
        },
    ]
}

fn read_start(path: &Path) -> Result<Vec<(String, f64)>> {
    if !path.exists() {
        return Ok(vec![]);
    }
    let text = std::fs::read_to_string(path).at(path, "cannot read")?;
    let map: BTreeMap<String, f64> = serde_json::from_str(&text)
        .map_err(|source| VerifyError::StartValues { path: path.to_path_buf(), source })?;
    Ok(map.into_iter().collect())
}

/// One case folder as stored.
pub struct Golden {
    pub dir: PathBuf,
    pub start: Vec<(String, f64)>,
    pub inputs: Table,
    pub opt: Opt,
    pub reference: Table,
}

impl Golden {
    pub fn load(dir: &Path) -> Result<Golden> {
        let f = |suffix: &str| dir.join(format!("{MODEL}{suffix}"));
        Ok(Golden {
            dir: dir.to_path_buf(),
            start: read_start(&dir.join("start_values.json"))?,
            inputs: Table::read(&f("_in.csv"))?,
            opt: Opt::read(&f("_ref.opt"))?,
            reference: Table::read(&f("_ref.csv"))?,
        })
    }
}

/// The case folders under `root`, sorted.
pub fn case_dirs(root: &Path) -> Result<Vec<PathBuf>> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(root)
        .at(root, "cannot list the golden cases")?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join(format!("{MODEL}_ref.csv")).is_file())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Err(VerifyError::NoCases(root.to_path_buf()));
    }
    Ok(dirs)
}

/// `caev verify`: every case through the FMU, both comparison rules; false if any fails.
/// With `out`, each case's result is written to `<out>/<case>/SecureCaev_out.csv`.
pub fn verify(fmu_path: &Path, root: &Path, out: Option<&Path>) -> Result<bool> {
    let fmu = Fmu::open(fmu_path)?;
    println!("{}: running {}", fmu_path.display(), fmu.binary);
    let mut all_ok = true;
    println!(
        "golden cases under {} — kind: REGRESSION (recorded from this FMU by `caev verify --regenerate`; they show \
         the FMU still does what it did, not that it is right — see the references below)",
        root.display()
    );
    println!("{:<18} signal comparison (strict: atol + rtol·|ref| from _ref.opt; band: FMPy's rule)", "case");
    for dir in case_dirs(root)? {
        let g = Golden::load(&dir)?;
        let case = dir.file_name().map(|n| n.to_string_lossy().to_string()).unwrap_or_default();
        let signals: Vec<&str> = g.reference.names[1..].iter().map(String::as_str).collect();
        let result = match simulate(&fmu, &g.start, &g.inputs, &g.opt, &signals) {
            Ok(r) => r,
            Err(e) => {
                println!("{case:<18} FAIL: {e}");
                all_ok = false;
                continue;
            }
        };
        if let Some(o) = out {
            let p = o.join(&case).join(format!("{MODEL}_out.csv"));
            result.write(&p).at(&p, "write failed")?;
        }
        match compare(&result, &g.reference, g.opt.rel_tol, g.opt.abs_tol) {
            Ok(checks) => {
                for c in &checks {
                    println!("{case:<18} {c}");
                    all_ok &= c.ok();
                }
            }
            Err(msg) => {
                println!("{case:<18} FAIL: {msg}");
                all_ok = false;
            }
        }
    }
    println!("{}", if all_ok { "verify: all regression cases pass" } else { "verify: FAILED" });
    Ok(all_ok)
}

/// The README sentence pointing a golden case to its independent reference, where there is one.
fn reference_note(case: &str) -> String {
    let dir = Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../tests/reference/closed_loop")).join(case);
    if dir.join(format!("{MODEL}_ref.csv")).is_file() {
        format!(
            " The same case has a **reference** trace from an independent solver (Python/scipy, written from the spec): \
             `tests/reference/closed_loop/{case}/`, checked by `caev verify --loop`."
        )
    } else {
        String::new()
    }
}

/// `caev verify --regenerate`: rewrite every case from `cases()` through the FMU and report what
/// moved (max abs change per signal against the previous reference).
pub fn regenerate(fmu_path: &Path, root: &Path) -> Result<()> {
    let fmu = Fmu::open(fmu_path)?;
    for case in cases() {
        let dir = root.join(case.name);
        std::fs::create_dir_all(&dir).at(&dir, "cannot create")?;
        let opt = Opt {
            start_time: 0.0,
            stop_time: STOP,
            step_size: STEP,
            rel_tol: RTOL,
            abs_tol: ATOL,
            output_interval: OUTPUT,
        };
        let start: Vec<(String, f64)> = case.start.iter().map(|(n, v)| (n.to_string(), *v)).collect();
        let result = simulate(&fmu, &start, &case.inputs, &opt, &SIGNALS)?;
        let ref_path = dir.join(format!("{MODEL}_ref.csv"));
        let moved: Vec<SignalCheck> = match Table::read(&ref_path) {
            Ok(old) => compare(&result, &old, RTOL, ATOL).unwrap_or_default(),
            Err(_) => vec![],
        };
        result.write(&ref_path).at(&ref_path, "write failed")?;
        let opt_path = dir.join(format!("{MODEL}_ref.opt"));
        opt.write(&opt_path).at(&opt_path, "write failed")?;
        let in_path = dir.join(format!("{MODEL}_in.csv"));
        case.inputs.write(&in_path).at(&in_path, "write failed")?;
        let sv: BTreeMap<&str, f64> = case.start.iter().cloned().collect();
        let sv_path = dir.join("start_values.json");
        let json = serde_json::to_string_pretty(&sv).expect("a map of names to numbers serialises");
        std::fs::write(&sv_path, json + "\n").at(&sv_path, "write failed")?;
        let readme = dir.join("README.md");
        std::fs::write(
            &readme,
            format!(
                "# {}\n\n**Kind: regression** — recorded from this FMU by `caev verify --regenerate`: it shows that the FMU \
                 still does what it did, not that what it does is right.{}\n\n{}\n\nParameters differing from the FMU's \
                 defaults: `start_values.json`. Inputs: `{MODEL}_in.csv` (linear interpolation, applied at every communication \
                 point). Settings and tolerances: `{MODEL}_ref.opt` (communication step {STEP} s, outputs every {OUTPUT} s). \
                 Regenerate only with `caev verify --regenerate`.\n",
                case.name,
                reference_note(case.name),
                case.readme
            ),
        )
        .at(&readme, "write failed")?;
        let worst = moved.iter().filter(|c| c.max_abs > 0.0).max_by(|a, b| a.max_abs.total_cmp(&b.max_abs));
        match worst {
            None if moved.is_empty() => println!("{:<18} written (new)", case.name),
            None => println!("{:<18} unchanged", case.name),
            Some(w) => println!(
                "{:<18} moved: {} signals changed, largest {} by {:.3e} (rel {:.3e})",
                case.name,
                moved.iter().filter(|c| c.max_abs > 0.0).count(),
                w.name,
                w.max_abs,
                w.max_rel
            ),
        }
    }
    Ok(())
}
