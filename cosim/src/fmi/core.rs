//! The instance core every FMI version shares: one struct over a small private
//! trait per version ([`Version`]: the function table, status names, the shapes
//! of the get and set functions), so that the checks, the status errors, the FMU
//! states, the call log and `Drop` are written once.
//!
//! FMI 2.0 and 3.0 number their statuses alike (OK 0, Warning 1, Discard 2,
//! Error 3, Fatal 4) and pass the instance and FMU states as `void*`, which is
//! what makes one core possible: the version decides only names and signatures.
//!
//! The data calls are thin: one function pointer call and one comparison of the
//! status with OK; everything else happens on the cold path. An instance that
//! logs its calls makes the same calls through [`Logged`], which the instance
//! chooses once per exchange, so that logging costs an instance that does not
//! log nothing. `DoStep`, whose out-arguments only the version knows, compares
//! its status with `quiet_ok` instead (OK, or a value no FMU returns when calls
//! are logged) and logs on its slow path.

use std::ffi::{c_char, c_void, CStr, CString};
use std::fmt::{Arguments, Debug, Display};
use std::sync::Arc;

use super::instance::DataCalls;
use super::log::{Environment, LogSink};
use super::{Fmu, InstanceOptions, State, StepOutcome};
use crate::error::{Error, FmuLog, Result};

/// An instance, or an FMU state, as the C functions take it (`fmi2Component`,
/// `fmi3Instance`, `fmi2FMUstate`, `fmi3FMUState`).
pub(crate) type Handle = *mut c_void;

/// A status as the C functions return it (`fmi2Status`, `fmi3Status`).
pub(crate) type Status = u32;

/// The OK status of every version.
pub(crate) const OK: Status = 0;
/// The Warning status of every version.
const WARNING: Status = 1;
/// The Error status of every version.
const ERROR: Status = 3;
/// The Fatal status of every version.
const FATAL: Status = 4;
/// What `quiet_ok` is when calls are logged: a status no call returns that
/// passes, so that every data call takes the logging path.
const NEVER: Status = u32::MAX;

/// A function that takes only the instance.
pub(crate) type InstanceFn = unsafe extern "C" fn(Handle) -> Status;

/// The functions of the instance's life cycle, the same signatures in every version.
pub(crate) struct Lifecycle {
    pub(crate) exit_initialization_mode: InstanceFn,
    pub(crate) terminate: InstanceFn,
    pub(crate) reset: InstanceFn,
    pub(crate) free_instance: unsafe extern "C" fn(Handle),
}

/// The FMU-state functions of a table (each optional), with the version's byte type.
pub(crate) struct StateFunctions<B> {
    pub(crate) get: Option<unsafe extern "C" fn(Handle, *mut Handle) -> Status>,
    pub(crate) set: Option<unsafe extern "C" fn(Handle, Handle) -> Status>,
    pub(crate) free: Option<unsafe extern "C" fn(Handle, *mut Handle) -> Status>,
    pub(crate) size: Option<unsafe extern "C" fn(Handle, Handle, *mut usize) -> Status>,
    pub(crate) serialize: Option<unsafe extern "C" fn(Handle, Handle, *mut B, usize) -> Status>,
    pub(crate) deserialize:
        Option<unsafe extern "C" fn(Handle, *const B, usize, *mut Handle) -> Status>,
}

