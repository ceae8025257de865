//! The detection threshold of Eq. (3) with a floor:
//! `threshold(t) = max(tolerance(t), margin · y_max(t), floor)`.

use beam::paper::tolerance_curve;
use std::cell::Cell;
use std::path::Path;
use std::sync::Arc;

use crate::envelope::Envelope;

/// Name of the tabulated threshold inside the FMU's `resources/` folder.
pub const TABLE_FILE: &str = "threshold.csv";

/// A user-supplied y_max(t): linear interpolation of `(time, value)` rows, 0
/// outside their time range.
#[derive(Clone, Debug, PartialEq)]
pub struct Table {
    time: Vec<f64>,
    value: Vec<f64>,
}

impl Table {
    /// Parses CSV text: two columns `time,threshold` (absolute simulation time, s;
    /// threshold, m). An optional first row of column names and `#` comment lines
    /// are skipped. Times must increase strictly; values must be finite and >= 0.
    pub fn parse(text: &str, origin: &str) -> Result<Self, String> {
        let mut reader = csv::ReaderBuilder::new()
            .has_headers(false)
            .comment(Some(b'#'))
            .trim(csv::Trim::All)
            .flexible(true)
            .from_reader(text.as_bytes());
        let mut time = Vec::new();
        let mut value = Vec::new();
        for (index, record) in reader.records().enumerate() {
            let record = record.map_err(|e| format!("threshold table {origin}: {e}"))?;
            let line = record
                .position()
                .map(|p| p.line())
                .unwrap_or(index as u64 + 1);
            let fields: Vec<&str> = record.iter().collect();
            if fields.iter().all(|f| f.is_empty()) {
                continue;
            }
            let parsed: Vec<Option<f64>> = fields.iter().map(|f| f.parse::<f64>().ok()).collect();
            if index == 0 && parsed.iter().all(Option::is_none) {
                continue; // column names
            }
            let (t, v) = match parsed.as_slice() {
                [Some(t), Some(v)] => (*t, *v),
                _ => {
                    return Err(format!(
                        "threshold table {origin}, line {line}: expected two numbers \
                         \"time,threshold\", found \"{}\"",
                        fields.join(",")
                    ))
                }
            };
            if !t.is_finite() || !v.is_finite() || v < 0.0 {
                return Err(format!(
                    "threshold table {origin}, line {line}: time {t} and threshold {v} must \
                     be finite and the threshold not negative"
                ));
            }
            if let Some(&prev) = time.last() {
                if t <= prev {
                    return Err(format!(
                        "threshold table {origin}, line {line}: time {t} does not increase \
                         (previous {prev})"
                    ));
                }
            }
            time.push(t);
            value.push(v);
        }
        if time.len() < 2 {
            return Err(format!(
                "threshold table {origin}: needs at least two rows, found {}",
                time.len()
            ));
        }
        Ok(Table { time, value })
    }

    /// Reads and parses a CSV file.
    pub fn load(path: &Path) -> Result<Self, String> {
        let origin = path.display().to_string();
        let text = std::fs::read_to_string(path)
            .map_err(|e| format!("threshold table {origin}: cannot read it: {e}"))?;
        Self::parse(&text, &origin)
    }

    /// The interpolated value at `t`; 0 outside the table's time range.
    pub fn at(&self, t: f64) -> f64 {
        let (first, last) = match (self.time.first(), self.time.last()) {
            (Some(&a), Some(&b)) => (a, b),
            _ => return 0.0,
        };
        if !(t >= first && t <= last) {
            return 0.0;
        }
        let i = self.time.partition_point(|&x| x <= t);
        if i >= self.time.len() {
            return self.value.last().copied().unwrap_or(0.0);
        }
        let (t0, t1) = (self.time[i - 1], self.time[i]);
        let (v0, v1) = (self.value[i - 1], self.value[i]);
        v0 + (v1 - v0) * (t - t0) / (t1 - t0)
    }
}

