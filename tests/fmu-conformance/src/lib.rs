//! Loads a built `.fmu` (FMI 2.0 from `target/fmu`, FMI 3.0 from `target/fmi3`)
//! with every function of its version resolved, so tests can call the binary
//! the way the most careless importer would: raw pointers, any order, any values.
//! [`Fmu`] is what the version-independent tests (lifecycle, threads) need.

use std::ffi::{c_char, c_void, CStr};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicUsize, Ordering};

use cosim::fmi::v2::{Functions, Strict};
pub use fmi_sys::fmi2 as sys;
pub use fmi_sys::fmi3 as sys3;
use model_description::ModelDescription;

/// The FMU archives the tests run against.
pub fn fmu_path(model_identifier: &str) -> PathBuf {
    archive_path("fmu", model_identifier)
}

/// The FMI 3.0 archives.
pub fn fmi3_path(model_identifier: &str) -> PathBuf {
    archive_path("fmi3", model_identifier)
}

fn archive_path(folder: &str, model_identifier: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../target")
        .join(folder)
        .join(format!("{model_identifier}.fmu"))
}

/// An archive unpacked into a temporary folder, with its modelDescription.xml.
struct Unpacked {
    dir: tempfile::TempDir,
    xml: String,
}

fn unpack(path: &Path) -> Result<Unpacked, String> {
    let file = std::fs::File::open(path)
        .map_err(|e| format!("{}: {e} (run `cargo xtask fmu` first)", path.display()))?;
    let mut archive = zip::ZipArchive::new(file).map_err(|e| format!("{}: {e}", path.display()))?;
    let dir = tempfile::tempdir().map_err(|e| e.to_string())?;
    archive
        .extract(dir.path())
        .map_err(|e| format!("{}: {e}", path.display()))?;
    let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml"))
        .map_err(|e| e.to_string())?;
    Ok(Unpacked { dir, xml })
}

/// What the version-independent tests do with a loaded FMU: instances that
/// step with one Real input and read Real outputs.
pub trait Fmu: Sync {
    type Instance<'a>: Stepping + Send
    where
        Self: 'a;
    fn open_model(model_identifier: &str) -> Result<Self, String>
    where
        Self: Sized;
    fn vr(&self, name: &str) -> u32;
    /// Instantiated, with `starts` set (Real, or Integer/Enumeration by value),
    /// initialized at t = 0.
    fn instance(&self, starts: &[(&str, f64)]) -> Result<Self::Instance<'_>, String>;
}

/// One initialized instance, freed on drop.
pub trait Stepping {
    /// Sets one Real input and steps from `k h` to `(k + 1) h`; the status.
    fn step(&mut self, k: usize, h: f64, input: (u32, f64)) -> u32;
    /// One Real value (NaN if the FMU refuses).
    fn get(&mut self, vr: u32) -> f64;
    /// Takes an FMU state and leaves it for the instance's free to release.
    fn leave_state(&mut self) -> u32;
}

/// An unpacked FMU with its binary loaded.
pub struct LoadedFmu {
    pub description: ModelDescription,
    pub resources_uri: String,
    /// Every FMI 2.0 Co-Simulation function of the binary.
    pub f: Functions<Strict>,
    /// The Model Exchange functions, where the description offers them.
    pub me: Option<MeFunctions>,
    _dir: tempfile::TempDir,
}

/// The FMI 2.0 Model Exchange functions of a binary (beside `Functions`, which
/// the Co-Simulation importer loads).
pub struct MeFunctions {
    pub set_time: unsafe extern "C" fn(sys::fmi2Component, f64) -> sys::fmi2Status,
    pub set_continuous_states:
        unsafe extern "C" fn(sys::fmi2Component, *const f64, usize) -> sys::fmi2Status,
    pub get_continuous_states:
        unsafe extern "C" fn(sys::fmi2Component, *mut f64, usize) -> sys::fmi2Status,
    pub get_derivatives:
        unsafe extern "C" fn(sys::fmi2Component, *mut f64, usize) -> sys::fmi2Status,
    pub get_nominals: unsafe extern "C" fn(sys::fmi2Component, *mut f64, usize) -> sys::fmi2Status,
    pub get_event_indicators:
        unsafe extern "C" fn(sys::fmi2Component, *mut f64, usize) -> sys::fmi2Status,
    pub enter_event_mode: unsafe extern "C" fn(sys::fmi2Component) -> sys::fmi2Status,
    pub new_discrete_states:
        unsafe extern "C" fn(sys::fmi2Component, *mut sys::fmi2EventInfo) -> sys::fmi2Status,
    pub enter_continuous_time_mode: unsafe extern "C" fn(sys::fmi2Component) -> sys::fmi2Status,
    pub completed_integrator_step: unsafe extern "C" fn(
        sys::fmi2Component,
        sys::fmi2Boolean,
        *mut sys::fmi2Boolean,
        *mut sys::fmi2Boolean,
    ) -> sys::fmi2Status,
    _library: libloading::Library,
}

