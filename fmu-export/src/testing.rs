//! An in-process driver of the C ABI for a model's tests: it calls the same
//! generic entry points the exported `fmi2*` symbols forward to, with raw C
//! arguments, and collects the log messages the FMU sends.

use std::ffi::{c_char, c_void, CStr, CString};
use std::sync::{Arc, Mutex};

use crate::abi::{self, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Status};
use crate::model::{Kind, Model, Var};
use crate::sys;

/// Messages logged by one instance, as `(status, category, message)`.
pub type Log = Arc<Mutex<Vec<(fmi2Status, String, String)>>>;

/// The logger this driver installs. This project's FMUs always log through a
/// `"%s"` format with the message as the one variadic argument, so a
/// non-variadic function taking that argument receives it in the same register
/// on the platforms FMI 2.0 binaries are built for (x86-64 System V).
unsafe extern "C" fn collect(
    env: *mut c_void,
    _name: *const c_char,
    status: fmi2Status,
    category: *const c_char,
    _format: *const c_char,
    message: *const c_char,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `Log` the driver passed as componentEnvironment and
    // keeps alive; the strings are NUL-terminated by the FMU.
    let log = unsafe { &*(env as *const Mutex<Vec<(fmi2Status, String, String)>>) };
    let text = |p: *const c_char| {
        if p.is_null() {
            String::new()
        } else {
            // SAFETY: as above.
            unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
        }
    };
    if let Ok(mut l) = log.lock() {
        l.push((status, text(category), text(message)));
    }
}

/// The GUID of model `M` for the whole process, as the exported symbols hold
/// it (an instance borrows it for its lifetime): made once per model, so that
/// a driver instantiated a million times under a fuzzer does not leak.
fn model_guid<M: Model>() -> &'static str {
    static INTERNED: Mutex<Vec<&'static str>> = Mutex::new(Vec::new());
    let guid = crate::guid::<M>();
    let mut interned = INTERNED.lock().unwrap_or_else(|e| e.into_inner());
    if let Some(known) = interned.iter().find(|g| **g == guid) {
        return known;
    }
    let leaked: &'static str = Box::leak(guid.into_boxed_str());
    interned.push(leaked);
    leaked
}

/// Calls the C ABI of model `M` as an importer would. Methods taking an
/// `fmi2FMUstate` are safe: the instance checks the pointer against the states
/// it handed out before touching it, which is the behaviour under test.
pub struct Driver<M: Model> {
    pub c: fmi2Component,
    pub log: Log,
    _callbacks: Box<fmi2CallbackFunctions>,
    _model: std::marker::PhantomData<M>,
}

impl<M: Model> Driver<M> {
    /// `fmi2Instantiate` with the model's own GUID; `None` if it refused.
    pub fn instantiate(name: &str, logging_on: bool) -> Option<Self> {
        let guid = model_guid::<M>();
        Self::instantiate_with(name, guid, guid, logging_on)
    }

    /// `fmi2Instantiate` for Model Exchange; `None` if it refused.
    pub fn instantiate_model_exchange(name: &str, logging_on: bool) -> Option<Self> {
        let guid = model_guid::<M>();
        Self::instantiate_as(
            sys::fmi2Type_fmi2ModelExchange,
            name,
            guid,
            guid,
            logging_on,
        )
    }

    /// `fmi2Instantiate` where the binary's GUID and the one passed may differ.
    pub fn instantiate_with(
        name: &str,
        binary_guid: &'static str,
        passed_guid: &str,
        logging_on: bool,
    ) -> Option<Self> {
        Self::instantiate_as(
            sys::fmi2Type_fmi2CoSimulation,
            name,
            binary_guid,
            passed_guid,
            logging_on,
        )
    }

