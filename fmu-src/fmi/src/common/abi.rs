//! What the two ABIs share at the C boundary: the call guard (instance check, allowed-state
//! mask, `catch_unwind`: a panic becomes a logged fatal status, never an abort across the
//! boundary), pointer and array checks, the typed get/set bodies and the FMU-state handles.
//! Each version's `exports` only unpacks its C signature and calls these.

use super::instance::{Failure, Instance, Res};
use super::logging::Category;
use super::phase::Phase;
use super::snapshot::{self, FmuState, Snapshot};
use super::status::{Status, Version};
use super::variables::Type;
use std::any::Any;
use std::ffi::{c_char, c_void, CStr};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Run `body` on the instance behind `c` with the state check, under `catch_unwind`. A handle
/// that is not a live instance, or an instance of the other version's ABI, is an error (and
/// leaves that instance as it is).
pub(crate) fn guarded(
    c: *mut c_void,
    version: Version,
    func: &'static str,
    allowed: u32,
    body: impl FnOnce(&mut Instance) -> Res,
) -> i32 {
    let r = catch_unwind(AssertUnwindSafe(|| {
        // SAFETY: the FMI contract: c is null or a live handle of this FMU.
        match unsafe { Instance::from_handle(c) } {
            Some(inst) if inst.version == version => inst.call(func, allowed, body),
            Some(inst) => {
                // Refused without touching the instance: it belongs to the other ABI.
                let msg = format!("{func}: the instance was created through the {} functions", inst.version);
                inst.logger.log(Status::Error, Category::Error, &msg);
                Status::Error
            }
            None => Status::Error,
        }
    }));
    match r {
        Ok(s) => s as i32,
        Err(payload) => {
            on_panic(c, func, payload);
            Status::Fatal as i32
        }
    }
}

/// `f()` under `catch_unwind` for the functions without an instance; `fallback` on a panic.
pub(crate) fn unguarded<T>(fallback: T, f: impl FnOnce() -> T) -> T {
    catch_unwind(AssertUnwindSafe(f)).unwrap_or(fallback)
}

fn panic_text(p: &(dyn Any + Send)) -> String {
    if let Some(s) = p.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = p.downcast_ref::<String>() {
        s.clone()
    } else {
        "(no message)".to_string()
    }
}

/// After a panic: mark the instance fatal and tell the host why.
fn on_panic(c: *mut c_void, func: &str, payload: Box<dyn Any + Send>) {
    let _ = catch_unwind(AssertUnwindSafe(move || {
        let msg = panic_text(&*payload);
        // SAFETY: as in `guarded`; the borrow taken there ended with the unwind.
        if let Some(inst) = unsafe { Instance::from_handle(c) } {
            inst.phase = Phase::Fatal;
            inst.logger.log(
                Status::Fatal,
                Category::Fatal,
                &format!("{func}: internal error, panic caught at the FMI boundary: {msg}"),
            );
        }
        drop(payload);
    }));
}

/// `&[T]` from a C array, checking the pointer when the length is not zero.
///
/// # Safety
/// A non-null `p` must point to `n` readable elements.
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize, what: &str) -> Res<&'a [T]> {
    if n == 0 {
        return Ok(&[]);
    }
    check_array(p, n, what)?;
    // SAFETY: non-null, aligned, and the host promised n elements.
    Ok(unsafe { std::slice::from_raw_parts(p, n) })
}

/// `&mut [T]` from a C array, checking the pointer when the length is not zero.
///
/// # Safety
/// A non-null `p` must point to `n` writable elements.
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize, what: &str) -> Res<&'a mut [T]> {
    if n == 0 {
        return Ok(&mut []);
    }
    check_array(p as *const T, n, what)?;
    // SAFETY: as in `slice`; the host gives us this buffer for writing.
    Ok(unsafe { std::slice::from_raw_parts_mut(p, n) })
}