/// The names a version gives its functions and the arguments the call log shows.
pub(crate) struct Names {
    pub(crate) exit_initialization_mode: &'static str,
    pub(crate) terminate: &'static str,
    pub(crate) reset: &'static str,
    pub(crate) free_instance: &'static str,
    pub(crate) set_debug_logging: &'static str,
    pub(crate) get_real: &'static str,
    pub(crate) set_real: &'static str,
    pub(crate) get_integer: &'static str,
    pub(crate) set_integer: &'static str,
    pub(crate) get_boolean: &'static str,
    pub(crate) set_boolean: &'static str,
    pub(crate) get_string: &'static str,
    pub(crate) set_string: &'static str,
    pub(crate) get_fmu_state: &'static str,
    pub(crate) set_fmu_state: &'static str,
    pub(crate) free_fmu_state: &'static str,
    pub(crate) serialized_fmu_state_size: &'static str,
    pub(crate) serialize_fmu_state: &'static str,
    pub(crate) deserialize_fmu_state: &'static str,
    /// The FMU-state argument (`FMUstate`, `FMUState`).
    pub(crate) fmu_state: &'static str,
    /// The arguments of a get or set: value references, their count, the values
    /// and, where the version has it, the values' count.
    pub(crate) value_references: &'static str,
    pub(crate) n_value_references: &'static str,
    pub(crate) values: &'static str,
    pub(crate) n_values: Option<&'static str>,
}

/// What one FMI version defines for the core.
pub(crate) trait Version: Sized + 'static {
    /// The binary's function table.
    type Functions: Send + Sync + 'static;
    /// The data functions, copied out of the table: one indirection less per call.
    type Data: Copy;
    /// What an instance of this version keeps beside the core's fields.
    type Extra;
    /// The byte of a serialized FMU state (`fmi2Byte`, `fmi3Byte`).
    type Byte;
    /// A get function of values of type `T`.
    type Get<T: 'static>: Copy;
    /// A set function of values of type `T`.
    type Set<T: 'static>: Copy;

    const NAMES: Names;

    /// The name of a status, for messages.
    fn status_name(status: Status) -> &'static str;
    /// A Boolean as the version's log spells it.
    fn boolean(b: bool) -> &'static str;
    fn data(api: &Self::Functions) -> Self::Data;
    fn lifecycle(api: &Self::Functions) -> Lifecycle;
    fn state_functions(api: &Self::Functions) -> StateFunctions<Self::Byte>;
    fn strings(api: &Self::Functions) -> (Self::Get<*const c_char>, Self::Set<*const c_char>);

    /// Calls a get function.
    ///
    /// # Safety
    /// `handle` is a live instance; `vrs` and `values` are as long.
    unsafe fn get<T: 'static>(
        f: Self::Get<T>,
        handle: Handle,
        vrs: &[u32],
        values: &mut [T],
    ) -> Status;
    /// Calls a set function.
    ///
    /// # Safety
    /// `handle` is a live instance; `vrs` and `values` are as long.
    unsafe fn set<T: 'static>(f: Self::Set<T>, handle: Handle, vrs: &[u32], values: &[T])
        -> Status;
    /// `SetDebugLogging`.
    ///
    /// # Safety
    /// `handle` is a live instance; the categories are NUL-terminated strings.
    unsafe fn set_debug_logging(
        api: &Self::Functions,
        handle: Handle,
        on: bool,
        categories: &[*const c_char],
    ) -> Status;
}

/// A snapshot of an instance (`fmi2GetFMUstate`, `fmi3GetFMUState`), valid for
/// the instance that took it; free it with [`super::Instance::free_fmu_state`]
/// (or the FMU frees it with the instance).
#[derive(Debug)]
pub struct FmuState {
    pointer: Handle,
    /// The instance that took it.
    owner: Handle,
    time: f64,
    state: State,
}

// SAFETY: the snapshot is an opaque handle used only through its instance.
unsafe impl Send for FmuState {}

/// The values of a get or set, as the call log shows them: `{1, 2, 3}`.
pub(crate) trait ValueList {
    fn list(&self) -> String;
}

impl<T: Display> ValueList for [T] {
    fn list(&self) -> String {
        let shown: Vec<String> = self.iter().map(ToString::to_string).collect();
        format!("{{{}}}", shown.join(", "))
    }
}

/// Strings quoted, as Rust writes them.
struct Quoted<'a, T>(&'a [T]);

impl<T: Debug> ValueList for Quoted<'_, T> {
    fn list(&self) -> String {
        let shown: Vec<String> = self.0.iter().map(|v| format!("{v:?}")).collect();
        format!("{{{}}}", shown.join(", "))
    }
}

