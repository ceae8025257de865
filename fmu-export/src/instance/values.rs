//! Getting and setting values: value references checked against the type, the state and the causality, outputs computed when due.

use super::*;

impl<M: Model> Instance<M> {
    /// Looks up a variable by value reference and checks its type. Value
    /// references are the table's indices, so this is one bounds check.
    #[inline]
    pub(super) fn var(
        &self,
        function: &str,
        vr: u32,
        expected: TypeClass,
    ) -> Result<&'static Var, Status> {
        match M::info().variables.get(vr as usize) {
            Some(var) if expected.accepts(&var.kind) => Ok(var),
            found => Err(self.wrong_var(function, vr, found, expected)),
        }
    }

    #[cold]
    #[inline(never)]
    pub(super) fn wrong_var(
        &self,
        function: &str,
        vr: u32,
        found: Option<&Var>,
        expected: TypeClass,
    ) -> Status {
        match found {
            Some(var) => self.error(
                function,
                format_args!(
                    "value reference {vr} is \"{}\", a {} variable, not {}",
                    var.name,
                    expected.name_of(&var.kind),
                    expected.name()
                ),
            ),
            None => self.error(
                function,
                format_args!(
                    "unknown value reference {vr} for a {} variable",
                    expected.name()
                ),
            ),
        }
    }

    /// A get or set of an FMI 3.0 type no variable of this model has: an error
    /// naming the first value reference and what it is, `Ok` for none.
    #[cold]
    pub fn no_variable_of_type(
        &self,
        function: &str,
        type_name: &str,
        vrs: &[u32],
        time_vr: u32,
    ) -> Status {
        let Some(&vr) = vrs.first() else {
            return Status::Ok;
        };
        match M::info().variables.get(vr as usize) {
            Some(var) => self.error(
                function,
                format_args!(
                    "value reference {vr} is \"{}\", a {} variable, not {type_name}",
                    var.name,
                    TypeClass::Float64.name_of(&var.kind)
                ),
            ),
            None if vr == time_vr => self.error(
                function,
                format_args!(
                    "value reference {vr} is \"time\", a Float64 variable, not {type_name}"
                ),
            ),
            None => self.error(
                function,
                format_args!(
                    "unknown value reference {vr}: the model has no {type_name} variables"
                ),
            ),
        }
    }

    /// Must a read of `vrs` compute the outputs first (the last step deferred
    /// them, or inputs were set since), or is every one of them current
    /// ([`Model::output_is_current`])?
    #[inline(always)]
    pub fn outputs_due(&self, vrs: &[u32]) -> bool {
        self.initialized
            && self.outputs_stale
            && !vrs.iter().all(|&vr| self.model.output_is_current(vr))
    }

    /// Brings the outputs up to date with the inputs, if they are not.
    #[inline]
    pub fn refresh_outputs(&mut self) {
        if self.outputs_stale {
            self.model.update_outputs(&mut self.values, self.time);
            self.outputs_stale = false;
        }
    }

    /// The slots of the continuous states and their derivatives, brought up to
    /// date: they are computed when read, so that a step never pays for them.
    pub(super) fn refresh_states(&mut self) {
        let pairs = M::CONTINUOUS_STATES;
        let mut x = vec![0.0; pairs.len()];
        let mut dx = vec![0.0; pairs.len()];
        self.model.continuous_states(&mut x);
        self.model.derivatives(&self.values, self.time, &mut dx);
        for (&(state, derivative), (x, dx)) in pairs.iter().zip(x.iter().zip(&dx)) {
            self.values.set(state, *x);
            self.values.set(derivative, *dx);
        }
    }

    /// Whether [`access_of`] gave value reference `vr` every bit of `bits`.
    #[inline(always)]
    pub(super) fn may(&self, vr: u32, bits: u8) -> bool {
        self.access
            .get(vr as usize)
            .is_some_and(|&a| a & bits == bits)
    }

    /// The common `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean` in one
    /// pass over `vrs`: each value reference checked (of the type asked for, not
    /// a local variable: the continuous states and derivatives are computed when
    /// read) and its slot read in the same iteration, in a state that allows
    /// reading. [`Read::Due`] when an output to read must be computed first
    /// ([`Instance::outputs_due`]): [`Instance::refresh_outputs`], then read
    /// again. [`Read::Declined`] leaves the call to [`Instance::get`], which
    /// checks and reports; what was written to `out` by then it writes again.
    #[inline(always)]
    pub fn read_into<T>(
        &self,
        class: TypeClass,
        vrs: &[u32],
        out: &mut [T],
        convert: impl Fn(f64) -> T,
    ) -> Read {
        // Slots and flags alike long (as they always are), so that a value
        // reference the flags accept needs no second bounds check.
        if !allowed::GET.contains(self.state) || self.values.0.len() != self.access.len() {
            return Read::Declined;
        }
        let due = self.initialized && self.outputs_stale;
        for (o, &vr) in out.iter_mut().zip(vrs) {
            if !self.may(vr, class.bit()) {
                return Read::Declined;
            }
            if due && !self.model.output_is_current(vr) {
                return Read::Due;
            }
            *o = convert(self.values.real(vr));
        }
        Read::Done
    }

    /// The common `fmi2SetReal` in one pass over `vrs`: each value reference a
    /// Real input, each value finite, a state that allows setting (what
    /// `settable` and `check_value` decide for such a variable), each slot
    /// written once its value is checked. True when every one was; otherwise
    /// false, leaving [`Instance::set`] to check and report: it writes the
    /// values before the one refused again, as it would have alone.
    #[inline(always)]
    pub fn set_real_inputs(&mut self, vrs: &[u32], values: &[f64]) -> bool {
        if !allowed::SET.contains(self.state)
            || vrs.len() != values.len()
            || self.values.0.len() != self.access.len()
        {
            return false;
        }
        for (&vr, &v) in vrs.iter().zip(values) {
            if !(self.may(vr, REAL_INPUT) && finite(v)) {
                return false;
            }
            self.values.set(vr, v);
        }
        self.outputs_stale = true;
        true
    }

    /// `fmi2GetReal`, `fmi2GetInteger`, `fmi2GetBoolean`: reads the slots of `vrs`;
    /// `time_vr`, the independent variable FMI 3.0 declares, reads the time.
    #[inline(always)]
    pub fn get(
        &mut self,
        function: &str,
        class: TypeClass,
        vrs: &[u32],
        time_vr: Option<u32>,
        mut write: impl FnMut(usize, f64),
    ) -> Status {
        if let Err(s) = self.check_state(function, allowed::GET) {
            return s;
        }
        if self.outputs_due(vrs) {
            self.refresh_outputs();
        }
        let reads_state = |vr: u32| {
            M::CONTINUOUS_STATES
                .iter()
                .any(|&(x, dx)| vr == x || vr == dx)
        };
        if self.initialized && vrs.iter().any(|&vr| reads_state(vr)) {
            self.refresh_states();
        }
        for (i, &vr) in vrs.iter().enumerate() {
            if time_vr == Some(vr) {
                write(i, self.time);
                continue;
            }
            if let Err(s) = self.var(function, vr, class) {
                return s;
            }
            write(i, self.values.real(vr));
        }
        Status::Ok
    }

    /// `fmi2SetReal`, `fmi2SetInteger`, `fmi2SetBoolean`: writes the slots of `vrs`
    /// after checking that each may be set now and that its value is valid.
    #[inline(always)]
    pub fn set(
        &mut self,
        function: &str,
        class: TypeClass,
        vrs: &[u32],
        value: impl Fn(usize) -> f64,
    ) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET) {
            return s;
        }
        for (i, &vr) in vrs.iter().enumerate() {
            let var = match self.var(function, vr, class) {
                Ok(v) => v,
                Err(s) => return s,
            };
            if let Err(why) = settable(var, self.state) {
                return self.error(function, format_args!("cannot set \"{}\": {why}", var.name));
            }
            let v = value(i);
            if let Err(why) = check_value(var, v) {
                return self.error(function, format_args!("\"{}\" = {v}: {why}", var.name));
            }
            self.values.set(vr, v);
        }
        self.outputs_stale = true;
        Status::Ok
    }
}
