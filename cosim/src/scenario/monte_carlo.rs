//! The Monte Carlo part of a scenario: `[monte_carlo]` (runs, seed, the
//! distributions of start values) and the per-run `[[metric]]`s.
//!
//! Draws of Monte Carlo run `m` come from a ChaCha8 stream seeded with `seed`
//! and numbered `m`, variables in sorted key order: they depend on `(seed, m)`
//! alone, so any subset of runs computed anywhere gives the same numbers.

use std::collections::BTreeMap;
use std::ops::Range;

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::Deserialize;
use toml::Spanned;

use super::{toml_value, Ctx};
use crate::error::Result;
use crate::experiment::Experiment;
use crate::fmi::{BaseType, Causality, VarInfo};
use crate::master::{settable, split_name, SystemSpec, Value};

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileMonteCarlo {
    runs: Spanned<u64>,
    #[serde(default)]
    seed: u64,
    #[serde(default)]
    vary: BTreeMap<Spanned<String>, Spanned<FileDistribution>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct FileDistribution {
    dist: Spanned<String>,
    #[serde(default)]
    lo: Option<Spanned<f64>>,
    #[serde(default)]
    hi: Option<Spanned<f64>>,
    #[serde(default)]
    mean: Option<Spanned<f64>>,
    #[serde(default)]
    sd: Option<Spanned<f64>>,
    #[serde(default)]
    values: Option<Spanned<Vec<Spanned<toml::Value>>>>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub(super) struct FileMetric {
    name: Spanned<String>,
    kind: Spanned<String>,
    signal: Spanned<String>,
    #[serde(default)]
    from: Option<Spanned<f64>>,
    #[serde(default)]
    to: Option<Spanned<f64>>,
    #[serde(default)]
    after: Option<Spanned<f64>>,
    #[serde(default)]
    band: Option<Spanned<f64>>,
    #[serde(default)]
    target: Option<f64>,
    #[serde(default)]
    interval: Option<Spanned<f64>>,
}

/// A distribution of a start value.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the fields are the parameters each variant names
pub enum Distribution {
    /// Uniform on `[lo, hi)`.
    Uniform { lo: f64, hi: f64 },
    /// `exp` of a uniform on `[ln lo, ln hi)`, `0 < lo`.
    LogUniform { lo: f64, hi: f64 },
    /// Normal, redrawn until inside `[lo, hi]`.
    Normal {
        mean: f64,
        sd: f64,
        lo: f64,
        hi: f64,
    },
    /// One of the values, each equally likely.
    Choice(Vec<Value>),
}

/// Redraws of a truncated normal before the run fails: the truncation keeps
/// almost none of the distribution.
const MAX_REDRAWS: usize = 10_000;

impl Distribution {
    fn draw(&self, rng: &mut ChaCha8Rng) -> std::result::Result<Value, String> {
        match self {
            Distribution::Uniform { lo, hi } => Ok(Value::Real(lo + (hi - lo) * unit(rng))),
            Distribution::LogUniform { lo, hi } => {
                let (a, b) = (lo.ln(), hi.ln());
                Ok(Value::Real((a + (b - a) * unit(rng)).exp()))
            }
            Distribution::Normal { mean, sd, lo, hi } => {
                for _ in 0..MAX_REDRAWS {
                    // Box-Muller; 1 - u keeps the logarithm finite.
                    let (u, v) = (1.0 - unit(rng), unit(rng));
                    let z = (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos();
                    let x = mean + sd * z;
                    if (*lo..=*hi).contains(&x) {
                        return Ok(Value::Real(x));
                    }
                }
                Err(format!(
                    "normal(mean {mean}, sd {sd}) truncated to [{lo}, {hi}]: no draw inside after {MAX_REDRAWS} tries"
                ))
            }
            Distribution::Choice(values) => {
                let k = rng.random_range(0..values.len());
                Ok(values[k].clone())
            }
        }
    }
}

/// A uniform number in `[0, 1)` with 53 random bits.
fn unit(rng: &mut ChaCha8Rng) -> f64 {
    (rng.random::<u64>() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
}

/// What a metric computes from one signal of one run.
#[derive(Clone, Debug, PartialEq)]
#[allow(missing_docs)] // the fields are the `[[metric]]` keys of the same name
pub enum MetricKind {
    /// The value at the stop time.
    Final,
    /// Largest value at the communication points in the window.
    Max,
    /// Smallest value at the communication points in the window.
    Min,
    /// The first communication point in the window where the signal is true.
    FirstTrue,
    /// Time from `after` to the first communication point from which
    /// `|signal - target| <= band` holds up to the window's end.
    SettlingTime { after: f64, band: f64, target: f64 },
    /// `sum |x(t_j)| * interval` over `t_j = from + j * interval` in the window.
    Norm1 { interval: f64 },
    /// `sqrt(sum x(t_j)^2 * interval)` over the same points.
    Norm2 { interval: f64 },
    /// `|x(t_j)|` at `t_j = from + j * interval`, of which the study keeps the
    /// largest over runs: not a column of `runs.csv`.
    Envelope { interval: f64 },
}

/// A metric declared by `[[metric]]`.
#[derive(Clone, Debug, PartialEq)]
pub struct Metric {
    /// Its column in `runs.csv`.
    pub name: String,
    /// `instance.variable`.
    pub signal: String,
    /// What it computes.
    pub kind: MetricKind,
    /// The time window, inside the experiment.
    pub from: f64,
    /// End of the window.
    pub to: f64,
}

impl Metric {
    /// Whether it is a column of `runs.csv` (every kind but the envelope).
    pub fn is_scalar(&self) -> bool {
        !matches!(self.kind, MetricKind::Envelope { .. })
    }

    /// The sample times of a sampled kind (norms, envelope), `from` included,
    /// up to `to`.
    pub fn sample_times(&self) -> Vec<f64> {
        let interval = match self.kind {
            MetricKind::Norm1 { interval }
            | MetricKind::Norm2 { interval }
            | MetricKind::Envelope { interval } => interval,
            _ => return Vec::new(),
        };
        let eps = 1e-9 * interval;
        (0u64..)
            .map(|j| self.from + j as f64 * interval)
            .take_while(|&t| t <= self.to + eps)
            .collect()
    }
}

/// `[monte_carlo]` and the metrics of a scenario.
#[derive(Clone, Debug, PartialEq)]
pub struct MonteCarlo {
    /// Monte Carlo runs per point of the sweep.
    pub runs: u64,
    /// The seed of every run's stream.
    pub seed: u64,
    /// `(instance.variable, distribution)`, sorted by name: the order of the draws.
    pub vary: Vec<(String, Distribution)>,
    /// The metrics, in file order.
    pub metrics: Vec<Metric>,
    /// SHA-256 of the scenario file's text: the identity shards of one study share.
    pub source_sha256: String,
}

/// At most this many runs in all (sweep points times Monte Carlo runs), so that
/// run numbers fit every index type on the way.
pub const MAX_RUNS: u64 = 1 << 40;

impl MonteCarlo {
    /// The draws of Monte Carlo run `m`, in `vary` order.
    pub fn draws(&self, m: u64) -> std::result::Result<Vec<(String, Value)>, String> {
        let mut rng = ChaCha8Rng::seed_from_u64(self.seed);
        rng.set_stream(m);
        self.vary
            .iter()
            .map(|(name, d)| d.draw(&mut rng).map(|v| (name.clone(), v)))
            .collect()
    }
}

impl Ctx<'_> {
    /// `[monte_carlo]` and `[[metric]]`, checked against the system and experiment.
    pub(super) fn monte_carlo(
        &self,
        spec: &SystemSpec,
        experiment: &Experiment,
        file: Option<&Spanned<FileMonteCarlo>>,
        metrics: &[FileMetric],
        grid_points: u64,
    ) -> Result<Option<MonteCarlo>> {
        let Some(file) = file else {
            if let Some(m) = metrics.first() {
                return Err(self.err(
                    m.name.span(),
                    "[[metric]] needs a [monte_carlo] table (runs = 1 for one run per sweep point)",
                ));
            }
            return Ok(None);
        };
        let mc = file.get_ref();
        let runs = *mc.runs.get_ref();
        if runs == 0 || runs.checked_mul(grid_points).is_none_or(|n| n > MAX_RUNS) {
            return Err(self.err(
                mc.runs.span(),
                format!(
                    "[monte_carlo] runs: {runs} runs per sweep point ({grid_points} point(s)) must be at least 1 and at most {MAX_RUNS} in all"
                ),
            ));
        }
        let mut vary = Vec::new();
        for (key, d) in &mc.vary {
            vary.push((key.get_ref().clone(), self.distribution(spec, key, d)?));
        }
        let mut out = Vec::new();
        for m in metrics {
            let metric = self.metric(spec, experiment, m)?;
            if out.iter().any(|o: &Metric| o.name == metric.name) {
                return Err(self.err(
                    m.name.span(),
                    format!("[[metric]] name '{}' is used twice", metric.name),
                ));
            }
            out.push(metric);
        }
        Ok(Some(MonteCarlo {
            runs,
            seed: mc.seed,
            vary,
            metrics: out,
            source_sha256: crate::shards::sha256_hex(self.text.as_bytes()),
        }))
    }

    fn distribution(
        &self,
        spec: &SystemSpec,
        key: &Spanned<String>,
        d: &Spanned<FileDistribution>,
    ) -> Result<Distribution> {
        let field = format!("[monte_carlo.vary] '{}'", key.get_ref());
        let info = self.varied(spec, key, &field)?;
        let f = d.get_ref();
        let kind = self.distribution_kind(&field, d)?;
        if kind != "choice" && info.base != BaseType::Real {
            return Err(self.err(
                f.dist.span(),
                format!(
                    "{field}: dist: a {kind} distribution needs a Real variable, and '{}' is {} (use dist = \"choice\")",
                    info.name,
                    info.base.name()
                ),
            ));
        }
        let value =
            |x: &Option<Spanned<f64>>, default: f64| x.as_ref().map_or(default, |s| *s.get_ref());
        let (lo, hi) = self.bounds(&field, f)?;
        match kind {
            "uniform" => {
                self.inside_declared(&field, &info, d, lo, hi)?;
                Ok(Distribution::Uniform { lo, hi })
            }
            "log_uniform" => {
                if lo <= 0.0 {
                    let span = f.lo.as_ref().map_or(d.span(), Spanned::span);
                    return Err(self.err(
                        span,
                        format!("{field}: lo: a log-uniform distribution needs 0 < lo, got {lo}"),
                    ));
                }
                self.inside_declared(&field, &info, d, lo, hi)?;
                Ok(Distribution::LogUniform { lo, hi })
            }
            "normal" => {
                let sd = value(&f.sd, 0.0);
                if sd <= 0.0 {
                    let span = f.sd.as_ref().map_or(d.span(), Spanned::span);
                    return Err(self.err(span, format!("{field}: sd: must be positive, got {sd}")));
                }
                self.inside_declared(&field, &info, d, lo, hi)?;
                Ok(Distribution::Normal {
                    mean: value(&f.mean, 0.0),
                    sd,
                    lo,
                    hi,
                })
            }
            _ => self.choice(&field, &info, d),
        }
    }

    /// The variable a `[monte_carlo.vary]` key names: a parameter or an input
    /// the master may set.
    fn varied(&self, spec: &SystemSpec, key: &Spanned<String>, field: &str) -> Result<VarInfo> {
        let name = key.get_ref();
        if split_name(name).is_none() {
            return Err(self.err(
                key.span(),
                format!("{field}: not of the form instance.variable"),
            ));
        }
        let info = spec
            .resolve(name, "[monte_carlo.vary]")
            .map(|(_, v)| v)
            .map_err(|e| self.err(key.span(), super::strip_context(&e, &spec.context)))?;
        settable(&info).map_err(|m| self.err(key.span(), format!("{field}: {m}")))?;
        if !matches!(info.causality, Causality::Parameter | Causality::Input) {
            return Err(self.err(
                key.span(),
                format!(
                    "{field}: a distribution needs a parameter or an input, and '{}' is {}",
                    info.name,
                    causality_name(info.causality)
                ),
            ));
        }
        Ok(info)
    }

    /// The distribution's `dist`, its fields checked: each it needs given, none
    /// it does not take.
    fn distribution_kind<'d>(
        &self,
        field: &str,
        d: &'d Spanned<FileDistribution>,
    ) -> Result<&'d str> {
        let f = d.get_ref();
        let kind = f.dist.get_ref().as_str();
        let given: [(&str, Option<Range<usize>>); 5] = [
            ("lo", f.lo.as_ref().map(Spanned::span)),
            ("hi", f.hi.as_ref().map(Spanned::span)),
            ("mean", f.mean.as_ref().map(Spanned::span)),
            ("sd", f.sd.as_ref().map(Spanned::span)),
            ("values", f.values.as_ref().map(Spanned::span)),
        ];
        let (needed, optional): (&[&str], &[&str]) = match kind {
            "uniform" | "log_uniform" => (&["lo", "hi"], &[]),
            "normal" => (&["mean", "sd"], &["lo", "hi"]),
            "choice" => (&["values"], &[]),
            other => {
                return Err(self.err(
                    f.dist.span(),
                    format!(
                        "{field}: dist: unknown distribution '{other}' (uniform, log_uniform, normal, choice)"
                    ),
                ))
            }
        };
        for (key_name, span) in &given {
            if let Some(span) = span {
                if !needed.contains(key_name) && !optional.contains(key_name) {
                    return Err(self.err(
                        span.clone(),
                        format!("{field}: {key_name}: not a field of dist = \"{kind}\""),
                    ));
                }
            } else if needed.contains(key_name) {
                return Err(self.err(
                    d.span(),
                    format!("{field}: dist = \"{kind}\" needs the field {key_name}"),
                ));
            }
        }
        Ok(kind)
    }

    /// `lo` and `hi` (infinite where not given), every number given finite.
    fn bounds(&self, field: &str, f: &FileDistribution) -> Result<(f64, f64)> {
        for (x, what) in [
            (&f.lo, "lo"),
            (&f.hi, "hi"),
            (&f.mean, "mean"),
            (&f.sd, "sd"),
        ] {
            if let Some(s) = x.as_ref().filter(|s| !s.get_ref().is_finite()) {
                return Err(self.err(
                    s.span(),
                    format!("{field}: {what}: must be a finite number"),
                ));
            }
        }
        let lo = f.lo.as_ref().map_or(f64::NEG_INFINITY, |s| *s.get_ref());
        let hi = f.hi.as_ref().map_or(f64::INFINITY, |s| *s.get_ref());
        if let (Some(_), Some(h)) = (&f.lo, &f.hi) {
            if lo >= hi {
                return Err(self.err(
                    h.span(),
                    format!("{field}: hi: the bounds [{lo}, {hi}] are reversed or empty (lo < hi)"),
                ));
            }
        }
        Ok((lo, hi))
    }

    /// The draws must stay in the variable's declared range, which the FMU
    /// enforces at initialization: the distribution's support inside it.
    fn inside_declared(
        &self,
        field: &str,
        info: &VarInfo,
        d: &Spanned<FileDistribution>,
        lo: f64,
        hi: f64,
    ) -> Result<()> {
        let (vlo, vhi) = (
            info.min.unwrap_or(f64::NEG_INFINITY),
            info.max.unwrap_or(f64::INFINITY),
        );
        if lo < vlo || hi > vhi {
            let range = info.range_text().unwrap_or_default();
            return Err(self.err(
                d.span(),
                format!(
                    "{field}: draws in [{lo}, {hi}], outside the range {range} that '{}' declares (give lo and hi inside it)",
                    info.name
                ),
            ));
        }
        Ok(())
    }

    /// `dist = "choice"`: each of its values fits the variable.
    fn choice(
        &self,
        field: &str,
        info: &VarInfo,
        d: &Spanned<FileDistribution>,
    ) -> Result<Distribution> {
        let Some(values) = &d.get_ref().values else {
            return Err(self.err(d.span(), format!("{field}: needs values")));
        };
        if values.get_ref().is_empty() {
            return Err(self.err(values.span(), format!("{field}: values: empty")));
        }
        let mut list = Vec::new();
        for v in values.get_ref() {
            let x = toml_value(v.get_ref())
                .and_then(|x| x.coerce(info))
                .map_err(|m| self.err(v.span(), format!("{field}: values: {m}")))?;
            list.push(x);
        }
        Ok(Distribution::Choice(list))
    }

    fn metric(&self, spec: &SystemSpec, experiment: &Experiment, m: &FileMetric) -> Result<Metric> {
        let name = m.name.get_ref().clone();
        let field = format!("[[metric]] '{name}'");
        if name.is_empty() || name == "run" || name == "error" || name.contains(',') {
            return Err(self.err(
                m.name.span(),
                format!("{field}: name: must be non-empty, without ',', and not 'run' or 'error'"),
            ));
        }
        let signal = m.signal.get_ref().clone();
        let (_, info) = spec.resolve(&signal, "[[metric]] signal").map_err(|e| {
            self.err(
                m.signal.span(),
                format!(
                    "{field}: signal: {}",
                    super::strip_context(&e, &spec.context)
                ),
            )
        })?;
        if info.base == BaseType::String {
            return Err(self.err(
                m.signal.span(),
                format!("{field}: signal: '{signal}' is a String, not a number or a Boolean"),
            ));
        }
        let (from, to) = self.metric_window(&field, experiment, m)?;
        let kind = self.metric_kind(&field, m, from, to)?;
        Ok(Metric {
            name,
            signal,
            kind,
            from,
            to,
        })
    }

    /// A metric's window `[from, to]`, inside the experiment and not empty.
    fn metric_window(
        &self,
        field: &str,
        experiment: &Experiment,
        m: &FileMetric,
    ) -> Result<(f64, f64)> {
        let (start, stop) = (experiment.start, experiment.stop);
        let from = m.from.as_ref().map_or(start, |s| *s.get_ref());
        let to = m.to.as_ref().map_or(stop, |s| *s.get_ref());
        let outside = |x: &Spanned<f64>, what: &str| {
            self.err(
                x.span(),
                format!(
                    "{field}: {what}: {} lies outside the experiment [{start}, {stop}]",
                    x.get_ref()
                ),
            )
        };
        for (x, what) in [(&m.from, "from"), (&m.to, "to")] {
            if let Some(x) = x {
                if !(start..=stop).contains(x.get_ref()) {
                    return Err(outside(x, what));
                }
            }
        }
        if from >= to {
            let span =
                m.to.as_ref()
                    .or(m.from.as_ref())
                    .map_or(m.name.span(), Spanned::span);
            return Err(self.err(
                span,
                format!("{field}: the window [{from}, {to}] is reversed or empty (from < to)"),
            ));
        }
        Ok((from, to))
    }

    /// A metric's kind with its fields: each it needs given and valid, none it
    /// does not take.
    fn metric_kind(&self, field: &str, m: &FileMetric, from: f64, to: f64) -> Result<MetricKind> {
        let kind_text = m.kind.get_ref().as_str();
        let positive = |x: &Option<Spanned<f64>>, what: &str| -> Result<f64> {
            match x {
                None => Err(self.err(
                    m.kind.span(),
                    format!("{field}: kind = \"{kind_text}\" needs the field {what}"),
                )),
                Some(s) if !(s.get_ref().is_finite() && *s.get_ref() > 0.0) => Err(self.err(
                    s.span(),
                    format!(
                        "{field}: {what}: must be a positive number, got {}",
                        s.get_ref()
                    ),
                )),
                Some(s) => Ok(*s.get_ref()),
            }
        };
        let kind = match kind_text {
            "final" => MetricKind::Final,
            "max" => MetricKind::Max,
            "min" => MetricKind::Min,
            "first_true" => MetricKind::FirstTrue,
            "settling_time" => {
                let after = match &m.after {
                    None => {
                        return Err(self.err(
                            m.kind.span(),
                            format!("{field}: kind = \"settling_time\" needs the field after"),
                        ))
                    }
                    Some(a) if !(from..to).contains(a.get_ref()) => {
                        return Err(self.err(
                            a.span(),
                            format!(
                                "{field}: after: {} lies outside the window [{from}, {to})",
                                a.get_ref()
                            ),
                        ))
                    }
                    Some(a) => *a.get_ref(),
                };
                MetricKind::SettlingTime {
                    after,
                    band: positive(&m.band, "band")?,
                    target: m.target.unwrap_or(0.0),
                }
            }
            "norm1" => MetricKind::Norm1 {
                interval: positive(&m.interval, "interval")?,
            },
            "norm2" => MetricKind::Norm2 {
                interval: positive(&m.interval, "interval")?,
            },
            "envelope" => MetricKind::Envelope {
                interval: positive(&m.interval, "interval")?,
            },
            other => {
                return Err(self.err(
                    m.kind.span(),
                    format!(
                        "{field}: kind: unknown metric '{other}' (final, max, min, first_true, settling_time, norm1, norm2, envelope)"
                    ),
                ))
            }
        };
        let used: [(&str, bool); 4] = [
            ("after", m.after.is_some()),
            ("band", m.band.is_some()),
            ("target", m.target.is_some()),
            ("interval", m.interval.is_some()),
        ];
        let allowed: &[&str] = match kind {
            MetricKind::SettlingTime { .. } => &["after", "band", "target"],
            MetricKind::Norm1 { .. } | MetricKind::Norm2 { .. } | MetricKind::Envelope { .. } => {
                &["interval"]
            }
            _ => &[],
        };
        if let Some((extra, _)) = used.iter().find(|(k, set)| *set && !allowed.contains(k)) {
            return Err(self.err(
                m.kind.span(),
                format!("{field}: {extra}: not a field of kind = \"{kind_text}\""),
            ));
        }
        Ok(kind)
    }
}

fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "a parameter",
        Causality::CalculatedParameter => "a calculated parameter",
        Causality::Input => "an input",
        Causality::Output => "an output",
        Causality::Local => "a local variable",
        Causality::Independent => "the independent variable",
    }
}