/// One instance of an FMU of version `V`, checked against its status.
pub(crate) struct Core<V: Version> {
    pub(crate) handle: Handle,
    pub(crate) data: V::Data,
    /// The status after which `DoStep` needs nothing more: OK, or [`NEVER`]
    /// when calls are logged.
    quiet_ok: Status,
    /// The status of the last call that did not return OK (what [`Logged`]
    /// reports, having set it to OK before its call).
    last_status: Status,
    pub(crate) state: State,
    pub(crate) time: f64,
    log_calls: bool,
    pub(crate) extra: V::Extra,
    env: Box<Environment>,
    pub(crate) api: Arc<V::Functions>,
    /// Last: keeps the binary loaded and the unpacked folder in place.
    fmu: Fmu,
}

// SAFETY: an FMI instance may be used from any thread as long as calls on it are
// not concurrent; `Core` is not `Sync` and all calls take `&mut self`.
unsafe impl<V: Version> Send for Core<V> {}

/// What instantiation needs before the FMU is called: the name as a C string and
/// the environment the logger is given.
pub(crate) struct Prepared {
    pub(crate) c_name: CString,
    pub(crate) env: Box<Environment>,
}

impl Prepared {
    pub(crate) fn new(name: &str, options: InstanceOptions) -> Result<Prepared> {
        let c_name = CString::new(name).map_err(|_| {
            Error::config(
                format!("instance name {name:?}"),
                "contains a NUL character",
            )
        })?;
        Ok(Prepared {
            c_name,
            env: Box::new(Environment {
                name: name.to_owned(),
                sink: LogSink::new(options.echo_log),
            }),
        })
    }

    /// The core of the instance the FMU returned (`handle`), or the error of an
    /// instantiation that failed (NULL).
    pub(crate) fn finish<V: Version>(
        self,
        handle: Handle,
        fmu: &Fmu,
        api: &Arc<V::Functions>,
        options: InstanceOptions,
        extra: V::Extra,
    ) -> Result<Core<V>> {
        if handle.is_null() {
            return Err(Error::Instantiate {
                fmu: fmu.label(),
                instance: self.env.name.clone(),
                log: self.env.sink.take(),
            });
        }
        Ok(Core {
            handle,
            data: V::data(api),
            quiet_ok: if options.log_calls { NEVER } else { OK },
            last_status: OK,
            state: State::Instantiated,
            time: 0.0,
            log_calls: options.log_calls,
            extra,
            env: self.env,
            api: Arc::clone(api),
            fmu: fmu.clone(),
        })
    }
}

impl<V: Version> Core<V> {
    /// The instance name given at instantiation.
    pub(crate) fn name(&self) -> &str {
        &self.env.name
    }

    /// The FMU it is an instance of.
    pub(crate) fn fmu(&self) -> &Fmu {
        &self.fmu
    }

    /// Where it is in the state machine.
    pub(crate) fn state(&self) -> State {
        self.state
    }

    /// The current communication point.
    pub(crate) fn time(&self) -> f64 {
        self.time
    }

    /// What a data call's status is compared with (see the module documentation).
    #[inline(always)]
    pub(crate) fn quiet_ok(&self) -> Status {
        self.quiet_ok
    }

    /// Takes the log messages collected so far.
    pub(crate) fn take_log(&self) -> FmuLog {
        self.env.sink.take()
    }

    /// Prints a call with its status when calls are logged.
    pub(crate) fn log_call(&self, call: Arguments<'_>, status: Status) {
        if self.log_calls {
            eprintln!("[{}] {call} -> {}", self.env.name, V::status_name(status));
        }
    }

    /// Prints a call that returns nothing when calls are logged.
    fn log_void(&self, function: &str) {
        if self.log_calls {
            eprintln!("[{}] {function}()", self.env.name);
        }
    }

    /// The result of `function`'s `status`.
    #[inline(always)]
    pub(crate) fn check(&mut self, status: Status, function: &'static str) -> Result<()> {
        if status == OK {
            Ok(())
        } else {
            self.status_error(status, function)
        }
    }