fn check_array<T>(p: *const T, n: usize, what: &str) -> Res<()> {
    if p.is_null() {
        return Err(Failure::error(format!("argument `{what}` is NULL but its length is {n}")));
    }
    if !p.is_aligned() {
        return Err(Failure::error(format!("argument `{what}` is misaligned")));
    }
    if n > isize::MAX as usize / std::mem::size_of::<T>().max(1) {
        return Err(Failure::error(format!("argument `{what}` has an impossible length {n}")));
    }
    Ok(())
}

/// A non-null, aligned pointer, or an error naming the argument.
pub(crate) fn non_null<T>(p: *const T, what: &str) -> Res<()> {
    if p.is_null() {
        Err(Failure::error(format!("argument `{what}` is NULL")))
    } else if !p.is_aligned() {
        Err(Failure::error(format!("argument `{what}` is misaligned")))
    } else {
        Ok(())
    }
}

/// Write `v` through a checked out-pointer.
///
/// # Safety
/// A non-null `p` must be writable.
pub(crate) unsafe fn put<T>(p: *mut T, v: T, what: &str) -> Res<()> {
    non_null(p as *const T, what)?;
    // SAFETY: checked non-null and aligned.
    unsafe { *p = v };
    Ok(())
}

/// The text of a C string, or `None` for NULL.
///
/// # Safety
/// A non-null `p` must be NUL-terminated.
pub(crate) unsafe fn c_text(p: *const c_char) -> Option<String> {
    if p.is_null() {
        None
    } else {
        // SAFETY: a non-null FMI string is NUL-terminated per the standard.
        Some(unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned())
    }
}

/// The answer of a function this FMU does not support.
pub(crate) fn unsupported(what: &str, why: &str) -> Res {
    Err(Failure::error(format!("{what} is not supported: {why}")))
}

/// `SetDebugLogging`: switch every category (`n = 0`) or the named ones.
///
/// # Safety
/// `categories` must hold `n` C strings (each null or NUL-terminated).
pub(crate) unsafe fn set_debug_logging(
    inst: &mut Instance,
    on: bool,
    n: usize,
    categories: *const *const c_char,
) -> Res {
    if n == 0 {
        inst.logger.set_all(on);
        return Ok(Status::Ok);
    }
    // SAFETY: the host passes n strings.
    let names = unsafe { slice(categories, n, "categories") }?;
    for (k, &p) in names.iter().enumerate() {
        // SAFETY: each entry is null or a C string.
        let Some(name) = (unsafe { c_text(p) }) else {
            return Err(Failure::error(format!("categories[{k}] is NULL")));
        };
        if !inst.logger.set(&name, on) {
            let known: Vec<&str> = super::logging::CATEGORIES.iter().map(|c| c.0).collect();
            return Err(Failure::error(format!(
                "log category `{name}` is not declared (this FMU declares {})",
                known.join(", ")
            )));
        }
    }
    Ok(Status::Ok)
}

/// A typed getter: `n_values` values for the `n_vrs` scalar variables, converted by `to`.
///
/// # Safety
/// The arrays must have the lengths passed with them.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn get_values<T>(
    inst: &mut Instance,
    vr: *const u32,
    n_vrs: usize,
    values: *mut T,
    n_values: usize,
    accepts: &[Type],
    accessor: &str,
    to: fn(f64) -> T,
) -> Res {
    let (vr_arg, values_arg) = argument_names(inst.version);
    // SAFETY: the host passes arrays of the given lengths.
    let vrs = unsafe { slice(vr, n_vrs, vr_arg) }?;
    let out = unsafe { slice_mut(values, n_values, values_arg) }?;
    check_counts(n_vrs, n_values)?;
    inst.get(vrs, accepts, accessor, &mut |k, x| out[k] = to(x))
}