    fn instantiate_as(
        fmu_type: sys::fmi2Type,
        name: &str,
        binary_guid: &'static str,
        passed_guid: &str,
        logging_on: bool,
    ) -> Option<Self> {
        let log: Log = Arc::new(Mutex::new(Vec::new()));
        // SAFETY: a function with the same register usage as the variadic
        // logger for the calls this project's FMUs make (see `collect`).
        let logger: sys::fmi2CallbackLogger = unsafe {
            std::mem::transmute::<
                Option<
                    unsafe extern "C" fn(
                        *mut c_void,
                        *const c_char,
                        fmi2Status,
                        *const c_char,
                        *const c_char,
                        *const c_char,
                    ),
                >,
                sys::fmi2CallbackLogger,
            >(Some(collect))
        };
        let callbacks = Box::new(fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: Arc::as_ptr(&log) as *mut c_void,
        });
        let name = CString::new(name).ok()?;
        let guid = CString::new(passed_guid).ok()?;
        // SAFETY: valid strings and callbacks that outlive the instance.
        let c = unsafe {
            abi::instantiate::<M>(
                binary_guid,
                name.as_ptr(),
                fmu_type,
                guid.as_ptr(),
                std::ptr::null(),
                &*callbacks,
                0,
                i32::from(logging_on),
            )
        };
        if c.is_null() {
            return None;
        }
        Some(Driver {
            c,
            log,
            _callbacks: callbacks,
            _model: std::marker::PhantomData,
        })
    }

    /// Setup (start 0, no stop time), enter and exit initialization.
    pub fn initialize(&mut self) -> fmi2Status {
        self.initialize_with(|_| {})
    }

    /// Setup, enter initialization, `set` (start values), exit initialization.
    pub fn initialize_with(&mut self, set: impl FnOnce(&mut Self)) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe {
            let s = abi::setup_experiment::<M>(self.c, 0, 0.0, 0.0, 0, 0.0);
            if s != abi::STATUS_OK {
                return s;
            }
            let s = abi::enter_initialization_mode::<M>(self.c);
            if s != abi::STATUS_OK {
                return s;
            }
            set(self);
            abi::exit_initialization_mode::<M>("fmi2ExitInitializationMode", self.c)
        }
    }

    pub fn set_real(&mut self, vr: u32, value: f64) -> fmi2Status {
        // SAFETY: one element each.
        unsafe { abi::set_real::<M>(self.c, &vr, 1, &value) }
    }

    /// One `fmi2SetReal` call for several value references.
    pub fn set_reals(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        if vrs.len() != values.len() {
            return abi::STATUS_ERROR;
        }
        // SAFETY: both arrays hold `vrs.len()` elements.
        unsafe { abi::set_real::<M>(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    pub fn set_integer(&mut self, vr: u32, value: i32) -> fmi2Status {
        // SAFETY: one element each.
        unsafe { abi::set_integer::<M>(self.c, &vr, 1, &value) }
    }

    pub fn set_boolean(&mut self, vr: u32, value: bool) -> fmi2Status {
        let v = i32::from(value);
        // SAFETY: one element each.
        unsafe { abi::set_boolean::<M>(self.c, &vr, 1, &v) }
    }

    pub fn get_real(&mut self, vr: u32) -> Result<f64, fmi2Status> {
        let mut v = f64::NAN;
        // SAFETY: one element each.
        match unsafe { abi::get_real::<M>(self.c, &vr, 1, &mut v) } {
            abi::STATUS_OK => Ok(v),
            s => Err(s),
        }
    }

    /// One `fmi2GetReal` call for several value references.
    pub fn get_reals(&mut self, vrs: &[u32]) -> Result<Vec<f64>, fmi2Status> {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: both arrays hold `vrs.len()` elements.
        match unsafe { abi::get_real::<M>(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) } {
            abi::STATUS_OK => Ok(v),
            s => Err(s),
        }
    }

    pub fn get_integer(&mut self, vr: u32) -> Result<i32, fmi2Status> {
        let mut v = 0;
        // SAFETY: one element each.
        match unsafe { abi::get_integer::<M>(self.c, &vr, 1, &mut v) } {
            abi::STATUS_OK => Ok(v),
            s => Err(s),
        }
    }

    pub fn get_boolean(&mut self, vr: u32) -> Result<bool, fmi2Status> {
        let mut v = 0;
        // SAFETY: one element each.
        match unsafe { abi::get_boolean::<M>(self.c, &vr, 1, &mut v) } {
            abi::STATUS_OK => Ok(v != 0),
            s => Err(s),
        }
    }

    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe { abi::do_step::<M>(self.c, t, h, 1) }
    }

    pub fn get_state(&mut self) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: a writable slot.
        match unsafe { abi::get_fmu_state::<M>("fmi2GetFMUstate", self.c, &mut s) } {
            abi::STATUS_OK => Ok(s),
            e => Err(e),
        }
    }

    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&mut self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is live; the state is checked by the instance.
        unsafe { abi::set_fmu_state::<M>("fmi2SetFMUstate", self.c, s) }
    }

    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn free_state(&mut self, mut s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: a writable slot.
        unsafe { abi::free_fmu_state::<M>("fmi2FreeFMUstate", self.c, &mut s) }
    }

    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn serialize(&mut self, s: fmi2FMUstate) -> Result<Vec<u8>, fmi2Status> {
        let mut size = 0usize;
        // SAFETY: writable size and buffer of that size.
        unsafe {
            let st = abi::serialized_fmu_state_size::<M>(
                "fmi2SerializedFMUstateSize",
                self.c,
                s,
                &mut size,
            );
            if st != abi::STATUS_OK {
                return Err(st);
            }
            let mut buf = vec![0u8; size];
            match abi::serialize_fmu_state::<M>(
                "fmi2SerializeFMUstate",
                self.c,
                s,
                buf.as_mut_ptr() as *mut _,
                size,
            ) {
                abi::STATUS_OK => Ok(buf),
                e => Err(e),
            }
        }
    }

    pub fn deserialize(&mut self, bytes: &[u8]) -> Result<fmi2FMUstate, fmi2Status> {
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        // SAFETY: `bytes` is a valid buffer; `s` a writable slot.
        match unsafe {
            abi::deserialize_fmu_state::<M>(
                "fmi2DeSerializeFMUstate",
                self.c,
                bytes.as_ptr() as *const _,
                bytes.len(),
                &mut s,
            )
        } {
            abi::STATUS_OK => Ok(s),
            e => Err(e),
        }
    }

    pub fn set_time(&mut self, t: f64) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe { abi::set_time::<M>("fmi2SetTime", self.c, t) }
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> fmi2Status {
        // SAFETY: `x.len()` elements.
        unsafe {
            abi::set_continuous_states::<M>("fmi2SetContinuousStates", self.c, x.as_ptr(), x.len())
        }
    }

    pub fn continuous_states(&mut self, n: usize) -> Result<Vec<f64>, fmi2Status> {
        let mut x = vec![0.0; n];
        // SAFETY: `n` writable elements.
        match unsafe {
            abi::get_continuous_states::<M>("fmi2GetContinuousStates", self.c, x.as_mut_ptr(), n)
        } {
            abi::STATUS_OK => Ok(x),
            s => Err(s),
        }
    }

    pub fn derivatives(&mut self, n: usize) -> Result<Vec<f64>, fmi2Status> {
        let mut dx = vec![0.0; n];
        // SAFETY: `n` writable elements.
        match unsafe { abi::get_derivatives::<M>("fmi2GetDerivatives", self.c, dx.as_mut_ptr(), n) }
        {
            abi::STATUS_OK => Ok(dx),
            s => Err(s),
        }
    }

    pub fn enter_event_mode(&mut self) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe { abi::enter_event_mode::<M>("fmi2EnterEventMode", self.c) }
    }

    /// `fmi2NewDiscreteStates`: the next time event, if one is defined.
    pub fn new_discrete_states(&mut self) -> Result<Option<f64>, fmi2Status> {
        let mut info = sys::fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        // SAFETY: a writable struct.
        match unsafe { abi::new_discrete_states::<M>(self.c, &mut info) } {
            abi::STATUS_OK => Ok((info.nextEventTimeDefined != 0).then_some(info.nextEventTime)),
            s => Err(s),
        }
    }

    pub fn enter_continuous_time_mode(&mut self) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe { abi::enter_continuous_time_mode::<M>("fmi2EnterContinuousTimeMode", self.c) }
    }

    pub fn terminate(&mut self) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe { abi::terminate::<M>("fmi2Terminate", self.c) }
    }

    pub fn reset(&mut self) -> fmi2Status {
        // SAFETY: `self.c` is live.
        unsafe { abi::reset::<M>("fmi2Reset", self.c) }
    }

    /// Messages logged so far.
    pub fn messages(&self) -> Vec<String> {
        self.log
            .lock()
            .map(|l| l.iter().map(|(_, c, m)| format!("[{c}] {m}")).collect())
            .unwrap_or_default()
    }

    /// Whether some logged message contains `needle`.
    pub fn logged(&self, needle: &str) -> bool {
        self.messages().iter().any(|m| m.contains(needle))
    }
}