    /// What `status` (not OK) of `function` means: the instance's next state and
    /// the call's result (a warning passes; anything else is an error with the
    /// FMU's messages).
    #[cold]
    #[inline(never)]
    pub(crate) fn status_error(&mut self, status: Status, function: &'static str) -> Result<()> {
        self.last_status = status;
        self.state = match status {
            WARNING => return Ok(()),
            ERROR => State::Error,
            FATAL => State::Fatal,
            _ => self.state,
        };
        let time = matches!(self.state, State::Stepping | State::Error | State::Fatal)
            .then_some(self.time);
        Err(Error::Status {
            fmu: self.fmu.label(),
            instance: self.env.name.clone(),
            function,
            status: V::status_name(status),
            time,
            log: self.env.sink.take(),
        })
    }

    /// Value references and values of different lengths.
    #[cold]
    pub(crate) fn length_mismatch(
        &self,
        function: &'static str,
        vrs: usize,
        values: usize,
    ) -> Error {
        Error::config(
            format!("instance '{}': {function}", self.env.name),
            format!("{vrs} value references but {values} values"),
        )
    }

    /// An error of a call in this instance that names it.
    #[cold]
    pub(crate) fn call_error(&self, function: &str, message: impl Into<String>) -> Error {
        Error::config(format!("instance '{}': {function}", self.env.name), message)
    }