impl MeFunctions {
    fn load(binary: &Path) -> Result<Self, String> {
        // SAFETY: the binary is one of this project's FMUs, already loaded by
        // `Functions::load`; loading it again only counts a reference.
        let library = unsafe { libloading::Library::new(binary) }.map_err(|e| e.to_string())?;
        macro_rules! symbol {
            ($name:literal) => {
                // SAFETY: the symbol has the type of its FMI 2.0 typedef, which
                // the exporting crate checks at compile time.
                *unsafe { library.get($name) }.map_err(|e| e.to_string())?
            };
        }
        Ok(MeFunctions {
            set_time: symbol!(b"fmi2SetTime"),
            set_continuous_states: symbol!(b"fmi2SetContinuousStates"),
            get_continuous_states: symbol!(b"fmi2GetContinuousStates"),
            get_derivatives: symbol!(b"fmi2GetDerivatives"),
            get_nominals: symbol!(b"fmi2GetNominalsOfContinuousStates"),
            get_event_indicators: symbol!(b"fmi2GetEventIndicators"),
            enter_event_mode: symbol!(b"fmi2EnterEventMode"),
            new_discrete_states: symbol!(b"fmi2NewDiscreteStates"),
            enter_continuous_time_mode: symbol!(b"fmi2EnterContinuousTimeMode"),
            completed_integrator_step: symbol!(b"fmi2CompletedIntegratorStep"),
            _library: library,
        })
    }
}

impl LoadedFmu {
    pub fn open(path: &Path) -> Result<Self, String> {
        let Unpacked { dir, xml } = unpack(path)?;
        let description = ModelDescription::from_xml(&xml).map_err(|e| e.to_string())?;
        let id = description
            .co_simulation
            .as_ref()
            .map(|c| c.model_identifier.clone())
            .ok_or("not a Co-Simulation FMU")?;
        let binary = dir.path().join(format!("binaries/linux64/{id}.so"));
        let f = Functions::load(&binary).map_err(|e| e.to_string())?;
        let me = match description.model_exchange {
            Some(_) => Some(MeFunctions::load(&binary)?),
            None => None,
        };
        let resources_uri = format!("file://{}", dir.path().join("resources").display());
        Ok(LoadedFmu {
            description,
            resources_uri,
            f,
            me,
            _dir: dir,
        })
    }

    pub fn vr(&self, name: &str) -> u32 {
        value_reference(&self.description, name)
    }
}

/// The value reference of `name`, `u32::MAX` (unknown) for none.
fn value_reference(description: &ModelDescription, name: &str) -> u32 {
    description
        .variable(name)
        .map(|v| v.value_reference)
        .unwrap_or(u32::MAX)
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
    // SAFETY: the FMU passes NUL-terminated strings.
    unsafe { check_strings(&[name, category, format, message]) };
    // SAFETY: as above.
    assert_eq!(unsafe { CStr::from_ptr(format) }.to_bytes(), b"%s");
    MESSAGES.fetch_add(1, Ordering::Relaxed);
}

/// Fails unless every string a logger received is non-null UTF-8.
///
/// # Safety
/// Each pointer null or NUL-terminated.
unsafe fn check_strings(strings: &[*const c_char]) {
    for &p in strings {
        assert!(!p.is_null(), "null string passed to the logger");
        // SAFETY: checked non-null; NUL-terminated per the contract.
        assert!(
            unsafe { CStr::from_ptr(p) }.to_str().is_ok(),
            "logger string is not UTF-8"
        );
    }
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

impl Fmu for LoadedFmu {
    type Instance<'a> = Instance<'a>;
    fn open_model(model_identifier: &str) -> Result<Self, String> {
        LoadedFmu::open(&fmu_path(model_identifier))
    }
    fn vr(&self, name: &str) -> u32 {
        LoadedFmu::vr(self, name)
    }
    fn instance(&self, starts: &[(&str, f64)]) -> Result<Instance<'_>, String> {
        Instance::new(self, starts)
    }
}

