//! Start values by dotted name (the FMU's parameter names, [`caev_core::parameters`]) onto
//! the model's parameters. The Python side has already resolved code names to numbers and
//! checked them against the FMU's description; this is the core's own check of what arrives.

use caev_core::parameters::by_name;
use caev_core::Params;

/// The parameters the environments set themselves.
pub const RESERVED: [&str; 1] = ["defender.mode"];

/// `Params::default()` with `values` applied and validated.
pub fn with_start_values(values: &[(String, f64)]) -> Result<Params, String> {
    let mut p = Params::default();
    for (name, x) in values {
        if RESERVED.contains(&name.as_str()) {
            return Err(format!("start_values: `{name}` is set by the environment"));
        }
        let par =
            by_name(name).ok_or_else(|| format!("start_values: `{name}` is not a parameter of the model"))?;
        (par.set)(&mut p, *x);
        par.check(&p).map_err(|e| format!("start_values: {e}"))?;
    }
    p.validate().map_err(|e| format!("start_values: {e}"))?;
    Ok(p)
}
