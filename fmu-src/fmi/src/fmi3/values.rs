//! The 28 typed getters and setters of FMI 3.0. The variables are `Float64` (reals), `Int32`
//! (counts, seeds), `Boolean` (switches) and `Enumeration` (modes, read and written with
//! `fmi3GetInt64`/`fmi3SetInt64` as the standard prescribes); a value reference of another
//! type, or a call of a type this FMU has no variables of, is an error naming the variable.
//! Every variable is a scalar: `nValues` must equal `nValueReferences`.

#![allow(non_snake_case, clippy::missing_safety_doc)]

use super::exports::guarded;
use super::mask;
use super::types::*;
use crate::common::abi::{self, slice, slice_mut};
use crate::common::instance::{Failure, Res};
use crate::common::status::Status;
use crate::common::variables::Type;

const FLOAT64: &[Type] = &[Type::Real];
const INT32: &[Type] = &[Type::Integer];
const INT64: &[Type] = &[Type::Enumeration];
const BOOLEAN: &[Type] = &[Type::Boolean];

fn to_bool(x: f64) -> fmi3Boolean {
    if x != 0.0 {
        fmi3True
    } else {
        fmi3False
    }
}

fn from_bool(b: fmi3Boolean) -> f64 {
    f64::from(u8::from(b != fmi3False))
}

/// The answer for a type this FMU has no variables of: OK for no value references, else an
/// error naming the first.
fn none_of(ty: &str, vrs: &[fmi3ValueReference], n_values: usize) -> Res {
    if n_values != vrs.len() {
        return Err(Failure::error(format!(
            "nValues = {n_values}, but the {} value references are scalars and take {} values",
            vrs.len(),
            vrs.len()
        )));
    }
    match vrs.first() {
        None => Ok(Status::Ok),
        Some(vr) => Err(Failure::error(format!(
            "value reference {vr} is not a {ty} variable (this FMU has no {ty} variables)"
        ))),
    }
}

macro_rules! accessors {
    ($get:ident, $set:ident, $T:ty, $accepts:expr, $to:expr, $from:expr) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $T,
            nValues: usize,
        ) -> fmi3Status {
            guarded(instance, stringify!($get), mask::GET, |inst| unsafe {
                // SAFETY: the host passes arrays of the given lengths.
                abi::get_values(
                    inst,
                    valueReferences,
                    nValueReferences,
                    values,
                    nValues,
                    $accepts,
                    stringify!($get),
                    $to,
                )
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $T,
            nValues: usize,
        ) -> fmi3Status {
            guarded(instance, stringify!($set), mask::SET, |inst| unsafe {
                // SAFETY: as in the getter.
                abi::set_values(
                    inst,
                    valueReferences,
                    nValueReferences,
                    values,
                    nValues,
                    $accepts,
                    stringify!($set),
                    $from,
                )
            })
        }
    };
}

accessors!(fmi3GetFloat64, fmi3SetFloat64, fmi3Float64, FLOAT64, |x| x, |x| x);
accessors!(fmi3GetInt32, fmi3SetInt32, fmi3Int32, INT32, |x| x as i32, f64::from);
accessors!(fmi3GetInt64, fmi3SetInt64, fmi3Int64, INT64, |x| x as i64, |x| x as f64);
accessors!(fmi3GetBoolean, fmi3SetBoolean, fmi3Boolean, BOOLEAN, to_bool, from_bool);

/// Getter and setter of a type this FMU has no variables of.
macro_rules! no_accessors {
    ($get:ident, $set:ident, $T:ty, $name:literal) => {
        #[no_mangle]
        pub unsafe extern "C" fn $get(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *mut $T,
            nValues: usize,
        ) -> fmi3Status {
            guarded(instance, stringify!($get), mask::GET, |_| {
                // SAFETY: the host passes arrays of the given lengths.
                let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
                unsafe { slice_mut(values, nValues, "values") }?;
                none_of($name, vrs, nValues)
            })
        }

        #[no_mangle]
        pub unsafe extern "C" fn $set(
            instance: fmi3Instance,
            valueReferences: *const fmi3ValueReference,
            nValueReferences: usize,
            values: *const $T,
            nValues: usize,
        ) -> fmi3Status {
            guarded(instance, stringify!($set), mask::SET, |_| {
                // SAFETY: as in the getter.
                let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
                unsafe { slice(values, nValues, "values") }?;
                none_of($name, vrs, nValues)
            })
        }
    };
}

no_accessors!(fmi3GetFloat32, fmi3SetFloat32, fmi3Float32, "Float32");
no_accessors!(fmi3GetInt8, fmi3SetInt8, fmi3Int8, "Int8");
no_accessors!(fmi3GetUInt8, fmi3SetUInt8, fmi3UInt8, "UInt8");
no_accessors!(fmi3GetInt16, fmi3SetInt16, fmi3Int16, "Int16");
no_accessors!(fmi3GetUInt16, fmi3SetUInt16, fmi3UInt16, "UInt16");
no_accessors!(fmi3GetUInt32, fmi3SetUInt32, fmi3UInt32, "UInt32");
no_accessors!(fmi3GetUInt64, fmi3SetUInt64, fmi3UInt64, "UInt64");
no_accessors!(fmi3GetString, fmi3SetString, fmi3String, "String");

#[no_mangle]
pub unsafe extern "C" fn fmi3GetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    valueSizes: *mut usize,
    values: *mut fmi3Binary,
    nValues: usize,
) -> fmi3Status {
    guarded(instance, "fmi3GetBinary", mask::GET, |_| {
        // SAFETY: the host passes arrays of the given lengths.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        unsafe { slice_mut(valueSizes, nValues, "valueSizes") }?;
        unsafe { slice_mut(values, nValues, "values") }?;
        none_of("Binary", vrs, nValues)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetBinary(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    valueSizes: *const usize,
    values: *const fmi3Binary,
    nValues: usize,
) -> fmi3Status {
    guarded(instance, "fmi3SetBinary", mask::SET, |_| {
        // SAFETY: the host passes arrays of the given lengths.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        unsafe { slice(valueSizes, nValues, "valueSizes") }?;
        unsafe { slice(values, nValues, "values") }?;
        none_of("Binary", vrs, nValues)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3GetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *mut fmi3Clock,
) -> fmi3Status {
    guarded(instance, "fmi3GetClock", mask::GET, |_| {
        // SAFETY: the host passes arrays of the given length.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        unsafe { slice_mut(values, nValueReferences, "values") }?;
        none_of("Clock", vrs, nValueReferences)
    })
}

#[no_mangle]
pub unsafe extern "C" fn fmi3SetClock(
    instance: fmi3Instance,
    valueReferences: *const fmi3ValueReference,
    nValueReferences: usize,
    values: *const fmi3Clock,
) -> fmi3Status {
    guarded(instance, "fmi3SetClock", mask::SET, |_| {
        // SAFETY: the host passes arrays of the given length.
        let vrs = unsafe { slice(valueReferences, nValueReferences, "valueReferences") }?;
        unsafe { slice(values, nValueReferences, "values") }?;
        none_of("Clock", vrs, nValueReferences)
    })
}
