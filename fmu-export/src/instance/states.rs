//! FMU states: snapshots taken, restored, freed, serialized and read back.

use super::*;

/// A snapshot of an instance for `fmi2GetFMUstate`/`fmi2SetFMUstate`.
#[derive(Clone)]
pub struct Snapshot<M: Model> {
    model: M,
    values: Values,
    time: f64,
    state: FsmState,
    initialized: bool,
    outputs_stale: bool,
}

/// Serialized form of a [`Snapshot`] (postcard), tagged with the GUID so that a
/// state from another model is refused.
#[derive(serde::Serialize, serde::Deserialize)]
struct SerializedSnapshot {
    guid: String,
    values: Vec<f64>,
    time: f64,
    /// An [`FsmState`] (a u16 since Model Exchange: the same bytes as the u8
    /// it was for every Co-Simulation state).
    state: u16,
    initialized: bool,
    model_state: Vec<f64>,
}

impl<M: Model> Instance<M> {
    pub(super) fn snapshot(&self) -> Snapshot<M> {
        Snapshot {
            model: self.model.clone(),
            values: self.values.clone(),
            time: self.time,
            state: self.state,
            initialized: self.initialized,
            outputs_stale: self.outputs_stale,
        }
    }

    /// `fmi2GetFMUstate`: a new state, or `existing` overwritten.
    pub fn get_fmu_state(&mut self, function: &str, existing: usize) -> Result<usize, Status> {
        self.check_state(function, allowed::FMU_STATE)?;
        let snap = self.snapshot();
        if existing == 0 {
            Ok(self.register(snap))
        } else if self.live_states.contains(&existing) {
            // SAFETY: `existing` is a live state this instance allocated with
            // `register` and has not freed.
            unsafe { *(existing as *mut Snapshot<M>) = snap };
            Ok(existing)
        } else {
            Err(self.error(
                function,
                "the FMUstate passed in was not created by this instance",
            ))
        }
    }

    pub(super) fn register(&mut self, snap: Snapshot<M>) -> usize {
        let ptr = Box::into_raw(Box::new(snap)) as usize;
        self.live_states.insert(ptr);
        ptr
    }

    pub(super) fn live_state(&self, function: &str, ptr: usize) -> Result<&Snapshot<M>, Status> {
        if ptr != 0 && self.live_states.contains(&ptr) {
            // SAFETY: as in `get_fmu_state`.
            Ok(unsafe { &*(ptr as *const Snapshot<M>) })
        } else {
            Err(self.error(
                function,
                "the FMUstate is null, freed, or was not created by this instance",
            ))
        }
    }

    pub fn set_fmu_state(&mut self, function: &str, ptr: usize) -> Status {
        if let Err(s) = self.check_state(function, allowed::FMU_STATE) {
            return s;
        }
        let snap = match self.live_state(function, ptr) {
            Ok(s) => s.clone(),
            Err(s) => return s,
        };
        self.model = snap.model;
        self.values = snap.values;
        self.time = snap.time;
        self.state = snap.state;
        self.initialized = snap.initialized;
        self.outputs_stale = snap.outputs_stale;
        Status::Ok
    }

    pub fn free_fmu_state(&mut self, function: &str, ptr: usize) -> Status {
        if let Err(s) = self.check_state(function, allowed::FMU_STATE) {
            return s;
        }
        if ptr == 0 {
            return Status::Ok;
        }
        if !self.live_states.remove(&ptr) {
            return self.error(
                function,
                "the FMUstate was freed already or not created by this instance",
            );
        }
        // SAFETY: `ptr` came from `Box::into_raw` in `register` and was live.
        drop(unsafe { Box::from_raw(ptr as *mut Snapshot<M>) });
        Status::Ok
    }

    pub fn serialize_fmu_state(&self, function: &str, ptr: usize) -> Result<Vec<u8>, Status> {
        self.check_state(function, allowed::FMU_STATE)?;
        let snap = self.live_state(function, ptr)?;
        let ser = SerializedSnapshot {
            guid: self.guid.to_owned(),
            values: snap.values.0.clone(),
            time: snap.time,
            state: snap.state as u16,
            initialized: snap.initialized,
            model_state: snap.model.save_state(),
        };
        postcard::to_stdvec(&ser).map_err(|e| self.error(function, e))
    }

    pub fn deserialize_fmu_state(
        &mut self,
        function: &str,
        bytes: &[u8],
        existing: usize,
    ) -> Result<usize, Status> {
        self.check_state(function, allowed::FMU_STATE)?;
        if existing != 0 && !self.live_states.contains(&existing) {
            return Err(self.error(
                function,
                "the FMUstate passed in was not created by this instance",
            ));
        }
        let ser: SerializedSnapshot = postcard::from_bytes(bytes)
            .map_err(|e| self.error(function, format_args!("not a serialized FMU state: {e}")))?;
        if ser.guid != self.guid {
            return Err(self.error(
                function,
                format_args!("the state belongs to GUID {}, not {}", ser.guid, self.guid),
            ));
        }
        let n = M::info().variables.len();
        if ser.values.len() != n {
            return Err(self.error(
                function,
                format_args!("the state has {} values, the model {n}", ser.values.len()),
            ));
        }
        let interface_states: &[FsmState] = if self.model_exchange {
            &[S::EventMode, S::ContinuousTimeMode]
        } else {
            &[S::StepComplete, S::StepFailed]
        };
        let state = [
            S::Instantiated,
            S::InitializationMode,
            S::Terminated,
            S::Error,
        ]
        .iter()
        .chain(interface_states)
        .copied()
        .find(|s| *s as u16 == ser.state)
        .ok_or_else(|| {
            self.error(
                function,
                format_args!("invalid machine state {} for this interface", ser.state),
            )
        })?;
        if !ser.time.is_finite() {
            return Err(self.error(function, "the state's time is not finite"));
        }
        // The same checks as fmi2SetReal & co.: a model may rely on its inputs
        // being finite whichever way they arrived.
        for (var, &v) in M::info().variables.iter().zip(&ser.values) {
            if let Err(why) = check_value(var, v) {
                return Err(self.error(
                    function,
                    format_args!("\"{}\" = {v} in the state: {why}", var.name),
                ));
            }
        }
        let values = Values(ser.values);
        let mut model = M::new();
        if ser.initialized {
            let log = |category: LogCategory, message: &str| {
                self.log(Status::Ok, category, message);
            };
            let ctx = Context {
                resource_dir: self.resource_dir.clone(),
                start_time: self.start_time,
                stop_time: self.stop_time,
                log: &log,
            };
            let mut scratch = values.clone();
            model
                .initialize(&mut scratch, &ctx)
                .map_err(|e| self.error(function, &e))?;
            model
                .restore_state(&ser.model_state)
                .map_err(|e| self.error(function, &e))?;
        }
        let snap = Snapshot {
            model,
            values,
            time: ser.time,
            state,
            initialized: ser.initialized,
            outputs_stale: false,
        };
        if existing != 0 {
            // SAFETY: checked live above.
            unsafe { *(existing as *mut Snapshot<M>) = snap };
            Ok(existing)
        } else {
            Ok(self.register(snap))
        }
    }
}
