//! Loads a built `.fmu` (from `target/fmu`) with every FMI 2.0 Co-Simulation
//! function resolved, so tests can call the binary the way the most careless
//! importer would: raw pointers, any order, any values.

use std::ffi::{c_char, c_void, CStr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use cosim::fmi::v2::{Functions, Strict};
pub use fmi_sys::fmi2 as sys;
use model_description::ModelDescription;

/// The FMU archives the tests run against.
pub fn fmu_path(model_identifier: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target/fmu")
        .join(format!("{model_identifier}.fmu"))
}

/// An unpacked FMU with its binary loaded.
pub struct LoadedFmu {
    pub description: ModelDescription,
    pub resources_uri: String,
    /// Every FMI 2.0 Co-Simulation function of the binary.
    pub f: Functions<Strict>,
    _dir: tempfile::TempDir,
}

impl LoadedFmu {
    pub fn open(path: &Path) -> Result<Self, String> {
        let file = std::fs::File::open(path)
            .map_err(|e| format!("{}: {e} (run `cargo xtask fmu` first)", path.display()))?;
        let mut archive =
            zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", path.display()))?;
        let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
        archive
            .extract(dir.path())
            .map_err(|e| format!("{}: {e}", path.display()))?;
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
            .map_err(|e| e.to_string())?;
        let description = ModelDescription::from_xml(&xml).map_err(|e| e.to_string())?;
        let id = description
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .ok_or("not a Co-Simulation FMU")?;
        let binary = dir.path().join(format!("binaries/linux64/{id}.so"));
        let f = Functions::load(&binary).map_err(|e| e.to_string())?;
        let resources_uri = format!("file://{}", dir.path().join("resources").display());
        Ok(LoadedFmu {
            description,
            resources_uri,
            f,
            _dir: dir,
        })
    }

    pub fn vr(&self, name: &str) -> u32 {
        self.description
            .variable(name)
            .map(|v| v.value_reference)
            .unwrap_or(u32::MAX)
    }
}

/// Messages the logger received, over all instances (for sanity counts).
pub static MESSAGES: AtomicUsize = AtomicUsize::new(0);

/// A logger that checks what the FMU passes: a known status, non-null UTF-8
/// strings, the "%s" format this project's FMUs use. Called with the six
/// arguments those FMUs pass (see `fmu_export::testing` for why a non-variadic
/// function receives them correctly on x86-64).
unsafe extern "C" fn checking_logger(
    _env: *mut c_void,
    name: *const c_char,
    status: sys::fmi2Status,
    category: *const c_char,
    format: *const c_char,
    message: *const c_char,
) {
    assert!(
        status <= sys::fmi2Status_fmi2Fatal,
        "logger status {status}"
    );
    for p in [name, category, format, message] {
        assert!(!p.is_null(), "null string passed to the logger");
        // SAFETY: checked non-null; the FMU passes NUL-terminated strings.
        assert!(
            unsafe { CStr::from_ptr(p) }.to_str().is_ok(),
            "logger string is not UTF-8"
        );
    }
    // SAFETY: as above.
    assert_eq!(unsafe { CStr::from_ptr(format) }.to_bytes(), b"%s");
    MESSAGES.fetch_add(1, Ordering::Relaxed);
}

/// Callback functions with the checking logger.
pub fn callbacks() -> sys::fmi2CallbackFunctions {
    // SAFETY: see `checking_logger`.
    let logger: sys::fmi2CallbackLogger = unsafe {
        std::mem::transmute::<
            Option<
                unsafe extern "C" fn(
                    *mut c_void,
                    *const c_char,
                    sys::fmi2Status,
                    *const c_char,
                    *const c_char,
                    *const c_char,
                ),
            >,
            sys::fmi2CallbackLogger,
        >(Some(checking_logger))
    };
    sys::fmi2CallbackFunctions {
        logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

/// Resident set size of this process in KiB (Linux `/proc/self/status`).
pub fn rss_kib() -> u64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1).and_then(|v| v.parse().ok()))
        })
        .unwrap_or(0)
}

/// Bytes of heap in use in this process (glibc `mallinfo2`): exact, unlike RSS,
/// so a leak of one allocation per cycle shows.
pub fn heap_in_use() -> usize {
    // SAFETY: mallinfo2 only reads the allocator's statistics.
    unsafe { libc::mallinfo2() }.uordblks
}

/// An initialized instance of a loaded FMU, freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a LoadedFmu,
    pub c: sys::fmi2Component,
    _callbacks: Box<sys::fmi2CallbackFunctions>,
}

// SAFETY: an FMI 2.0 instance may be used from any thread, one at a time.
unsafe impl Send for Instance<'_> {}

impl<'a> Instance<'a> {
    /// Instantiates, sets `starts` (Real, or Integer/Enumeration by value) and
    /// initializes at t = 0.
    pub fn new(fmu: &'a LoadedFmu, starts: &[(&str, f64)]) -> Result<Self, String> {
        let callbacks = Box::new(callbacks());
        let guid =
            std::ffi::CString::new(fmu.description.guid.clone()).map_err(|e| e.to_string())?;
        let res = std::ffi::CString::new(fmu.resources_uri.clone()).map_err(|e| e.to_string())?;
        // SAFETY: valid arguments; the instance is freed in Drop.
        let c = unsafe {
            (fmu.f.instantiate)(
                c"i".as_ptr(),
                sys::fmi2Type_fmi2CoSimulation,
                guid.as_ptr(),
                res.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if c.is_null() {
            return Err("fmi2Instantiate returned null".to_owned());
        }
        let me = Instance {
            fmu,
            c,
            _callbacks: callbacks,
        };
        let check = |s: sys::fmi2Status, what: &str| {
            if s == sys::fmi2Status_fmi2OK {
                Ok(())
            } else {
                Err(format!("{what}: status {s}"))
            }
        };
        // SAFETY: live instance, one-element arrays.
        unsafe {
            check(
                (fmu.f.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0),
                "fmi2SetupExperiment",
            )?;
            check(
                (fmu.f.enter_initialization_mode)(c),
                "fmi2EnterInitializationMode",
            )?;
            for (name, v) in starts {
                let vr = fmu.vr(name);
                let var = fmu
                    .description
                    .variable(name)
                    .ok_or_else(|| format!("no variable {name}"))?;
                let status = match var.kind {
                    model_description::VariableKind::Real(_) => (fmu.f.set_real)(c, &vr, 1, v),
                    _ => (fmu.f.set_integer)(c, &vr, 1, &(*v as i32)),
                };
                check(status, name)?;
            }
            check(
                (fmu.f.exit_initialization_mode)(c),
                "fmi2ExitInitializationMode",
            )?;
        }
        Ok(me)
    }

    /// Sets one Real input and steps from `k h` to `(k + 1) h`.
    pub fn step(&mut self, k: usize, h: f64, input: (u32, f64)) -> sys::fmi2Status {
        // SAFETY: live instance, one-element arrays.
        unsafe {
            (self.fmu.f.set_real)(self.c, &input.0, 1, &input.1);
            (self.fmu.f.do_step)(self.c, k as f64 * h, h, 1)
        }
    }

    /// One Real value (NaN if the FMU refuses).
    pub fn get(&mut self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        // SAFETY: live instance, one-element arrays.
        unsafe { (self.fmu.f.get_real)(self.c, &vr, 1, &mut v) };
        v
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { (self.fmu.f.free_instance)(self.c) };
    }
}