/// A typed setter: `n_values` values for the `n_vrs` scalar variables, converted by `from`.
///
/// # Safety
/// The arrays must have the lengths passed with them.
#[allow(clippy::too_many_arguments)]
pub(crate) unsafe fn set_values<T: Copy>(
    inst: &mut Instance,
    vr: *const u32,
    n_vrs: usize,
    values: *const T,
    n_values: usize,
    accepts: &[Type],
    accessor: &str,
    from: fn(T) -> f64,
) -> Res {
    let (vr_arg, values_arg) = argument_names(inst.version);
    // SAFETY: the host passes arrays of the given lengths.
    let vrs = unsafe { slice(vr, n_vrs, vr_arg) }?;
    let vals = unsafe { slice(values, n_values, values_arg) }?;
    check_counts(n_vrs, n_values)?;
    inst.set(vrs, accepts, accessor, &|k| from(vals[k]))
}

/// The getters' and setters' argument names in `version`'s header, for messages.
fn argument_names(version: Version) -> (&'static str, &'static str) {
    match version {
        Version::Fmi2 => ("vr", "value"),
        Version::Fmi3 => ("valueReferences", "values"),
    }
}

/// Every variable of this FMU is a scalar: one value per value reference (FMI 3.0 passes both
/// counts; FMI 2.0 one).
fn check_counts(n_vrs: usize, n_values: usize) -> Res<()> {
    if n_vrs != n_values {
        return Err(Failure::error(format!(
            "nValues = {n_values}, but the {n_vrs} value references are scalars and take {n_vrs} values"
        )));
    }
    Ok(())
}

/// The FMU state behind a handle, or an error naming the argument.
pub(crate) fn state_of<'a>(p: *mut c_void, what: &str) -> Res<&'a mut FmuState> {
    // SAFETY: the FMI contract: p is null or a state handle of this FMU.
    unsafe { FmuState::from_handle(p) }.ok_or_else(|| {
        Failure::error(format!("`{what}` is not an FMU state of this FMU (NULL, freed or foreign)"))
    })
}

/// Store `snap` in `*slot`: reuse the state already there, or allocate a new one.
///
/// # Safety
/// A non-null `slot` must be writable.
pub(crate) unsafe fn put_state(slot: *mut *mut c_void, snap: Snapshot) -> Res<()> {
    non_null(slot as *const *mut c_void, "FMUState")?;
    // SAFETY: checked non-null and aligned.
    let existing = unsafe { *slot };
    if existing.is_null() {
        // SAFETY: as above.
        unsafe { *slot = Box::into_raw(FmuState::boxed(snap)) as *mut c_void };
    } else {
        state_of(existing, "*FMUState")?.snapshot = snap;
    }
    Ok(())
}

/// `GetFMUState`.
///
/// # Safety
/// As [`put_state`].
pub(crate) unsafe fn get_state(inst: &mut Instance, slot: *mut *mut c_void, func: &str) -> Res {
    let snap = inst.snapshot();
    // SAFETY: checked inside.
    unsafe { put_state(slot, snap) }?;
    inst.event(func);
    Ok(Status::Ok)
}

/// `SetFMUState`.
pub(crate) fn set_state(inst: &mut Instance, state: *mut c_void, func: &str) -> Res {
    let snap = state_of(state, "FMUState")?.snapshot;
    inst.restore(&snap)?;
    inst.event(func);
    Ok(Status::Ok)
}

