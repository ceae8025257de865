//! Experiments: the time grid of a run (start, stop, step, step schedule, output
//! interval), stepping a system over it, and recording chosen variables to CSV
//! ([`CsvRecorder`]).

mod input;
mod output;

use std::io::Write;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::fmi::{Description, StepOutcome};
use crate::master::{System, SystemSpec};
pub use input::InputSignals;
pub use output::{create_output, header, CsvRecorder};

/// Time grid of one run.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct Experiment {
    /// Start time (s).
    pub start: f64,
    /// Stop time (s).
    pub stop: f64,
    /// Communication step.
    pub step: f64,
    /// `(from time, step)`: from that time on, use that step. Needs every FMU to
    /// accept a changing step.
    pub step_schedule: Vec<(f64, f64)>,
    /// Allow a shorter last step so that `stop` is hit exactly.
    pub variable_step: bool,
    /// Recording interval; `None` records every step.
    pub output_interval: Option<f64>,
    /// Tolerance passed to `fmi2SetupExperiment`, if any.
    pub tolerance: Option<f64>,
}

impl Default for Experiment {
    fn default() -> Self {
        Experiment {
            start: 0.0,
            stop: 1.0,
            step: 1e-4,
            step_schedule: Vec::new(),
            variable_step: false,
            output_interval: None,
            tolerance: None,
        }
    }
}

/// A stretch of equal steps: `t_k = start + k * step` for `k < count`, the last
/// one possibly shorter so that it ends at `end`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// First communication point.
    pub start: f64,
    /// Where the last step ends.
    pub end: f64,
    /// The step.
    pub step: f64,
    /// How many steps.
    pub count: u64,
}

impl Segment {
    /// Communication point `k` (`end` from `count` on).
    #[inline]
    pub fn point(&self, k: u64) -> f64 {
        if k >= self.count {
            self.end
        } else {
            self.start + k as f64 * self.step
        }
    }
}

/// How many steps of `step` make `span`, when that is a whole number (at least one)
/// up to rounding: the one test of "a whole number of steps" everywhere.
pub fn whole_steps(span: f64, step: f64) -> Option<u64> {
    let exact = (span / step).round();
    let tolerance = 1e-9 * span.abs().max(step);
    ((exact * step - span).abs() <= tolerance && exact >= 1.0).then_some(exact as u64)
}

fn positive(x: f64, what: &str, context: &str) -> Result<()> {
    if x.is_finite() && x > 0.0 {
        Ok(())
    } else {
        Err(Error::config(
            context,
            format!("{what} must be a positive number, got {x}"),
        ))
    }
}

impl Experiment {
    /// The default experiment of an FMU's description, with this type's defaults
    /// (0..1 s at 1e-4 s) for what it leaves out.
    pub fn defaults_of(description: &Description) -> Experiment {
        let d = Experiment::default();
        Experiment {
            start: description.default_start.unwrap_or(d.start),
            stop: description.default_stop.unwrap_or(d.stop),
            step: description.default_step.unwrap_or(d.step),
            tolerance: description.default_tolerance,
            ..d
        }
    }

    /// The output interval and the first step (the base step, then the step
    /// schedule's) of which it is not a whole number: recording at such an
    /// interval would give an uneven grid, at the communication points just past
    /// its multiples.
    /// A value that is not a positive number is not looked at (that is another
    /// error).
    pub fn uneven_output_interval(&self) -> Option<(f64, f64)> {
        let usable = |x: f64| x.is_finite() && x > 0.0;
        let interval = self.output_interval.filter(|&i| usable(i))?;
        std::iter::once(self.step)
            .chain(self.step_schedule.iter().map(|&(_, step)| step))
            .filter(|&step| usable(step))
            .find(|&step| whole_steps(interval, step).is_none())
            .map(|step| (interval, step))
    }