impl Stepping for Instance<'_> {
    fn step(&mut self, k: usize, h: f64, input: (u32, f64)) -> u32 {
        Instance::step(self, k, h, input)
    }
    fn get(&mut self, vr: u32) -> f64 {
        Instance::get(self, vr)
    }
    fn leave_state(&mut self) -> u32 {
        let mut state = std::ptr::null_mut();
        // SAFETY: live instance, a writable slot.
        unsafe { (self.fmu.f.get_fmu_state)(self.c, &mut state) }
    }
}

/// An FMI 3.0 archive with its binary loaded. Its variables are those of the
/// FMI 2.0 twin in `target/fmu` (the fmpy tests check that they are the same);
/// `token` is its own `instantiationToken`.
pub struct LoadedFmu3 {
    pub description: ModelDescription,
    pub token: String,
    /// `resources/` as FMI 3.0 passes it: a path ending in a separator.
    pub resources_path: String,
    /// Every FMI 3.0 function of the binary.
    pub f: sys3::Fmi3Binding,
    _dir: tempfile::TempDir,
}

impl LoadedFmu3 {
    pub fn open(model_identifier: &str) -> Result<Self, String> {
        let twin = LoadedFmu::open(&fmu_path(model_identifier))?;
        let Unpacked { dir, xml } = unpack(&fmi3_path(model_identifier))?;
        let token = xml
            .split("instantiationToken=\"")
            .nth(1)
            .and_then(|rest| rest.split('"').next())
            .ok_or("no instantiationToken in the FMI 3.0 description")?
            .to_owned();
        let binary = dir
            .path()
            .join(format!("binaries/x86_64-linux/{model_identifier}.so"));
        // SAFETY: loading this project's FMU binary runs no initializers of note.
        let f = unsafe { sys3::Fmi3Binding::new(&binary) }
            .map_err(|e| format!("{}: {e}", binary.display()))?;
        let resources_path = format!("{}/", dir.path().join("resources").display());
        Ok(LoadedFmu3 {
            description: twin.description.clone(),
            token,
            resources_path,
            f,
            _dir: dir,
        })
    }

    pub fn vr(&self, name: &str) -> u32 {
        value_reference(&self.description, name)
    }

    /// `fmi3InstantiateCoSimulation` with the checking logger.
    ///
    /// # Safety
    /// The name and token are NUL-terminated or null.
    pub unsafe fn instantiate(
        &self,
        name: *const c_char,
        token: *const c_char,
    ) -> sys3::fmi3Instance {
        let resources = std::ffi::CString::new(self.resources_path.clone()).unwrap_or_default();
        // SAFETY: per the function's contract; FMI 3.0 copies what it keeps.
        unsafe {
            self.f.fmi3InstantiateCoSimulation(
                name,
                token,
                resources.as_ptr(),
                false,
                true,
                false,
                false,
                std::ptr::null(),
                0,
                std::ptr::null_mut(),
                Some(checking_logger3),
                None,
            )
        }
    }
}

/// The FMI 3.0 logger that checks what the FMU passes, as [`checking_logger`].
///
/// # Safety
/// The strings null or NUL-terminated, as the FMI 3.0 logger receives them.
pub unsafe extern "C" fn checking_logger3(
    _env: sys3::fmi3InstanceEnvironment,
    status: sys3::fmi3Status,
    category: sys3::fmi3String,
    message: sys3::fmi3String,
) {
    assert!(
        status <= sys3::fmi3Status_fmi3Fatal,
        "logger status {status}"
    );
    // SAFETY: as in `checking_logger`.
    unsafe { check_strings(&[category, message]) };
    MESSAGES.fetch_add(1, Ordering::Relaxed);
}

/// The functions an FMI 3.0 step calls, resolved once: called through
/// `Fmi3Binding`'s methods each would first check that it was found.
#[derive(Clone, Copy)]
struct StepFunctions {
    set_float64: unsafe extern "C" fn(
        sys3::fmi3Instance,
        *const sys3::fmi3ValueReference,
        usize,
        *const f64,
        usize,
    ) -> sys3::fmi3Status,
    get_float64: unsafe extern "C" fn(
        sys3::fmi3Instance,
        *const sys3::fmi3ValueReference,
        usize,
        *mut f64,
        usize,
    ) -> sys3::fmi3Status,
    do_step: unsafe extern "C" fn(
        sys3::fmi3Instance,
        f64,
        f64,
        bool,
        *mut bool,
        *mut bool,
        *mut bool,
        *mut f64,
    ) -> sys3::fmi3Status,
}

