//! Many instances per process: create/free cycles without memory growth, and
//! instances stepped from several threads giving the sequential results.

// Test helpers fail the test by panicking.
#![allow(clippy::panic, clippy::unwrap_used, clippy::expect_used)]

use std::ffi::CString;
use std::ptr::null_mut;

use fmu_conformance::{callbacks, fmu_path, rss_kib, sys, LoadedFmu};

struct Instance<'a> {
    fmu: &'a LoadedFmu,
    c: sys::fmi2Component,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
}

// SAFETY: an FMI 2.0 instance may be used from any thread, one at a time.
unsafe impl Send for Instance<'_> {}

impl<'a> Instance<'a> {
    fn new(fmu: &'a LoadedFmu, starts: &[(&str, f64)]) -> Self {
        let cb = Box::new(callbacks());
        let guid = CString::new(fmu.description.guid.clone()).unwrap();
        let res = CString::new(fmu.resources_uri.clone()).unwrap();
        // SAFETY: valid arguments; the instance is freed in Drop.
        let c = unsafe {
            (fmu.f.instantiate)(c"i".as_ptr(), sys::fmi2Type_fmi2CoSimulation, guid.as_ptr(), res.as_ptr(), &*cb, 0, 0)
        };
        assert!(!c.is_null());
        let me = Instance { fmu, c, _callbacks: cb };
        unsafe {
            assert_eq!((fmu.f.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), 0);
            assert_eq!((fmu.f.enter_initialization_mode)(c), 0);
            for (name, v) in starts {
                let vr = fmu.vr(name);
                let kind = &fmu.description.variable(name).unwrap().kind;
                let status = match kind {
                    model_description::VariableKind::Real(_) => (fmu.f.set_real)(c, &vr, 1, v),
                    _ => (fmu.f.set_integer)(c, &vr, 1, &(*v as i32)),
                };
                assert_eq!(status, 0, "{name}");
            }
            assert_eq!((fmu.f.exit_initialization_mode)(c), 0);
        }
        me
    }

    fn step(&mut self, k: usize, h: f64, input: (u32, f64)) -> sys::fmi2Status {
        // SAFETY: live instance, one-element arrays.
        unsafe {
            (self.fmu.f.set_real)(self.c, &input.0, 1, &input.1);
            (self.fmu.f.do_step)(self.c, k as f64 * h, h, 1)
        }
    }

    fn get(&mut self, vr: u32) -> f64 {
        let mut v = 0.0;
        // SAFETY: live instance, one-element arrays.
        unsafe { assert_eq!((self.fmu.f.get_real)(self.c, &vr, 1, &mut v), 0) };
        v
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { (self.fmu.f.free_instance)(self.c) };
        self.c = null_mut();
    }
}

fn cycles(model: &str, input: &str, output: &str) {
    let fmu = LoadedFmu::open(&fmu_path(model)).unwrap_or_else(|e| panic!("{e}"));
    let (vin, vout) = (fmu.vr(input), fmu.vr(output));
    let run = |n: usize| {
        for i in 0..n {
            let mut inst = Instance::new(&fmu, &[]);
            for k in 0..20 {
                assert_eq!(inst.step(k, 1e-4, (vin, (i + k) as f64 * 1e-3)), 0);
            }
            let mut state = null_mut();
            unsafe {
                assert_eq!((fmu.f.get_fmu_state)(inst.c, &mut state), 0);
            }
            // A state left for FreeInstance to release.
            let _ = inst.get(vout);
        }
    };
    run(100);
    let before = rss_kib();
    run(1000);
    let after = rss_kib();
    eprintln!("{model}: RSS {before} KiB after 100 cycles, {after} KiB after 1100 (growth {} KiB)", after as i64 - before as i64);
    // One leaked instance would be several KiB: 1000 of them would be megabytes.
    assert!(after <= before + 512, "{model}: RSS grew from {before} to {after} KiB over 1000 cycles");
}

#[test]
fn piezo_beam_create_free_cycles_do_not_grow_memory() {
    cycles("PiezoBeam", "u", "ym");
}

#[test]
fn scheduling_qft_create_free_cycles_do_not_grow_memory() {
    cycles("SchedulingQFT", "ym", "u");
}

/// Four plants with noise, stepped sequentially and then two per thread.
#[test]
fn threads_give_the_sequential_results() {
    let fmu = LoadedFmu::open(&fmu_path("PiezoBeam")).unwrap_or_else(|e| panic!("{e}"));
    let (u, ym) = (fmu.vr("u"), fmu.vr("ym"));
    let trajectory = |inst: &mut Instance| -> Vec<f64> {
        (0..5000)
            .map(|k| {
                let x = if k > 100 { -0.3 * k as f64 * 1e-4 } else { 1.0 };
                assert_eq!(inst.step(k, 1e-4, (u, x)), 0);
                inst.get(ym)
            })
            .collect()
    };
    let starts = |i: usize| vec![("k", 0.2 + 0.1 * i as f64), ("noise_sigma", 1e-3), ("noise_seed", i as f64)];
    let sequential: Vec<Vec<f64>> = (0..4)
        .map(|i| trajectory(&mut Instance::new(&fmu, &starts(i))))
        .collect();
    let mut instances: Vec<Instance> = (0..4).map(|i| Instance::new(&fmu, &starts(i))).collect();
    let (a, b) = instances.split_at_mut(2);
    let parallel: Vec<Vec<f64>> = std::thread::scope(|s| {
        let ha = s.spawn(|| a.iter_mut().map(trajectory).collect::<Vec<_>>());
        let hb = s.spawn(|| b.iter_mut().map(trajectory).collect::<Vec<_>>());
        let mut out = ha.join().unwrap();
        out.extend(hb.join().unwrap());
        out
    });
    assert_eq!(sequential, parallel);
}