/// Where y_max(t) comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum YMax {
    /// No envelope term (margin 0).
    None,
    /// Computed envelope for a unit step, scaled by |amplitude| and shifted to t_d.
    Computed(Arc<Envelope>),
    /// User table in absolute time.
    Tabulated(Arc<Table>),
}

/// Everything the threshold depends on; built by [`Threshold::new`], which
/// derives the time the exponential is no longer needed.
#[derive(Clone, Debug)]
pub struct Threshold {
    /// |disturbance_amplitude|.
    amplitude: f64,
    /// disturbance_time.
    t_d: f64,
    /// Pole of Bd(s) = s/(s + a).
    bd_pole: f64,
    margin: f64,
    floor: f64,
    pub y_max: YMax,
    /// From this time on `tolerance(t) <= floor`, so [`Threshold::at`] skips the
    /// exponential (see [`tolerance_end`]).
    tolerance_end: f64,
    /// `(lo, hi, bound)` of the last envelope lookup: `bound` holds for every
    /// `tau` in `[lo, hi]` ([`Envelope::bound_with_range`]), ten communication
    /// points per grid interval at the defaults.
    bound_memo: Cell<(f64, f64, f64)>,
    /// `(lo, hi, threshold)` of the last [`Threshold::at`]: the value for every
    /// `t` in `[lo, hi]`, the span from that call's `t` over which the threshold
    /// certainly stays the same ([`Threshold::constant_until`]); at least that
    /// `t` itself, which the outputs and the step of one communication point
    /// both ask for.
    value_memo: Cell<(f64, f64, f64)>,
}

/// The largest float below a positive finite `x` (`x` itself otherwise).
fn below(x: f64) -> f64 {
    if x > 0.0 && x.is_finite() {
        f64::from_bits(x.to_bits() - 1)
    } else {
        x
    }
}

/// The first time from which `|A| exp(-a (t - t_d)) <= floor` for sure: the exact
/// crossing plus a slack worth a relative 1e-6 of the exponential, far above its
/// rounding; checked once by evaluating the tolerance there. Infinite (never
/// skip) without a floor or when the check fails.
fn tolerance_end(th: &Threshold) -> f64 {
    let (a, floor) = (th.bd_pole, th.floor);
    if !(floor > 0.0 && a > 0.0 && a.is_finite()) {
        return f64::INFINITY;
    }
    if th.amplitude <= floor {
        // exp(..) <= 1 there, so the product cannot exceed the amplitude.
        return th.t_d;
    }
    let end = th.t_d + ((th.amplitude / floor).ln() + 1e-6) / a;
    if end.is_finite() && th.tolerance(end) <= floor {
        end
    } else {
        f64::INFINITY
    }
}

impl Threshold {
    /// `max(tolerance, margin · y_max, floor)` for the disturbance `amplitude`
    /// at `t_d` and the Bd pole `bd_pole`.
    pub fn new(
        amplitude: f64,
        t_d: f64,
        bd_pole: f64,
        margin: f64,
        floor: f64,
        y_max: YMax,
    ) -> Self {
        let mut th = Threshold {
            amplitude,
            t_d,
            bd_pole,
            margin,
            floor,
            y_max,
            tolerance_end: f64::INFINITY,
            bound_memo: Cell::new((f64::NAN, f64::NAN, 0.0)),
            value_memo: Cell::new((f64::NAN, f64::NAN, 0.0)),
        };
        th.tolerance_end = tolerance_end(&th);
        th
    }

    /// Step response of Bd(s) = s/(s + a) to the expected disturbance:
    /// `|A| exp(-a (t - t_d))` from t_d on, 0 before.
    pub fn tolerance(&self, t: f64) -> f64 {
        if t >= self.t_d {
            tolerance_curve(self.amplitude, self.bd_pole, self.t_d, t)
        } else {
            0.0
        }
    }

    /// The worst-case fault-free output bound at `t` (margin not applied).
    pub fn y_max(&self, t: f64) -> f64 {
        match &self.y_max {
            YMax::None => 0.0,
            YMax::Computed(env) => self.amplitude * self.bound(env, t - self.t_d),
            YMax::Tabulated(table) => table.at(t),
        }
    }

