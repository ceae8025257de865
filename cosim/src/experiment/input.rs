//! Input signals from a CSV file, applied before every step as fmpy and fmusim do:
//! a continuous Real input is interpolated linearly between rows, every other
//! input holds the value of the last row at or before the time; where a time
//! appears twice (a jump), a step takes the value after it.

use std::path::Path;

use model_description::xml::parse_boolean;

use crate::error::{Error, Result};
use crate::fmi::{BaseType, Causality, Fmu, Variability, WireType};
use crate::master::System;

/// The input table of one instance.
#[derive(Clone, Debug, PartialEq)]
pub struct InputSignals {
    instance: usize,
    times: Vec<f64>,
    columns: Vec<Column>,
    /// Where an input jumps, increasing: a time given twice, and where a discrete
    /// input changes (fmpy's input events).
    events: Vec<f64>,
}

#[derive(Clone, Debug, PartialEq)]
struct Column {
    vr: u32,
    wire: WireType,
    continuous: bool,
    values: Vec<f64>,
}

/// `a` and `b` equal to a relative 1e-9 (Python's `math.isclose`, which fmpy uses).
fn close(a: f64, b: f64) -> bool {
    a == b || (a - b).abs() <= 1e-9 * a.abs().max(b.abs())
}

impl InputSignals {
    /// Reads `path`: a header `time,<input>,...` and one row per time, times not
    /// decreasing; values are numbers (Booleans also `true`/`false`). Every column
    /// names an input of `fmu`, the FMU of the system's instance `instance`.
    pub fn read(path: &Path, fmu: &Fmu, instance: usize) -> Result<InputSignals> {
        let context = path.display().to_string();
        let mut reader = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_path(path)
            .map_err(|e| Error::config(&context, format!("cannot read the input file: {e}")))?;
        let header = reader
            .headers()
            .map_err(|e| Error::config(&context, format!("cannot read the header: {e}")))?
            .clone();
        if header.get(0) != Some("time") {
            return Err(Error::config(&context, "the first column must be 'time'"));
        }
        let mut columns = Vec::new();
        let mut bases = Vec::new();
        for name in header.iter().skip(1) {
            let var = fmu.lookup(name, &context)?;
            if var.causality != Causality::Input {
                return Err(Error::config(
                    &context,
                    format!("'{name}' is not an input of {}", fmu.label()),
                ));
            }
            if var.base == BaseType::String {
                return Err(Error::config(
                    &context,
                    format!("'{name}' is a String input; the input file carries numbers"),
                ));
            }
            bases.push((name.to_owned(), var.base));
            columns.push(Column {
                vr: var.vr,
                wire: var.base.wire(),
                continuous: var.base == BaseType::Real
                    && var.variability == Variability::Continuous,
                values: Vec::new(),
            });
        }
        let mut times: Vec<f64> = Vec::new();
        for (k, record) in reader.records().enumerate() {
            let row = k + 2;
            let record = record.map_err(|e| Error::config(&context, format!("line {row}: {e}")))?;
            let number = |i: usize| -> Result<f64> {
                let text = record.get(i).unwrap_or_default();
                let bad = |what: &str| {
                    Error::config(&context, format!("line {row}: '{text}' is not {what}"))
                };
                if i == 0 {
                    return text
                        .parse::<f64>()
                        .ok()
                        .filter(|t| t.is_finite())
                        .ok_or_else(|| bad("a time"));
                }
                match bases.get(i - 1) {
                    Some((_, BaseType::Boolean)) => parse_boolean(text)
                        .map(|b| f64::from(u8::from(b)))
                        .ok_or_else(|| bad("a Boolean")),
                    Some((_, BaseType::Integer | BaseType::Enumeration)) => text
                        .parse::<i32>()
                        .map(f64::from)
                        .map_err(|_| bad("a 32-bit integer")),
                    _ => text.parse::<f64>().map_err(|_| bad("a number")),
                }
            };
            if record.len() != header.len() {
                return Err(Error::config(
                    &context,
                    format!(
                        "line {row}: {} values for {} columns",
                        record.len(),
                        header.len()
                    ),
                ));
            }
            let t = number(0)?;
            if times.last().is_some_and(|&last| t < last) {
                return Err(Error::config(
                    &context,
                    format!("line {row}: time {t} goes back"),
                ));
            }
            times.push(t);
            for (i, column) in columns.iter_mut().enumerate() {
                column.values.push(number(i + 1)?);
            }
        }
        if times.is_empty() {
            return Err(Error::config(&context, "the input file has no rows"));
        }
        let mut events: Vec<f64> = Vec::new();
        for i in 1..times.len() {
            let jump = times[i] == times[i - 1];
            let change = columns
                .iter()
                .any(|c| !c.continuous && c.values[i] != c.values[i - 1]);
            if jump || change {
                events.push(times[i]);
            }
        }
        events.dedup();
        Ok(InputSignals {
            instance,
            times,
            columns,
            events,
        })
    }