/// `FreeFMUState`: a NULL slot or a NULL state is a no-op.
///
/// A host that passes the state itself instead of the address of its handle (fmusim's
/// `FMISaveFMUStateToFile` and `FMIRestoreFMUStateFromFile` do, in both versions) gets the
/// state freed and a life-cycle event saying so (fmusim stops on anything but OK): the
/// handle's mark tells the two apart, since no pointer a host holds equals it.
///
/// # Safety
/// A non-null `slot` must be readable and writable.
pub(crate) unsafe fn free_state(inst: &Instance, slot: *mut *mut c_void) -> Res {
    if slot.is_null() {
        return Ok(Status::Ok);
    }
    non_null(slot as *const *mut c_void, "FMUState")?;
    // SAFETY: the same 8 bytes the dereference below reads.
    if let Some(s) = unsafe { FmuState::from_handle(slot as *mut c_void) } {
        s.magic = 0;
        // SAFETY: the state came from Box::into_raw in `put_state`; its mark is gone now.
        drop(unsafe { Box::from_raw(slot as *mut FmuState) });
        inst.event(
            "FreeFMUState: the argument is the FMU state itself, not the address of the variable that \
             holds it: the state is freed, but the caller's handle is not set to NULL",
        );
        return Ok(Status::Ok);
    }
    // SAFETY: checked non-null and aligned.
    let p = unsafe { *slot };
    if p.is_null() {
        return Ok(Status::Ok);
    }
    let s = state_of(p, "*FMUState")?;
    s.magic = 0;
    // SAFETY: p came from Box::into_raw in `put_state`; the mark is gone, so a second free of
    // the same handle is refused.
    drop(unsafe { Box::from_raw(p as *mut FmuState) });
    // SAFETY: checked above.
    unsafe { *slot = std::ptr::null_mut() };
    Ok(Status::Ok)
}

/// `SerializedFMUStateSize`.
///
/// # Safety
/// A non-null `size` must be writable.
pub(crate) unsafe fn state_size(state: *mut c_void, size: *mut usize) -> Res {
    state_of(state, "FMUState")?;
    // SAFETY: checked inside.
    unsafe { put(size, snapshot::serialized_len(), "size") }?;
    Ok(Status::Ok)
}

/// `SerializeFMUState`.
///
/// # Safety
/// A non-null `out` must have `size` writable bytes.
pub(crate) unsafe fn serialize_state(state: *mut c_void, out: *mut u8, size: usize, size_func: &str) -> Res {
    let blob = snapshot::serialize(&state_of(state, "FMUState")?.snapshot);
    if size < blob.len() {
        return Err(Failure::error(format!(
            "the buffer of {size} bytes is too small: the state needs {} ({size_func})",
            blob.len()
        )));
    }
    // SAFETY: the host gives `size` >= blob.len() writable bytes.
    let out = unsafe { slice_mut(out, blob.len(), "serializedState") }?;
    out.copy_from_slice(&blob);
    Ok(Status::Ok)
}

/// `DeserializeFMUState`: the blob is untrusted (see [`snapshot::deserialize`]).
///
/// # Safety
/// A non-null `bytes` must have `size` readable bytes; a non-null `slot` must be writable.
pub(crate) unsafe fn deserialize_state(
    inst: &mut Instance,
    bytes: *const u8,
    size: usize,
    slot: *mut *mut c_void,
    func: &str,
) -> Res {
    // SAFETY: the host passes `size` readable bytes.
    let bytes = unsafe { slice(bytes, size, "serializedState") }?;
    let snap = snapshot::deserialize(bytes, inst.version)
        .map_err(|m| Failure::error(format!("rejected serialized FMU state: {m}")))?;
    // SAFETY: checked inside.
    unsafe { put_state(slot, snap) }?;
    inst.event(func);
    Ok(Status::Ok)
}

/// `FreeInstance`: a NULL or foreign handle is ignored, an instance of the other ABI is left
/// alone (with a logged error).
///
/// # Safety
/// `c` must be null or a handle this FMU returned and the host has not freed.
pub(crate) unsafe fn free_instance(c: *mut c_void, version: Version, func: &str) {
    // SAFETY: the caller's contract.
    let Some(inst) = (unsafe { Instance::from_handle(c) }) else { return };
    if inst.version != version {
        let msg = format!("{func}: the instance was created through the {} functions", inst.version);
        inst.logger.log(Status::Error, Category::Error, &msg);
        return;
    }
    inst.event(func);
    inst.unmark();
    // SAFETY: c came from Box::into_raw at instantiation and is freed once (the mark is gone,
    // so a second free is refused).
    drop(unsafe { Box::from_raw(c as *mut Instance) });
}