    /// `env.bound_at(tau)`, from the memo when `tau` is in its range.
    fn bound(&self, env: &Envelope, tau: f64) -> f64 {
        let (lo, hi, b) = self.bound_memo.get();
        if lo <= tau && tau <= hi {
            return b;
        }
        let (b, lo, hi) = env.bound_with_range(tau);
        self.bound_memo.set((lo, hi, b));
        b
    }

    /// `max(tolerance(t), margin · y_max(t), floor)`, from the memo when `t` is
    /// in its span.
    #[inline]
    pub fn at(&self, t: f64) -> f64 {
        let (lo, hi, v) = self.value_memo.get();
        if lo <= t && t <= hi {
            return v;
        }
        let v = self.compute(t);
        self.value_memo.set((t, self.constant_until(t), v));
        v
    }

    /// The last time up to which the threshold certainly keeps its value at `t`:
    /// from `tolerance_end` on only the y_max term can change it, and a computed
    /// envelope's bound holds over the range its memo just recorded for
    /// `t - t_d`. As `t' - t_d` rounds monotonically in `t'`, every `t'` from `t`
    /// to the returned end falls in that range. `t` itself otherwise.
    fn constant_until(&self, t: f64) -> f64 {
        if t.is_nan() || t < self.tolerance_end {
            return t;
        }
        let bound_end = match &self.y_max {
            _ if self.margin <= 0.0 => return f64::INFINITY,
            YMax::None => return f64::INFINITY,
            YMax::Tabulated(_) => return t,
            YMax::Computed(_) => self.bound_memo.get().1,
        };
        let mut end = bound_end + self.t_d;
        // The sum may round up past the range's end: step down until it is in.
        for _ in 0..4 {
            if end - self.t_d <= bound_end {
                return end.max(t);
            }
            end = below(end);
        }
        t
    }

    /// [`Threshold::at`] without the memo.
    fn compute(&self, t: f64) -> f64 {
        let y = if self.margin > 0.0 {
            self.margin * self.y_max(t)
        } else {
            0.0
        };
        if t >= self.tolerance_end {
            // tolerance(t) <= floor: the same maximum without the exponential.
            y.max(self.floor)
        } else {
            self.tolerance(t).max(y).max(self.floor)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Eq. (3) with the floor, term by term, exponential always evaluated.
    fn brute(th: &Threshold, t: f64) -> f64 {
        let y = if th.margin > 0.0 {
            th.margin * th.y_max(t)
        } else {
            0.0
        };
        th.tolerance(t).max(y).max(th.floor)
    }

    #[test]
    fn skipping_the_exponential_changes_no_threshold() {
        let table = Arc::new(Table::parse("0,0\n2,3e-4\n8,1e-4\n", "test").unwrap());
        // (amplitude, t_d, a, floor): floors below, at and above the amplitude.
        for (amplitude, t_d, a, floor) in [
            (1e-3, 1.0, 2.5, 5e-4),
            (1e-3, 1.0, 2.5, 1e-3),
            (1e-3, 1.0, 2.5, 2e-3),
            (2.0, 0.5, 400.0, 1e-9),
            (1e-3, 1.0, 2.5, 0.0),
        ] {
            let th = Threshold::new(
                amplitude,
                t_d,
                a,
                1.2,
                floor,
                YMax::Tabulated(table.clone()),
            );
            let end = th.tolerance_end;
            if floor > 0.0 {
                assert!(end.is_finite(), "{amplitude} {a} {floor}");
            }
            // A fine grid, and every representable time next to the switch.
            let mut times: Vec<f64> = (0..=100_000).map(|k| k as f64 * 1e-4).collect();
            if end.is_finite() {
                let mut t = end;
                for _ in 0..64 {
                    t = t.next_down();
                }
                for _ in 0..128 {
                    times.push(t);
                    t = t.next_up();
                }
            }
            for t in times {
                assert_eq!(
                    th.at(t).to_bits(),
                    brute(&th, t).to_bits(),
                    "t = {t}, {th:?}"
                );
            }
        }
    }
}