    /// The value of `column` at `time`; `after_event` takes the value after a jump.
    fn value(&self, column: &Column, time: f64, after_event: bool) -> f64 {
        let (t, v) = (&self.times, &column.values);
        let n = t.len();
        let first = v.first().copied().unwrap_or(f64::NAN);
        let last = v.last().copied().unwrap_or(f64::NAN);
        if n < 2 {
            return first;
        }
        let mut i0 = t.partition_point(|&x| x < time);
        if i0 == 0 {
            return first;
        }
        if i0 == n {
            return last;
        }
        if !column.continuous {
            let mut i = i0 - 1;
            if after_event {
                while i + 1 < n && (t[i + 1] < time || close(time, t[i + 1])) {
                    i += 1;
                }
            }
            return v[i];
        }
        if close(time, t[i0]) && i0 < n - 1 && close(t[i0], t[i0 + 1]) {
            if after_event {
                while i0 < n - 1 && close(t[i0], t[i0 + 1]) {
                    i0 += 1;
                }
            }
            return v[i0];
        }
        let (t0, t1) = (t[i0 - 1], t[i0]);
        let w0 = (t1 - time) / (t1 - t0);
        let w1 = 1.0 - w0;
        w0 * v[i0 - 1] + w1 * v[i0]
    }

    /// The first input event strictly inside (`t`, `t1`), apart from times equal to
    /// either end to a relative 1e-9.
    pub fn event_within(&self, t: f64, t1: f64) -> Option<f64> {
        self.events
            .iter()
            .copied()
            .find(|&e| e > t && !close(e, t))
            .filter(|&e| e < t1 && !close(e, t1))
    }

    /// Sets every input to its value at `time`.
    pub fn apply(&self, system: &mut System, time: f64, after_event: bool) -> Result<()> {
        for column in &self.columns {
            let value = self.value(column, time, after_event);
            let Some(instance) = system.instances_mut().get_mut(self.instance) else {
                return Ok(());
            };
            let vr = [column.vr];
            match column.wire {
                WireType::Real => instance.set_real(&vr, &[value])?,
                WireType::Integer => instance.set_integer(&vr, &[value as i32])?,
                WireType::Boolean => instance.set_boolean(&vr, &[i32::from(value != 0.0)])?,
                WireType::String => {}
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn signals(times: &[f64], values: &[f64], continuous: bool) -> (InputSignals, Column) {
        let column = Column {
            vr: 0,
            wire: WireType::Real,
            continuous,
            values: values.to_vec(),
        };
        let s = InputSignals {
            instance: 0,
            times: times.to_vec(),
            columns: vec![column.clone()],
            events: Vec::new(),
        };
        (s, column)
    }

    #[test]
    fn continuous_inputs_interpolate_and_jump() {
        let (s, c) = signals(&[0.0, 1.0, 1.0, 2.0], &[0.0, 1.0, 3.0, 5.0], true);
        assert_eq!(s.value(&c, -1.0, true), 0.0);
        assert_eq!(s.value(&c, 0.5, true), 0.5);
        assert_eq!(s.value(&c, 1.0, false), 1.0);
        assert_eq!(s.value(&c, 1.0, true), 3.0);
        assert_eq!(s.value(&c, 1.5, true), 4.0);
        assert_eq!(s.value(&c, 9.0, true), 5.0);
    }

    #[test]
    fn discrete_inputs_hold_the_last_row() {
        let (s, c) = signals(&[0.0, 1.0, 2.0], &[1.0, 2.0, 3.0], false);
        assert_eq!(s.value(&c, 0.5, true), 1.0);
        assert_eq!(s.value(&c, 1.0, true), 2.0);
        assert_eq!(s.value(&c, 1.0, false), 1.0);
        assert_eq!(s.value(&c, 1.999, true), 2.0);
    }

    #[test]
    fn events_inside_a_step_are_found() {
        let (mut s, _) = signals(&[0.0, 0.3, 1.0, 1.0], &[0.0, 1.0, 1.0, 2.0], true);
        s.events = vec![0.3, 1.0];
        assert_eq!(s.event_within(0.25, 0.35), Some(0.3));
        assert_eq!(s.event_within(0.3, 0.35), None);
        assert_eq!(s.event_within(0.2, 0.3), None);
        assert_eq!(s.event_within(0.35, 1.5), Some(1.0));
    }
}
