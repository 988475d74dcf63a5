//! The generic FMI 2.0 CS master over one instance: start values, inputs linearly interpolated
//! from a table and set at every communication point t_k = t₀ + k·StepSize before
//! `fmi2DoStep`, outputs recorded every `OutputIntervalLength` — what FMPy's
//! `simulate_fmu(output_interval=StepSize)` does. The golden cases, the closed-loop references
//! and the report's traces run through it.

use super::crosscheck::{Opt, Table};
use crate::importer::{Fmu, ImportError, Slave};

/// Simulate through `fmu`: start values, inputs from `inputs`, settings from `opt`; returns
/// the outputs at every output interval (t₀ included) for `signals`.
pub fn simulate(
    fmu: &Fmu,
    start: &[(String, f64)],
    inputs: &Table,
    opt: &Opt,
    signals: &[&str],
) -> Result<Table, ImportError> {
    let mut slave = fmu.instantiate("verify", false)?;
    for (n, v) in start {
        slave.set(n, *v)?;
    }
    let in_refs = slave.real_refs(&inputs.names[1..].iter().map(String::as_str).collect::<Vec<_>>())?;
    let out_refs = slave.real_refs(signals)?;
    let mut u = vec![0.0; in_refs.len()];
    let t0 = opt.start_time;
    inputs.interpolate(t0, &mut u);
    slave.initialize(t0, Some(opt.stop_time), |s| s.set_reals(&in_refs, &u))?;
    let mut names = vec!["time".to_string()];
    names.extend(signals.iter().map(|s| s.to_string()));
    let mut out = Table::new(names);
    let mut row = vec![0.0; signals.len() + 1];
    let record =
        |slave: &mut Slave, t: f64, out: &mut Table, row: &mut Vec<f64>| -> Result<(), ImportError> {
            row[0] = t;
            slave.get_reals(&out_refs, &mut row[1..])?;
            out.push(row);
            Ok(())
        };
    record(&mut slave, t0, &mut out, &mut row)?;
    let h = opt.step_size;
    let n = ((opt.stop_time - t0) / h).round() as u64;
    let every = ((opt.output_interval / h).round() as u64).max(1);
    for k in 0..n {
        let t = t0 + k as f64 * h;
        inputs.interpolate(t, &mut u);
        slave.set_reals(&in_refs, &u)?;
        slave.do_step_at(t, h)?;
        if (k + 1) % every == 0 {
            record(&mut slave, t0 + (k + 1) as f64 * h, &mut out, &mut row)?;
        }
    }
    slave.terminate()?;
    Ok(out)
}