    /// A get of values of type `T` with `f` (named `function`).
    #[inline(always)]
    pub(crate) fn get<T: ValueListItem>(
        &mut self,
        f: V::Get<T>,
        function: &'static str,
        vrs: &[u32],
        values: &mut [T],
    ) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(function, vrs.len(), values.len()));
        }
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements.
        let status = unsafe { V::get(f, self.handle, vrs, values) };
        self.check(status, function)
    }

    /// A set of values of type `T` with `f` (named `function`).
    #[inline(always)]
    pub(crate) fn set<T: ValueListItem>(
        &mut self,
        f: V::Set<T>,
        function: &'static str,
        vrs: &[u32],
        values: &[T],
    ) -> Result<()> {
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(function, vrs.len(), values.len()));
        }
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements.
        let status = unsafe { V::set(f, self.handle, vrs, values) };
        self.check(status, function)
    }

    /// Prints a get or set with its values when calls are logged.
    fn log_data_call<L: ValueList + ?Sized>(
        &self,
        function: &str,
        vrs: &[u32],
        values: &L,
        status: Status,
    ) {
        if !self.log_calls {
            return;
        }
        let n = &V::NAMES;
        let count = n
            .n_values
            .map(|name| format!(", {name}={}", vrs.len()))
            .unwrap_or_default();
        self.log_call(
            format_args!(
                "{function}({}={}, {}={}, {}={}{count})",
                n.value_references,
                vrs.list(),
                n.n_value_references,
                vrs.len(),
                n.values,
                values.list(),
            ),
            status,
        );
    }

    /// A call that takes only the instance and, when it succeeds, moves it to `next`.
    fn instance_call(&mut self, f: InstanceFn, function: &'static str, next: State) -> Result<()> {
        // SAFETY: a live instance.
        let status = unsafe { f(self.handle) };
        self.log_call(format_args!("{function}()"), status);
        self.check(status, function)?;
        self.state = next;
        Ok(())
    }

    /// Exits initialization mode: the instance is ready to step.
    pub(crate) fn exit_initialization_mode(&mut self) -> Result<()> {
        let f = V::lifecycle(&self.api).exit_initialization_mode;
        self.instance_call(f, V::NAMES.exit_initialization_mode, State::Stepping)
    }

    /// Terminates the instance.
    pub(crate) fn terminate(&mut self) -> Result<()> {
        let f = V::lifecycle(&self.api).terminate;
        self.instance_call(f, V::NAMES.terminate, State::Terminated)
    }

    /// Back to the state after instantiation.
    pub(crate) fn reset(&mut self) -> Result<()> {
        let f = V::lifecycle(&self.api).reset;
        self.instance_call(f, V::NAMES.reset, State::Instantiated)
    }

    /// `SetDebugLogging` for the given categories (all when empty).
    pub(crate) fn set_debug_logging(&mut self, on: bool, categories: &[&str]) -> Result<()> {
        let owned = c_strings(categories);
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: a live instance; the pointer array and strings outlive the call.
        let status = unsafe { V::set_debug_logging(&self.api, self.handle, on, &pointers) };
        let function = V::NAMES.set_debug_logging;
        self.log_call(
            format_args!(
                "{function}(loggingOn={}, nCategories={}, categories={categories:?})",
                V::boolean(on),
                categories.len()
            ),
            status,
        );
        self.check(status, function)
    }

    /// Sets String values.
    pub(crate) fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<()> {
        let function = V::NAMES.set_string;
        if vrs.len() != values.len() {
            return Err(self.length_mismatch(function, vrs.len(), values.len()));
        }
        let mut owned = Vec::with_capacity(values.len());
        for v in values {
            let c = CString::new(*v).map_err(|_| {
                self.call_error(function, format!("string {v:?} contains a NUL character"))
            })?;
            owned.push(c);
        }
        let pointers: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let (_, f) = V::strings(&self.api);
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements and the
        // strings outlive the call.
        let status = unsafe { V::set(f, self.handle, vrs, &pointers) };
        self.log_data_call(function, vrs, &Quoted(values), status);
        self.check(status, function)
    }

    /// Reads String values (copies of the FMU's strings).
    pub(crate) fn get_string(&mut self, vrs: &[u32]) -> Result<Vec<String>> {
        let mut pointers: Vec<*const c_char> = vec![std::ptr::null(); vrs.len()];
        let (f, _) = V::strings(&self.api);
        // SAFETY: a live instance; both arrays hold `vrs.len()` elements.
        let status = unsafe { V::get(f, self.handle, vrs, &mut pointers) };
        let values: Vec<String> = pointers
            .iter()
            .map(|&p| {
                if p.is_null() || status != OK {
                    String::new()
                } else {
                    // SAFETY: the FMU returns NUL-terminated strings valid until its next call.
                    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
                }
            })
            .collect();
        self.log_data_call(V::NAMES.get_string, vrs, &Quoted(&values), status);
        self.check(status, V::NAMES.get_string)?;
        Ok(values)
    }

    /// Can this instance save and restore its state (canGetAndSetFMUstate and the
    /// three functions present)?
    pub(crate) fn can_get_and_set_state(&self) -> bool {
        let f = V::state_functions(&self.api);
        self.fmu.description().can_get_and_set_state
            && f.get.is_some()
            && f.set.is_some()
            && f.free.is_some()
    }

    /// Can this instance also serialize its states (canSerializeFMUstate and the
    /// three functions present)?
    pub(crate) fn can_serialize_state(&self) -> bool {
        let f = V::state_functions(&self.api);
        self.can_get_and_set_state()
            && self.fmu.description().can_serialize_state
            && f.size.is_some()
            && f.serialize.is_some()
            && f.deserialize.is_some()
    }

    #[cold]
    fn state_fn_missing(&self, function: &'static str) -> Error {
        Error::Status {
            fmu: self.fmu.label(),
            instance: self.env.name.clone(),
            function,
            status: "no result: the FMU does not support FMU states",
            time: None,
            log: FmuLog::default(),
        }
    }

    /// An FMU state taken by another instance.
    #[cold]
    fn foreign_state(&self, function: &'static str) -> Error {
        self.call_error(function, "the FMU state was taken by another instance")
    }

    /// A snapshot of the instance as it is now.
    pub(crate) fn get_fmu_state(&mut self) -> Result<FmuState> {
        let function = V::NAMES.get_fmu_state;
        let (true, Some(f)) = (
            self.can_get_and_set_state(),
            V::state_functions(&self.api).get,
        ) else {
            return Err(self.state_fn_missing(function));
        };
        let mut pointer: Handle = std::ptr::null_mut();
        // SAFETY: a live instance and out-pointer (NULL asks for a new snapshot).
        let status = unsafe { f(self.handle, &mut pointer) };
        self.log_call(
            format_args!("{function}({}={pointer:p})", V::NAMES.fmu_state),
            status,
        );
        self.check(status, function)?;
        Ok(self.snapshot(pointer))
    }

    fn snapshot(&self, pointer: Handle) -> FmuState {
        FmuState {
            pointer,
            owner: self.handle,
            time: self.time,
            state: self.state,
        }
    }

    /// Returns to a snapshot this instance took.
    pub(crate) fn set_fmu_state(&mut self, snapshot: &FmuState) -> Result<()> {
        let function = V::NAMES.set_fmu_state;
        let Some(f) = V::state_functions(&self.api).set else {
            return Err(self.state_fn_missing(function));
        };
        if snapshot.owner != self.handle {
            return Err(self.foreign_state(function));
        }
        // SAFETY: a live instance; the snapshot came from it.
        let status = unsafe { f(self.handle, snapshot.pointer) };
        self.log_call(
            format_args!("{function}({}={:p})", V::NAMES.fmu_state, snapshot.pointer),
            status,
        );
        self.check(status, function)?;
        self.time = snapshot.time;
        self.state = snapshot.state;
        Ok(())
    }

    /// Frees a snapshot this instance took.
    pub(crate) fn free_fmu_state(&mut self, snapshot: FmuState) -> Result<()> {
        let function = V::NAMES.free_fmu_state;
        let Some(f) = V::state_functions(&self.api).free else {
            return Err(self.state_fn_missing(function));
        };
        if snapshot.owner != self.handle {
            return Err(self.foreign_state(function));
        }
        let mut pointer = snapshot.pointer;
        // SAFETY: a live instance; the snapshot came from it and is freed once.
        let status = unsafe { f(self.handle, &mut pointer) };
        self.log_call(
            format_args!("{function}({}={:p})", V::NAMES.fmu_state, snapshot.pointer),
            status,
        );
        self.check(status, function)
    }

    /// The bytes of a snapshot this instance took (`SerializedFMUstateSize`,
    /// then `SerializeFMUstate`), to be restored with
    /// [`Core::deserialize_fmu_state`] by an instance of the same FMU.
    pub(crate) fn serialize_fmu_state(&mut self, snapshot: &FmuState) -> Result<Vec<u8>> {
        let names = &V::NAMES;
        let functions = V::state_functions(&self.api);
        let (true, Some(size_fn), Some(serialize)) = (
            self.can_serialize_state(),
            functions.size,
            functions.serialize,
        ) else {
            return Err(self.state_fn_missing(names.serialize_fmu_state));
        };
        if snapshot.owner != self.handle {
            return Err(self.foreign_state(names.serialize_fmu_state));
        }
        let mut size = 0usize;
        // SAFETY: a live instance, its snapshot and an out-pointer.
        let status = unsafe { size_fn(self.handle, snapshot.pointer, &mut size) };
        self.log_call(
            format_args!(
                "{}({}={:p}, size={size})",
                names.serialized_fmu_state_size, names.fmu_state, snapshot.pointer
            ),
            status,
        );
        self.check(status, names.serialized_fmu_state_size)?;
        let mut bytes = vec![0u8; size];
        // SAFETY: as above; the buffer holds `size` bytes (the version's byte
        // type is one byte, as u8).
        let status = unsafe {
            serialize(
                self.handle,
                snapshot.pointer,
                bytes.as_mut_ptr().cast::<V::Byte>(),
                size,
            )
        };
        self.log_call(
            format_args!(
                "{}({}={:p}, size={size})",
                names.serialize_fmu_state, names.fmu_state, snapshot.pointer
            ),
            status,
        );
        self.check(status, names.serialize_fmu_state)?;
        Ok(bytes)
    }

    /// A snapshot made from `bytes` of [`Core::serialize_fmu_state`]; set it with
    /// [`Core::set_fmu_state`]. It carries the instance's current time and state,
    /// which the bytes do not tell the importer.
    pub(crate) fn deserialize_fmu_state(&mut self, bytes: &[u8]) -> Result<FmuState> {
        let function = V::NAMES.deserialize_fmu_state;
        let deserialize = V::state_functions(&self.api).deserialize;
        let (true, Some(deserialize)) = (self.can_serialize_state(), deserialize) else {
            return Err(self.state_fn_missing(function));
        };
        let mut pointer: Handle = std::ptr::null_mut();
        // SAFETY: a live instance; the buffer holds `bytes.len()` bytes.
        let status = unsafe {
            deserialize(
                self.handle,
                bytes.as_ptr().cast::<V::Byte>(),
                bytes.len(),
                &mut pointer,
            )
        };
        self.log_call(
            format_args!(
                "{function}(size={}, {}={pointer:p})",
                bytes.len(),
                V::NAMES.fmu_state
            ),
            status,
        );
        self.check(status, function)?;
        Ok(self.snapshot(pointer))
    }
}