/// An initialized FMI 3.0 instance, freed on drop.
pub struct Instance3<'a> {
    pub fmu: &'a LoadedFmu3,
    pub c: sys3::fmi3Instance,
    step: StepFunctions,
}

// SAFETY: an FMI 3.0 instance may be used from any thread, one at a time.
unsafe impl Send for Instance3<'_> {}

impl<'a> Instance3<'a> {
    pub fn new(fmu: &'a LoadedFmu3, starts: &[(&str, f64)]) -> Result<Self, String> {
        let token = std::ffi::CString::new(fmu.token.clone()).map_err(|e| e.to_string())?;
        // SAFETY: valid strings.
        let c = unsafe { fmu.instantiate(c"i".as_ptr(), token.as_ptr()) };
        if c.is_null() {
            return Err("fmi3InstantiateCoSimulation returned null".to_owned());
        }
        let missing = |e: &dyn std::fmt::Display| format!("a step function is missing: {e}");
        let step = StepFunctions {
            set_float64: *fmu.f.fmi3SetFloat64.as_ref().map_err(|e| missing(e))?,
            get_float64: *fmu.f.fmi3GetFloat64.as_ref().map_err(|e| missing(e))?,
            do_step: *fmu.f.fmi3DoStep.as_ref().map_err(|e| missing(e))?,
        };
        let me = Instance3 { fmu, c, step };
        let check = |s: sys3::fmi3Status, what: &str| {
            if s == sys3::fmi3Status_fmi3OK {
                Ok(())
            } else {
                Err(format!("{what}: status {s}"))
            }
        };
        // SAFETY: live instance, one-element arrays.
        unsafe {
            for (name, v) in starts {
                let vr = fmu.vr(name);
                let var = fmu
                    .description
                    .variable(name)
                    .ok_or_else(|| format!("no variable {name}"))?;
                let status = match var.kind {
                    model_description::VariableKind::Real(_) => {
                        fmu.f.fmi3SetFloat64(c, &vr, 1, v, 1)
                    }
                    model_description::VariableKind::Enumeration(_) => {
                        fmu.f.fmi3SetInt64(c, &vr, 1, &(*v as i64), 1)
                    }
                    _ => fmu.f.fmi3SetInt32(c, &vr, 1, &(*v as i32), 1),
                };
                check(status, name)?;
            }
            check(
                fmu.f
                    .fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
                "fmi3EnterInitializationMode",
            )?;
            check(
                fmu.f.fmi3ExitInitializationMode(c),
                "fmi3ExitInitializationMode",
            )?;
        }
        Ok(me)
    }
}

impl Stepping for Instance3<'_> {
    fn step(&mut self, k: usize, h: f64, input: (u32, f64)) -> u32 {
        let (mut event, mut terminate, mut early, mut last) = (true, true, true, f64::NAN);
        // SAFETY: live instance, one-element arrays, writable out-arguments.
        unsafe {
            (self.step.set_float64)(self.c, &input.0, 1, &input.1, 1);
            (self.step.do_step)(
                self.c,
                k as f64 * h,
                h,
                true,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        }
    }
    fn get(&mut self, vr: u32) -> f64 {
        let mut v = f64::NAN;
        // SAFETY: live instance, one-element arrays.
        unsafe { (self.step.get_float64)(self.c, &vr, 1, &mut v, 1) };
        v
    }
    fn leave_state(&mut self) -> u32 {
        let mut state = std::ptr::null_mut();
        // SAFETY: live instance, a writable slot.
        unsafe { self.fmu.f.fmi3GetFMUState(self.c, &mut state) }
    }
}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        // SAFETY: freed once.
        unsafe { self.fmu.f.fmi3FreeInstance(self.c) };
    }
}

impl Fmu for LoadedFmu3 {
    type Instance<'a> = Instance3<'a>;
    fn open_model(model_identifier: &str) -> Result<Self, String> {
        LoadedFmu3::open(model_identifier)
    }
    fn vr(&self, name: &str) -> u32 {
        LoadedFmu3::vr(self, name)
    }
    fn instance(&self, starts: &[(&str, f64)]) -> Result<Instance3<'_>, String> {
        Instance3::new(self, starts)
    }
}
