//! `DoStep`: a Co-Simulation step, its time and stop-time checks.

use super::*;

impl<M: Model> Instance<M> {
    /// `fmi2DoStep`, `fmi3DoStep`. Inline in each, inside its panic guard, so
    /// that a step pays for one call's prologue rather than two.
    #[inline(always)]
    pub fn do_step(&mut self, function: &str, current: f64, step: f64) -> Status {
        if let Err(s) = self.check_state(function, allowed::DO_STEP) {
            return s;
        }
        if !(step > 0.0 && finite(step)) {
            return self.error(
                function,
                format_args!("communicationStepSize {step} is not a positive finite number"),
            );
        }
        // The exact comparisons first: the tolerance only matters when they fail.
        if !finite(current)
            || (current != self.time && (current - self.time).abs() > self.time_tolerance(step))
        {
            return self.error(
                function,
                format_args!(
                    "currentCommunicationPoint {current} does not match the FMU's time {}",
                    self.time
                ),
            );
        }
        let end = current + step;
        if end > self.stop_limit {
            if let Some(refused) = self.beyond_stop_time(function, end, step) {
                return refused;
            }
        }
        match self.model.do_step(&mut self.values, current, step) {
            Ok(()) => {
                self.time = end;
                self.last_successful_time = self.time;
                // `do_step` wrote the outputs at the new time from the held inputs,
                // or left them to `update_outputs`.
                self.outputs_stale = M::DEFERS_STEP_OUTPUTS;
                Status::Ok
            }
            Err(message) => {
                self.state = S::Error;
                self.error(function, &message)
            }
        }
    }

    /// How far a step's times may be from the instance's, for a step of `step`.
    #[inline]
    pub(super) fn time_tolerance(&self, step: f64) -> f64 {
        TIME_TOLERANCE * self.time.abs().max(step).max(1.0)
    }

    /// A step to `end`, past the stop time: refused unless within the
    /// tolerance of it.
    #[cold]
    #[inline(never)]
    pub(super) fn beyond_stop_time(&self, function: &str, end: f64, step: f64) -> Option<Status> {
        let stop = self.stop_limit;
        (end > stop + self.time_tolerance(step)).then(|| {
            self.error(
                function,
                format_args!("step to {end} goes beyond stopTime {stop}"),
            )
        })
    }
}