impl<M: Model> Drop for Driver<M> {
    fn drop(&mut self) {
        // SAFETY: `self.c` is live and freed exactly once.
        unsafe { abi::free_instance::<M>(self.c) }
    }
}

/// The next `f64` below `x`.
pub fn next_down(x: f64) -> f64 {
    if x == 0.0 {
        -f64::from_bits(1)
    } else if x > 0.0 {
        f64::from_bits(x.to_bits() - 1)
    } else {
        f64::from_bits(x.to_bits() + 1)
    }
}

/// The next `f64` above `x`.
pub fn next_up(x: f64) -> f64 {
    -next_down(-x)
}

/// Values at the edges of `var`'s declared range (the extreme finite values where
/// it declares none), and the values just outside a declared bound.
pub fn range_probes(var: &Var) -> (Vec<f64>, Vec<f64>) {
    match var.kind {
        Kind::Real { min, max, .. } => (
            vec![min.unwrap_or(-f64::MAX), max.unwrap_or(f64::MAX)],
            min.map(next_down)
                .into_iter()
                .chain(max.map(next_up))
                .collect(),
        ),
        Kind::Integer { min, max, .. } => (
            vec![
                f64::from(min.unwrap_or(i32::MIN)),
                f64::from(max.unwrap_or(i32::MAX)),
            ],
            min.map(|m| f64::from(m) - 1.0)
                .into_iter()
                .chain(max.map(|m| f64::from(m) + 1.0))
                .collect(),
        ),
        Kind::Enumeration { items, .. } => (
            vec![1.0, items.len() as f64],
            vec![0.0, items.len() as f64 + 1.0],
        ),
        Kind::Boolean { .. } => (vec![0.0, 1.0], vec![]),
    }
}