    /// Checks the numbers and splits the run into segments of equal steps.
    /// `can_vary` tells whether all FMUs accept a changing step.
    pub fn segments(&self, can_vary: bool, context: &str) -> Result<Vec<Segment>> {
        if !(self.start.is_finite() && self.stop.is_finite()) || self.stop <= self.start {
            return Err(Error::config(
                context,
                format!(
                    "stop time {} must be after start time {}",
                    self.stop, self.start
                ),
            ));
        }
        positive(self.step, "the communication step", context)?;
        if let Some(interval) = self.output_interval {
            positive(interval, "the output interval", context)?;
        }
        let varying = !self.step_schedule.is_empty() || self.variable_step;
        if varying && !can_vary {
            return Err(Error::config(
                context,
                "a variable communication step was asked for, but an FMU does not set canHandleVariableCommunicationStepSize",
            ));
        }
        let mut changes: Vec<(f64, f64)> = vec![(self.start, self.step)];
        let mut last = self.start;
        for &(from, step) in &self.step_schedule {
            positive(step, "a step of the step schedule", context)?;
            if from.is_nan() || from <= last || from >= self.stop {
                return Err(Error::config(
                    context,
                    format!(
                        "the step schedule's times must increase strictly and lie within ({}, {}); got {from}",
                        self.start, self.stop
                    ),
                ));
            }
            last = from;
            changes.push((from, step));
        }
        if let Some((interval, step)) = self.uneven_output_interval() {
            return Err(Error::config(
                context,
                format!("the output interval {interval} is not a whole number of communication steps of {step}"),
            ));
        }
        let mut segments = Vec::with_capacity(changes.len());
        for (i, &(from, step)) in changes.iter().enumerate() {
            let end = changes.get(i + 1).map_or(self.stop, |c| c.0);
            let span = end - from;
            // A step schedule alone changes the step, it does not shorten one:
            // only `variable_step` allows a stretch to end on a shorter step.
            let count = match whole_steps(span, step) {
                Some(count) => count,
                None if self.variable_step => (span / step).ceil().max(1.0) as u64,
                None => {
                    return Err(Error::config(
                        context,
                        format!(
                            "the interval [{from}, {end}] is not a whole number of steps of {step}; choose another step or allow a variable step"
                        ),
                    ))
                }
            };
            segments.push(Segment {
                start: from,
                end,
                step,
                count,
            });
        }
        Ok(segments)
    }
}

/// What a run did.
#[derive(Clone, Debug, PartialEq, serde::Serialize)]
pub struct RunSummary {
    /// Macro steps taken.
    pub steps: u64,
    /// Time the run ended at.
    pub end_time: f64,
    /// Time at which an FMU asked to end the simulation, if it did.
    pub terminated_by_fmu_at: Option<f64>,
    /// CSV rows written (the header not counted).
    pub rows_written: u64,
    /// Wall-clock time of the run.
    pub wall_seconds: f64,
}

/// Steps `system` (already initialized) over `experiment`, recording at the
/// output points: the start, the communication point at or just past each
/// multiple of the output interval, and the stop time. The recorder is flushed even when a step fails, so rows
/// written before the failure stay readable.
pub fn run_system<W: Write>(
    system: &mut System,
    experiment: &Experiment,
    recorder: &mut Option<CsvRecorder<W>>,
) -> Result<RunSummary> {
    run_system_with_input(system, experiment, recorder, None, None)
}

