//! FMU costs through the C ABI (`cargo bench -p caev-fmu --bench fmu`):
//! one 0.01-s `fmi2DoStep` of Case 1 and the same through `fmi3DoStep`, each with a master's
//! set-inputs/get-outputs, the core's bare `advance_to` for comparison, and instantiate + free.

use caev_core::{Inputs, Model, Params};
use criterion::{criterion_group, criterion_main, Criterion};
use secure_caev::fmi2::exports::*;
use secure_caev::fmi2::*;
use secure_caev::fmi3::exports as fmi3;
use secure_caev::fmi3::values as fmi3v;
use secure_caev::variables::TABLE;
use std::ffi::CString;
use std::hint::black_box;
use std::time::{Duration, Instant};

const H: f64 = 0.01;
/// Steps between rewinds to t = 0 (one US06 cycle), so every sample is Case 1 on US06.
const CYCLE: u64 = 60_000;

struct Host {
    c: fmi2Component,
    start: fmi2FMUstate,
    _name: CString,
    _cb: Box<fmi2CallbackFunctions>,
}

fn vr(name: &str) -> u32 {
    TABLE.by_name(name).map(|v| v.vr).unwrap_or(u32::MAX)
}

impl Host {
    fn new() -> Host {
        let name = CString::new("bench").unwrap();
        let guid = CString::new(secure_caev::guid()).unwrap();
        let cb = Box::new(fmi2CallbackFunctions {
            logger: None,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::null_mut(),
        });
        unsafe {
            let c =
                fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &*cb, 0, 0);
            assert!(!c.is_null());
            fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(c);
            let ins = [vr("attack.delta_a"), vr("attack.delta_i")];
            fmi2SetReal(c, ins.as_ptr(), 2, [10.0, -2.0].as_ptr());
            assert_eq!(fmi2ExitInitializationMode(c), 0);
            let mut start: fmi2FMUstate = std::ptr::null_mut();
            fmi2GetFMUstate(c, &mut start);
            Host { c, start, _name: name, _cb: cb }
        }
    }
    fn rewind(&self) {
        unsafe { assert_eq!(fmi2SetFMUstate(self.c, self.start), 0) };
    }
}

impl Drop for Host {
    fn drop(&mut self) {
        unsafe {
            fmi2FreeFMUstate(self.c, &mut self.start);
            fmi2FreeInstance(self.c);
        }
    }
}

/// The same Case 1 host through the FMI 3.0 functions.
struct Host3 {
    c: *mut std::ffi::c_void,
    start: *mut std::ffi::c_void,
    _name: CString,
}

impl Host3 {
    fn new() -> Host3 {
        let name = CString::new("bench3").unwrap();
        let token = CString::new(secure_caev::guid()).unwrap();
        unsafe {
            let c = fmi3::fmi3InstantiateCoSimulation(
                name.as_ptr(),
                token.as_ptr(),
                std::ptr::null(),
                0,
                0,
                0,
                0,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                None,
                None,
            );
            assert!(!c.is_null());
            fmi3::fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0);
            let ins = [vr("attack.delta_a"), vr("attack.delta_i")];
            fmi3v::fmi3SetFloat64(c, ins.as_ptr(), 2, [10.0, -2.0].as_ptr(), 2);
            assert_eq!(fmi3::fmi3ExitInitializationMode(c), 0);
            let mut start = std::ptr::null_mut();
            fmi3::fmi3GetFMUState(c, &mut start);
            Host3 { c, start, _name: name }
        }
    }
    fn rewind(&self) {
        unsafe { assert_eq!(fmi3::fmi3SetFMUState(self.c, self.start), 0) };
    }
    fn step(&self, t: f64) -> i32 {
        let (mut e, mut term, mut early, mut last) = (0u8, 0u8, 0u8, 0.0);
        unsafe { fmi3::fmi3DoStep(self.c, t, H, 0, &mut e, &mut term, &mut early, &mut last) }
    }
}

impl Drop for Host3 {
    fn drop(&mut self) {
        unsafe {
            fmi3::fmi3FreeFMUState(self.c, &mut self.start);
            fmi3::fmi3FreeInstance(self.c);
        }
    }
}

