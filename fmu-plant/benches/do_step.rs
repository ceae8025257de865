//! ns per `fmi2DoStep` of PiezoBeam through its C ABI, the way an importer calls
//! it: the release `.so` loaded with libloading, then per step `fmi2SetReal(u)`,
//! `fmi2DoStep(h = 1e-4)`, `fmi2GetReal(ym)`. Prints min / median / max over
//! repeats; `--json` prints one JSON object.

use std::ffi::c_void;
use std::hint::black_box;
use std::path::PathBuf;
use std::time::Instant;

use fmu_export::sys;

fn library() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../target"));
    target.join("release/libfmu_plant.so")
}

fn main() {
    let path = library();
    let lib = match unsafe { libloading::Library::new(&path) } {
        Ok(l) => l,
        Err(e) => {
            eprintln!(
                "cannot load {}: {e} (build it with `cargo build --release -p fmu-plant`)",
                path.display()
            );
            std::process::exit(1);
        }
    };
    macro_rules! sym {
        ($name:ident, $ty:ty) => {
            match unsafe { lib.get::<$ty>(concat!(stringify!($name), "\0").as_bytes()) } {
                Ok(f) => *f,
                Err(e) => {
                    eprintln!("missing {}: {e}", stringify!($name));
                    std::process::exit(1);
                }
            }
        };
    }
    type Inst = unsafe extern "C" fn(
        sys::fmi2String,
        sys::fmi2Type,
        sys::fmi2String,
        sys::fmi2String,
        *const sys::fmi2CallbackFunctions,
        sys::fmi2Boolean,
        sys::fmi2Boolean,
    ) -> sys::fmi2Component;
    type Setup = unsafe extern "C" fn(
        sys::fmi2Component,
        sys::fmi2Boolean,
        f64,
        f64,
        sys::fmi2Boolean,
        f64,
    ) -> sys::fmi2Status;
    type Mode = unsafe extern "C" fn(sys::fmi2Component) -> sys::fmi2Status;
    type SetReal =
        unsafe extern "C" fn(sys::fmi2Component, *const u32, usize, *const f64) -> sys::fmi2Status;
    type GetReal =
        unsafe extern "C" fn(sys::fmi2Component, *const u32, usize, *mut f64) -> sys::fmi2Status;
    type DoStep =
        unsafe extern "C" fn(sys::fmi2Component, f64, f64, sys::fmi2Boolean) -> sys::fmi2Status;
    type Free = unsafe extern "C" fn(sys::fmi2Component);
    let instantiate = sym!(fmi2Instantiate, Inst);
    let setup = sym!(fmi2SetupExperiment, Setup);
    let enter = sym!(fmi2EnterInitializationMode, Mode);
    let exit = sym!(fmi2ExitInitializationMode, Mode);
    let set_real = sym!(fmi2SetReal, SetReal);
    let get_real = sym!(fmi2GetReal, GetReal);
    let do_step = sym!(fmi2DoStep, DoStep);
    let free = sym!(fmi2FreeInstance, Free);

    let guid =
        std::ffi::CString::new(fmu_export::guid::<fmu_plant::PiezoBeam>()).unwrap_or_default();
    let callbacks = sys::fmi2CallbackFunctions {
        logger: None,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut::<c_void>(),
    };
    let c = unsafe {
        instantiate(
            c"bench".as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            std::ptr::null(),
            &callbacks,
            0,
            0,
        )
    };
    if c.is_null() {
        eprintln!("fmi2Instantiate failed");
        std::process::exit(1);
    }
    let h = 1e-4;
    unsafe {
        setup(c, 0, 0.0, 0.0, 0, 0.0);
        enter(c);
        exit(c);
    }
    let (u_vr, ym_vr) = (fmu_plant::Vr::U as u32, fmu_plant::Vr::Ym as u32);
    let steps_per_repeat = 1_000_000usize;
    let mut t = 0.0f64;
    let mut k = 0u64;
    let mut ns = Vec::new();
    let mut ym = 0.0;
    for _ in 0..15 {
        let start = Instant::now();
        for _ in 0..steps_per_repeat {
            let u = -0.5 * ym;
            unsafe {
                set_real(c, &u_vr, 1, &u);
                do_step(c, t, h, 1);
                get_real(c, &ym_vr, 1, &mut ym);
            }
            k += 1;
            t = k as f64 * h;
        }
        black_box(ym);
        ns.push(start.elapsed().as_nanos() as f64 / steps_per_repeat as f64);
    }
    unsafe { free(c) };
    ns.sort_by(f64::total_cmp);
    let (min, median, max) = (ns[0], ns[ns.len() / 2], ns[ns.len() - 1]);
    if std::env::args().any(|a| a == "--json") {
        println!("{{\"benchmark\":\"piezo_beam_do_step\",\"step_size\":{h},\"ns_per_step\":{{\"min\":{min:.2},\"median\":{median:.2},\"max\":{max:.2}}},\"target_median_ns\":30}}");
    } else {
        println!("PiezoBeam set u / fmi2DoStep(h = 1e-4) / get ym through the C ABI ({} repeats of {steps_per_repeat} steps):", ns.len());
        println!(
            "  ns per step: min {min:.1}  median {median:.1}  max {max:.1}   (target: median < 30)"
        );
    }
}