/// [`run_system`] with input signals set before every step, and `observe`, if
/// given, called as [`run_system_observed`] calls it (how a command shows its
/// progress).
pub fn run_system_with_input<W: Write>(
    system: &mut System,
    experiment: &Experiment,
    recorder: &mut Option<CsvRecorder<W>>,
    input: Option<&InputSignals>,
    observe: Option<Observer<'_>>,
) -> Result<RunSummary> {
    let clock = Instant::now();
    let segments = experiment.segments(system.can_vary_step(), system.context())?;
    let result = step_all(system, experiment, &segments, recorder, input, observe);
    if let Some(rec) = recorder.as_mut() {
        rec.flush()?;
    }
    let (steps, end_time, terminated) = result?;
    Ok(RunSummary {
        steps,
        end_time,
        terminated_by_fmu_at: terminated,
        rows_written: recorder.as_ref().map_or(0, CsvRecorder::rows),
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

/// What [`run_system_observed`] calls at each communication point.
pub type Observer<'a> = &'a mut dyn FnMut(f64, &System);

/// Steps `system` (already initialized) over `experiment` without recording,
/// calling `observe` with the system at the start and after every completed
/// step: how per-run metrics are computed without keeping a trace.
pub fn run_system_observed(
    system: &mut System,
    experiment: &Experiment,
    observe: Observer<'_>,
) -> Result<RunSummary> {
    let clock = Instant::now();
    let segments = experiment.segments(system.can_vary_step(), system.context())?;
    let mut none: Option<CsvRecorder<std::io::Sink>> = None;
    let (steps, end_time, terminated) = step_all(
        system,
        experiment,
        &segments,
        &mut none,
        None,
        Some(observe),
    )?;
    Ok(RunSummary {
        steps,
        end_time,
        terminated_by_fmu_at: terminated,
        rows_written: 0,
        wall_seconds: clock.elapsed().as_secs_f64(),
    })
}

fn step_all<W: Write>(
    system: &mut System,
    experiment: &Experiment,
    segments: &[Segment],
    recorder: &mut Option<CsvRecorder<W>>,
    input: Option<&InputSignals>,
    mut observe: Option<Observer<'_>>,
) -> Result<(u64, f64, Option<f64>)> {
    let start = experiment.start;
    let interval = experiment.output_interval;
    let mut next_output_index: u64 = 1;
    let eps = 1e-9 * experiment.step;
    if let Some(rec) = recorder.as_mut() {
        rec.record(start, system)?;
    }
    if let Some(observe) = observe.as_mut() {
        observe(start, system);
    }
    let mut steps = 0u64;
    let mut t_end = start;
    let mut recorded_at = start;
    let can_vary = input.is_some() && system.can_vary_step();
    for segment in segments {
        for k in 0..segment.count {
            let t = segment.point(k);
            let t1 = segment.point(k + 1);
            // The nominal step, so that FMUs caching per-step data see one value;
            // only the last step of a segment may be shorter.
            let h = if k + 1 < segment.count || (t1 - t - segment.step).abs() <= 1e-9 * segment.step
            {
                segment.step
            } else {
                t1 - t
            };
            // An input event inside the step, for FMUs that accept a changing step:
            // step to it first, as fmpy and fmusim do.
            let event = input
                .filter(|_| can_vary)
                .and_then(|i| i.event_within(t, t1));
            let pieces = match event {
                Some(e) => [(t, e - t, e), (e, t1 - e, t1)],
                None => [(t, h, t1), (t1, 0.0, t1)],
            };
            for &(t, h, t1) in &pieces[..if event.is_some() { 2 } else { 1 }] {
                if let Some(input) = input {
                    input.apply(system, t, true)?;
                }
                match system.step(t, h)? {
                    StepOutcome::Completed => {}
                    StepOutcome::Terminated { at } => {
                        if let Some(rec) = recorder.as_mut() {
                            rec.record(at, system)?;
                        }
                        return Ok((steps, at, Some(at)));
                    }
                }
                steps += 1;
                t_end = t1;
                if let Some(observe) = observe.as_mut() {
                    observe(t1, system);
                }
                if let Some(rec) = recorder.as_mut() {
                    match interval {
                        None => {
                            rec.record(t1, system)?;
                            recorded_at = t1;
                        }
                        Some(dt) => {
                            let due = start + next_output_index as f64 * dt;
                            if t1 + eps >= due {
                                rec.record(t1, system)?;
                                recorded_at = t1;
                                while start + next_output_index as f64 * dt <= t1 + eps {
                                    next_output_index += 1;
                                }
                            }
                        }
                    }
                }
            }
        }
    }
    // The stop time is always an output point.
    if let Some(rec) = recorder.as_mut() {
        if recorded_at != t_end {
            rec.record(t_end, system)?;
        }
    }
    Ok((steps, t_end, None))
}

/// Instantiates, initializes and runs `spec`, recording `variables` to `out`.
pub fn simulate_to<W: Write>(
    spec: &SystemSpec,
    experiment: &Experiment,
    variables: &[String],
    out: Option<W>,
) -> Result<RunSummary> {
    let mut system = System::instantiate(
        spec,
        experiment.start,
        Some(experiment.stop),
        experiment.tolerance,
    )?;
    system.initialize()?;
    let mut recorder = match out {
        Some(w) => Some(CsvRecorder::new(
            w,
            &system,
            variables,
            Some(header(&[], variables)),
            Vec::new(),
        )?),
        None => None,
    };
    let summary = run_system(&mut system, experiment, &mut recorder)?;
    system.terminate()?;
    Ok(summary)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segments_cover_the_interval_exactly() {
        let exp = Experiment {
            start: 0.0,
            stop: 10.0,
            step: 1e-4,
            ..Experiment::default()
        };
        let s = exp.segments(false, "t").unwrap();
        assert_eq!(s.len(), 1);
        assert_eq!(s[0].count, 100_000);
        assert_eq!(s[0].point(100_000), 10.0);
    }

    #[test]
    fn uneven_interval_needs_variable_step() {
        let exp = Experiment {
            start: 0.0,
            stop: 1.0,
            step: 0.3,
            ..Experiment::default()
        };
        assert!(exp.segments(false, "t").is_err());
        let exp = Experiment {
            variable_step: true,
            ..exp
        };
        let s = exp.segments(true, "t").unwrap();
        assert_eq!(s[0].count, 4);
        assert!((s[0].point(3) - 0.9).abs() < 1e-12);
        assert_eq!(s[0].point(4), 1.0);
        assert!(exp.segments(false, "t").is_err());
    }

    #[test]
    fn schedule_splits_into_segments() {
        let exp = Experiment {
            start: 0.0,
            stop: 2.0,
            step: 0.1,
            step_schedule: vec![(1.0, 0.01)],
            ..Experiment::default()
        };
        let s = exp.segments(true, "t").unwrap();
        assert_eq!(s.len(), 2);
        assert_eq!((s[0].count, s[1].count), (10, 100));
        assert_eq!(s[1].point(100), 2.0);
        let bad = Experiment {
            step_schedule: vec![(3.0, 0.01)],
            ..exp
        };
        assert!(bad.segments(true, "t").is_err());
    }

    #[test]
    fn a_schedule_stretch_that_is_not_whole_needs_variable_step() {
        let exp = Experiment {
            start: 0.0,
            stop: 1.0,
            step: 1e-4,
            step_schedule: vec![(0.5, 3e-5)],
            ..Experiment::default()
        };
        let e = exp.segments(true, "t").unwrap_err().to_string();
        assert!(
            e.contains("[0.5, 1] is not a whole number of steps of 0.00003"),
            "{e}"
        );
        let exp = Experiment {
            variable_step: true,
            ..exp
        };
        let s = exp.segments(true, "t").unwrap();
        assert_eq!(s[1].count, 16_667);
    }

    #[test]
    fn an_output_interval_must_be_a_whole_number_of_every_step() {
        let exp = Experiment {
            step: 1e-4,
            output_interval: Some(2.5e-4),
            ..Experiment::default()
        };
        assert_eq!(exp.uneven_output_interval(), Some((2.5e-4, 1e-4)));
        let e = exp.segments(false, "t").unwrap_err().to_string();
        assert!(
            e.contains(
                "output interval 0.00025 is not a whole number of communication steps of 0.0001"
            ),
            "{e}"
        );
        let scheduled = Experiment {
            output_interval: Some(1e-3),
            step_schedule: vec![(0.5, 3e-4)],
            ..exp.clone()
        };
        assert_eq!(scheduled.uneven_output_interval(), Some((1e-3, 3e-4)));
        let even = Experiment {
            output_interval: Some(1e-3),
            ..exp
        };
        assert_eq!(even.uneven_output_interval(), None);
        assert!(even.segments(false, "t").is_ok());
    }
}
