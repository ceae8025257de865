//! Model Exchange: time, continuous states, derivatives, event indicators and the event iteration.

use super::*;

impl<M: Model> Instance<M> {
    /// Whether this instance runs under Model Exchange.
    pub fn is_model_exchange(&self) -> bool {
        self.model_exchange
    }

    /// `fmi2SetTime`.
    pub fn set_time(&mut self, function: &str, time: f64) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET_TIME) {
            return s;
        }
        if !finite(time) {
            return self.error(function, format_args!("time {time} is not finite"));
        }
        self.time = time;
        self.outputs_stale = true;
        Status::Ok
    }

    /// Checks that a state vector has the model's length.
    pub(super) fn check_state_count(&self, function: &str, n: usize) -> Result<(), Status> {
        let expected = M::CONTINUOUS_STATES.len();
        if n == expected {
            Ok(())
        } else {
            Err(self.error(
                function,
                format_args!("nx = {n}, the model has {expected} continuous states"),
            ))
        }
    }

    /// `fmi2SetContinuousStates`.
    pub fn set_continuous_states(&mut self, function: &str, x: &[f64]) -> Status {
        if let Err(s) = self.check_state(function, allowed::SET_CONTINUOUS_STATES) {
            return s;
        }
        if let Err(s) = self.check_state_count(function, x.len()) {
            return s;
        }
        if let Some(i) = x.iter().position(|v| !finite(*v)) {
            return self.error(function, format_args!("x[{i}] = {} is not finite", x[i]));
        }
        self.model.set_continuous_states(x);
        self.outputs_stale = true;
        Status::Ok
    }

    /// `fmi2GetContinuousStates`.
    pub fn continuous_states(&self, function: &str, x: &mut [f64]) -> Status {
        if let Err(s) = self
            .check_state(function, allowed::GET_CONTINUOUS_STATES)
            .and_then(|()| self.check_state_count(function, x.len()))
        {
            return s;
        }
        self.model.continuous_states(x);
        Status::Ok
    }

    /// `fmi2GetDerivatives`: at the instance's time, states and inputs.
    pub fn derivatives(&self, function: &str, dx: &mut [f64]) -> Status {
        if let Err(s) = self
            .check_state(function, allowed::GET_DERIVATIVES)
            .and_then(|()| self.check_state_count(function, dx.len()))
        {
            return s;
        }
        self.model.derivatives(&self.values, self.time, dx);
        Status::Ok
    }

    /// `fmi2GetNominalsOfContinuousStates`: 1, the states being of the order
    /// of the outputs.
    pub fn nominals(&self, function: &str, nominals: &mut [f64]) -> Status {
        if let Err(s) = self
            .check_state(function, allowed::GET_NOMINALS)
            .and_then(|()| self.check_state_count(function, nominals.len()))
        {
            return s;
        }
        nominals.fill(1.0);
        Status::Ok
    }

    /// `fmi2GetEventIndicators`: the models have none (their events are time
    /// events).
    pub fn event_indicators(&self, function: &str, n: usize) -> Status {
        if let Err(s) = self.check_state(function, allowed::GET_EVENT_INDICATORS) {
            return s;
        }
        if n == 0 {
            Status::Ok
        } else {
            self.error(
                function,
                format_args!("ni = {n}, the model has no event indicators"),
            )
        }
    }

    /// `fmi2EnterEventMode`.
    pub fn enter_event_mode(&mut self, function: &str) -> Status {
        self.transition(function, allowed::ENTER_EVENT_MODE, S::EventMode)
    }

    /// `fmi2NewDiscreteStates`: nothing to iterate (the model's discrete
    /// changes are functions of time); the next time event, if any.
    pub fn new_discrete_states(&mut self, function: &str) -> Result<Option<f64>, Status> {
        self.check_state(function, allowed::NEW_DISCRETE_STATES)?;
        self.outputs_stale = true;
        Ok(self.model.next_time_event(self.time))
    }

    /// `fmi2EnterContinuousTimeMode`.
    pub fn enter_continuous_time_mode(&mut self, function: &str) -> Status {
        self.transition(
            function,
            allowed::ENTER_CONTINUOUS_TIME_MODE,
            S::ContinuousTimeMode,
        )
    }

    /// `fmi2CompletedIntegratorStep`: no step event, no termination.
    pub fn completed_integrator_step(&mut self, function: &str) -> Status {
        if let Err(s) = self.check_state(function, allowed::COMPLETED_INTEGRATOR_STEP) {
            return s;
        }
        self.last_successful_time = self.time;
        Status::Ok
    }

    pub fn last_successful_time(&self) -> Result<f64, Status> {
        self.check_state("fmi2GetRealStatus", allowed::GET_STATUS)?;
        Ok(self.last_successful_time)
    }

    pub fn do_step_status(&self) -> Result<Status, Status> {
        self.check_state("fmi2GetStatus", allowed::GET_STATUS)?;
        Ok(match self.state {
            S::StepComplete | S::Terminated => Status::Ok,
            _ => Status::Error,
        })
    }

    pub fn terminated_status(&self) -> Result<bool, Status> {
        self.check_state("fmi2GetBooleanStatus", allowed::GET_STATUS)?;
        Ok(self.state == S::Terminated)
    }
}