/// The data calls of a core that logs its calls: each call, then its log line
/// with the values (for a get, those the FMU returned), written once for every
/// version. The log shows the call as the master makes it (an FMI 3.0 Boolean
/// as 0 or 1, Enumerations among Int32 values).
pub(crate) struct Logged<'a, V: Version>(pub(crate) &'a mut Core<V>);

/// One logged data call: `$call` on the core, then its line.
macro_rules! logged {
    ($self:ident, $name:ident, $method:ident, $vrs:ident, $values:ident) => {{
        let core = &mut *$self.0;
        core.last_status = OK;
        let result = core.$method($vrs, $values);
        // An error without a status (mismatched lengths) made no call to log.
        if result.is_ok() || core.last_status != OK {
            core.log_data_call(V::NAMES.$name, $vrs, &*$values, core.last_status);
        }
        result
    }};
}

impl<V: Version> DataCalls for Logged<'_, V>
where
    Core<V>: DataCalls,
{
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<()> {
        logged!(self, set_real, set_real, vrs, values)
    }
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<()> {
        logged!(self, get_real, get_real, vrs, values)
    }
    fn set_integer(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        logged!(self, set_integer, set_integer, vrs, values)
    }
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        logged!(self, get_integer, get_integer, vrs, values)
    }
    fn set_boolean(&mut self, vrs: &[u32], values: &[i32]) -> Result<()> {
        logged!(self, set_boolean, set_boolean, vrs, values)
    }
    fn get_boolean(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<()> {
        logged!(self, get_boolean, get_boolean, vrs, values)
    }
    /// Logged by the core's slow path, which a logging instance always takes.
    fn do_step_at(&mut self, time: f64, step: f64) -> Result<StepOutcome> {
        self.0.do_step_at(time, step)
    }
}

/// A value type the call log can show.
pub(crate) trait ValueListItem: Display + 'static {}
impl<T: Display + 'static> ValueListItem for T {}

impl<V: Version> Drop for Core<V> {
    fn drop(&mut self) {
        let lifecycle = V::lifecycle(&self.api);
        match self.state {
            State::Fatal => {}
            State::Initialization | State::Stepping => {
                // SAFETY: a live instance; terminate before free as the state machine asks.
                let status = unsafe { (lifecycle.terminate)(self.handle) };
                self.log_call(format_args!("{}()", V::NAMES.terminate), status);
                // SAFETY: as above, freed once.
                unsafe { (lifecycle.free_instance)(self.handle) };
                self.log_void(V::NAMES.free_instance);
            }
            State::Instantiated | State::Terminated | State::Error => {
                // SAFETY: a live instance, freed once.
                unsafe { (lifecycle.free_instance)(self.handle) };
                self.log_void(V::NAMES.free_instance);
            }
        }
    }
}

/// Log categories as C strings (a category with a NUL character becomes empty).
fn c_strings(texts: &[&str]) -> Vec<CString> {
    texts
        .iter()
        .map(|c| CString::new(*c).unwrap_or_default())
        .collect()
}