/// Time `iters` steps of `step(n)`, rewinding (untimed) every `CYCLE` steps.
fn timed_steps(iters: u64, rewind: &dyn Fn(), step: &mut dyn FnMut(u64)) -> Duration {
    let mut total = Duration::ZERO;
    let mut left = iters;
    while left > 0 {
        rewind();
        let n = left.min(CYCLE);
        let t0 = Instant::now();
        for k in 0..n {
            step(k);
        }
        total += t0.elapsed();
        left -= n;
    }
    total
}

fn bench(c: &mut Criterion) {
    let host = Host::new();
    c.bench_function("fmi2DoStep 0.01 s (Case 1, C ABI)", |b| {
        b.iter_custom(|iters| {
            timed_steps(iters, &|| host.rewind(), &mut |k| unsafe {
                let s = fmi2DoStep(host.c, k as f64 * H, H, 0);
                debug_assert_eq!(s, 0);
                black_box(s);
            })
        })
    });

    let ins = [vr("attack.delta_a"), vr("attack.delta_i")];
    let vals = [10.0, -2.0];
    let outs: Vec<u32> = TABLE.outputs().map(|v| v.vr).collect();
    let mut buf = vec![0.0; outs.len()];
    c.bench_function("master step: fmi2SetReal(2) + fmi2DoStep + fmi2GetReal(all 31)", |b| {
        b.iter_custom(|iters| {
            timed_steps(iters, &|| host.rewind(), &mut |k| unsafe {
                fmi2SetReal(host.c, ins.as_ptr(), 2, vals.as_ptr());
                fmi2DoStep(host.c, k as f64 * H, H, 0);
                fmi2GetReal(host.c, outs.as_ptr(), outs.len(), buf.as_mut_ptr());
                black_box(&buf);
            })
        })
    });

    let host3 = Host3::new();
    c.bench_function("fmi3DoStep 0.01 s (Case 1, C ABI)", |b| {
        b.iter_custom(|iters| {
            timed_steps(iters, &|| host3.rewind(), &mut |k| {
                let s = host3.step(k as f64 * H);
                debug_assert_eq!(s, 0);
                black_box(s);
            })
        })
    });
    c.bench_function("master step: fmi3SetFloat64(2) + fmi3DoStep + fmi3GetFloat64(all 31)", |b| {
        b.iter_custom(|iters| {
            timed_steps(iters, &|| host3.rewind(), &mut |k| unsafe {
                fmi3v::fmi3SetFloat64(host3.c, ins.as_ptr(), 2, vals.as_ptr(), 2);
                host3.step(k as f64 * H);
                fmi3v::fmi3GetFloat64(host3.c, outs.as_ptr(), outs.len(), buf.as_mut_ptr(), buf.len());
                black_box(&buf);
            })
        })
    });

    let mut m0 = Model::new(Params::default()).unwrap();
    m0.set_inputs(Inputs::attack(10.0, -2.0)).unwrap();
    let start = m0.snapshot();
    let model = std::cell::RefCell::new(m0);
    c.bench_function("core Model::advance_to 0.01 s (Case 1, no FMI)", |b| {
        b.iter_custom(|iters| {
            timed_steps(iters, &|| model.borrow_mut().restore(&start), &mut |k| {
                let r = model.borrow_mut().advance_to((k + 1) as f64 * H);
                black_box(r.is_ok());
            })
        })
    });

    let name = CString::new("bench").unwrap();
    let guid = CString::new(secure_caev::guid()).unwrap();
    let cb = fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    };
    c.bench_function("fmi2Instantiate + fmi2FreeInstance", |b| {
        b.iter(|| unsafe {
            let i =
                fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            fmi2FreeInstance(black_box(i));
        })
    });
    c.bench_function("instantiate + setup + init + free", |b| {
        b.iter(|| unsafe {
            let i =
                fmi2Instantiate(name.as_ptr(), fmi2CoSimulation, guid.as_ptr(), std::ptr::null(), &cb, 0, 0);
            fmi2SetupExperiment(i, 0, 0.0, 0.0, 0, 0.0);
            fmi2EnterInitializationMode(i);
            fmi2ExitInitializationMode(i);
            fmi2FreeInstance(black_box(i));
        })
    });
}

criterion_group!(benches, bench);
criterion_main!(benches);
