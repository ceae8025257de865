//! The detection threshold of Eq. (3) with a floor:
//! `threshold(t) = max(tolerance(t), margin · y_max(t), floor)`.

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

/// Everything the threshold depends on.
#[derive(Clone, Debug, PartialEq)]
pub struct Threshold {
    /// |disturbance_amplitude|.
    pub amplitude: f64,
    /// disturbance_time.
    pub t_d: f64,
    /// Pole of Bd(s) = s/(s + a).
    pub bd_pole: f64,
    pub margin: f64,
    pub floor: f64,
    pub y_max: YMax,
}

impl Threshold {
    /// Step response of Bd(s) = s/(s + a) to the expected disturbance:
    /// `|A| exp(-a (t - t_d))` from t_d on, 0 before.
    pub fn tolerance(&self, t: f64) -> f64 {
        if t >= self.t_d {
            self.amplitude * (-self.bd_pole * (t - self.t_d)).exp()
        } else {
            0.0
        }
    }

    /// The worst-case fault-free output bound at `t` (margin not applied).
    pub fn y_max(&self, t: f64) -> f64 {
        match &self.y_max {
            YMax::None => 0.0,
            YMax::Computed(env) => self.amplitude * env.bound_at(t - self.t_d),
            YMax::Tabulated(table) => table.at(t),
        }
    }

    /// `max(tolerance(t), margin · y_max(t), floor)`.
    pub fn at(&self, t: f64) -> f64 {
        let y = if self.margin > 0.0 {
            self.margin * self.y_max(t)
        } else {
            0.0
        };
        self.tolerance(t).max(y).max(self.floor)
    }
}
