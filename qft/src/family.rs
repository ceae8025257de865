//! Plant families: a transfer function whose terms depend on interval parameters,
//! optionally multiplied by fault gains (actuator ka, sensor ks) with their own intervals.

use crate::expr::Expr;
use beam::{sample_box, BeamParams, BeamSet, Interval};
use lti::{Complex64, Rational};
use serde::{Deserialize, Serialize};

/// A named uncertain parameter.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Param {
    /// Name, as used in expressions and reports.
    pub name: String,
    /// Range of values.
    pub range: Interval,
    /// Value of the nominal plant.
    pub nominal: f64,
}

impl Param {
    /// A parameter with its nominal value at the midpoint.
    pub fn new(name: &str, range: Interval) -> Self {
        Param {
            name: name.to_string(),
            range,
            nominal: range.mid(),
        }
    }
}

/// How the plant's frequency response is computed from parameter values.
#[derive(Clone, Debug, PartialEq)]
pub enum PlantModel {
    /// Eq. (5), parameters in [`BeamParams::NAMES`] order.
    Beam,
    /// An expression in `s` and the family's parameter names.
    Expr(Expr),
}

/// An uncertain plant and the fault gains multiplying it in the loop.
///
/// Fault gains are multiplicative and positive, so in the loop only their product
/// matters: the loop sees `kappa * P` with `kappa` in [`PlantFamily::loop_gain`].
#[derive(Clone, Debug, PartialEq)]
pub struct PlantFamily {
    /// Uncertain parameters of the plant, in vertex-numbering order.
    pub params: Vec<Param>,
    /// The transfer function.
    pub model: PlantModel,
    /// Fault gains (empty when fault-free).
    pub faults: Vec<Param>,
}

/// Where a plant of a [`PlantSet`] comes from.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PointKind {
    /// A corner of the parameter box.
    Vertex,
    /// A point on an edge of the box.
    Edge,
    /// A seeded random point inside the box.
    Random,
    /// The nominal plant.
    Nominal,
}

/// Which plants to take from a family.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct TemplateOptions {
    /// Interior points per edge of the parameter box (0: vertices only).
    pub edge_points: usize,
    /// Seeded random interior points.
    pub random_points: usize,
    /// Seed of the random points.
    pub seed: u64,
    /// Samples of the fault loop gain, endpoints included, for the specifications
    /// that are not exact over a gain interval (input disturbance, control effort).
    pub loop_gain_samples: usize,
}

impl Default for TemplateOptions {
    fn default() -> Self {
        TemplateOptions {
            edge_points: 1,
            random_points: 500,
            seed: 1,
            loop_gain_samples: 5,
        }
    }
}

/// Largest number of plants a set may hold (vertices and edges grow as 2^n).
pub const MAX_PLANTS: usize = 1_000_000;

/// Largest number of loop-gain samples a template or a validation may take.
pub const MAX_LOOP_GAIN_SAMPLES: usize = 1_000;

impl TemplateOptions {
    /// Each count within what a plant set can hold (their sum is checked when
    /// the set is drawn, against [`MAX_PLANTS`]).
    pub fn validate(&self) -> Result<(), String> {
        if self.edge_points > MAX_PLANTS || self.random_points > MAX_PLANTS {
            return Err(format!(
                "edge_points {} and random_points {} must each be at most {MAX_PLANTS}",
                self.edge_points, self.random_points
            ));
        }
        if self.loop_gain_samples > MAX_LOOP_GAIN_SAMPLES {
            return Err(format!(
                "loop_gain_samples {} must be at most {MAX_LOOP_GAIN_SAMPLES}",
                self.loop_gain_samples
            ));
        }
        Ok(())
    }
}

/// A finite set of plants of a family.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantSet {
    /// Parameter names.
    pub names: Vec<String>,
    /// Parameter values, one vector per plant.
    pub plants: Vec<Vec<f64>>,
    /// Origin of each plant.
    pub kinds: Vec<PointKind>,
    /// Parameter values of the nominal plant.
    pub nominal: Vec<f64>,
    /// Range of the fault loop gain (product of the fault gains); [1, 1] fault-free.
    pub loop_gain: Interval,
    /// Loop gain of the nominal plant.
    pub nominal_loop_gain: f64,
}

impl PlantFamily {
    /// The beam of Eq. (5) over `set`, fault-free.
    pub fn beam(set: &BeamSet) -> Self {
        let params = BeamParams::NAMES
            .iter()
            .zip(set.intervals())
            .map(|(n, r)| Param::new(n, r))
            .collect();
        PlantFamily {
            params,
            model: PlantModel::Beam,
            faults: Vec::new(),
        }
    }

    /// The same family with the given fault gains.
    pub fn with_faults(mut self, faults: Vec<Param>) -> Self {
        self.faults = faults;
        self
    }

    /// Parameter names in order.
    pub fn names(&self) -> Vec<String> {
        self.params.iter().map(|p| p.name.clone()).collect()
    }

    /// Checks ranges, nominal values and that the plant is finite and nonzero at the nominal point.
    pub fn validate(&self) -> Result<(), String> {
        for p in self.params.iter().chain(self.faults.iter()) {
            p.range.validate(&p.name)?;
            if !p.range.contains(p.nominal) {
                return Err(format!(
                    "parameter {}: nominal value {} lies outside [{}, {}]",
                    p.name, p.nominal, p.range.lo, p.range.hi
                ));
            }
        }
        for f in &self.faults {
            if f.range.lo <= 0.0 {
                return Err(format!(
                    "fault gain {}: range [{}, {}] must be positive",
                    f.name, f.range.lo, f.range.hi
                ));
            }
        }
        let mut seen = std::collections::HashSet::new();
        for p in self.params.iter().chain(self.faults.iter()) {
            if !seen.insert(p.name.as_str()) {
                return Err(format!("parameter {} is declared twice", p.name));
            }
        }
        if let PlantModel::Beam = self.model {
            if self.params.len() != 7 {
                return Err(format!(
                    "the beam model needs the 7 parameters {:?}, got {}",
                    BeamParams::NAMES,
                    self.params.len()
                ));
            }
            let lo = BeamParams::from_array(std::array::from_fn(|i| self.params[i].range.lo));
            let hi = BeamParams::from_array(std::array::from_fn(|i| self.params[i].range.hi));
            lo.validate()?;
            hi.validate()?;
        }
        let nominal: Vec<f64> = self.params.iter().map(|p| p.nominal).collect();
        let v = self.eval(&nominal, Complex64::new(0.0, 1.0));
        if !v.is_finite() || v.norm() == 0.0 {
            return Err(format!(
                "the nominal plant evaluates to {v} at s = j: it must be finite and nonzero"
            ));
        }
        Ok(())
    }

    /// Plant value at `s` for parameter values `p` (fault gains not included).
    #[inline]
    pub fn eval(&self, p: &[f64], s: Complex64) -> Complex64 {
        match &self.model {
            PlantModel::Beam => {
                let g = |i: usize| p.get(i).copied().unwrap_or(f64::NAN);
                let quad = |w: f64, z: f64| {
                    let x = s / w;
                    x * x + x * (2.0 * z) + 1.0
                };
                quad(g(3), g(6)) * g(0) / (quad(g(1), g(4)) * quad(g(2), g(5)))
            }
            PlantModel::Expr(e) => e.eval(p, s),
        }
    }

    /// Frequency response at `w` rad/s.
    #[inline]
    pub fn freq_response(&self, p: &[f64], w: f64) -> Complex64 {
        self.eval(p, Complex64::new(0.0, w))
    }

    /// Numerator and denominator polynomials at `p`, when the model is rational.
    pub fn rational(&self, p: &[f64]) -> Result<Rational, String> {
        match &self.model {
            PlantModel::Beam => {
                let mut a = [0.0; 7];
                for (slot, x) in a.iter_mut().zip(p) {
                    *slot = *x;
                }
                Ok(BeamParams::from_array(a).transfer_function().rational())
            }
            PlantModel::Expr(e) => e.rational(p),
        }
    }

    /// Range of the product of the fault gains.
    pub fn loop_gain(&self) -> Interval {
        self.faults.iter().fold(Interval::point(1.0), |acc, f| {
            Interval::new(acc.lo * f.range.lo, acc.hi * f.range.hi)
        })
    }

    /// Product of the nominal fault gains.
    pub fn nominal_loop_gain(&self) -> f64 {
        self.faults.iter().map(|f| f.nominal).product()
    }

    /// A short description of the model.
    pub fn describe(&self) -> String {
        let model = match &self.model {
            PlantModel::Beam => {
                "k (s²/w3² + 2 z3 s/w3 + 1) / ((s²/w1² + 2 z1 s/w1 + 1)(s²/w2² + 2 z2 s/w2 + 1))"
                    .to_string()
            }
            PlantModel::Expr(e) => e.source().to_string(),
        };
        if self.faults.is_empty() {
            model
        } else {
            let names: Vec<&str> = self.faults.iter().map(|f| f.name.as_str()).collect();
            format!("{} * ({})", names.join(" * "), model)
        }
    }

    /// Vertices, edge points and seeded random points of the parameter box, plus the
    /// nominal plant first.
    pub fn plant_set(&self, opts: &TemplateOptions) -> Result<PlantSet, String> {
        let n = self.params.len();
        if n > 20 {
            return Err(format!(
                "{n} uncertain parameters: too many for vertex enumeration (at most 20)"
            ));
        }
        let vertices = 1usize << n;
        let edges = if n == 0 { 0 } else { n << (n - 1) };
        // Saturating: the counts come from problem files and may be any usize.
        let total = (1 + vertices)
            .saturating_add(edges.saturating_mul(opts.edge_points))
            .saturating_add(opts.random_points);
        if total > MAX_PLANTS {
            return Err(format!(
                "the template would hold {total} plants (vertices {vertices}, edges {edges} x {} points, random {}), more than {MAX_PLANTS}",
                opts.edge_points, opts.random_points
            ));
        }
        let ranges: Vec<Interval> = self.params.iter().map(|p| p.range).collect();
        let nominal: Vec<f64> = self.params.iter().map(|p| p.nominal).collect();
        let mut plants = vec![nominal.clone()];
        let mut kinds = vec![PointKind::Nominal];
        let corner = |idx: usize| -> Vec<f64> {
            ranges
                .iter()
                .enumerate()
                .map(|(i, r)| if idx >> i & 1 == 1 { r.hi } else { r.lo })
                .collect()
        };
        for idx in 0..vertices {
            plants.push(corner(idx));
            kinds.push(PointKind::Vertex);
        }
        if opts.edge_points > 0 {
            for i in 0..n {
                for idx in 0..vertices {
                    if idx >> i & 1 == 1 {
                        continue;
                    }
                    let base = corner(idx);
                    for k in 1..=opts.edge_points {
                        let t = k as f64 / (opts.edge_points + 1) as f64;
                        let mut p = base.clone();
                        p[i] = ranges[i].lerp(t);
                        plants.push(p);
                        kinds.push(PointKind::Edge);
                    }
                }
            }
        }
        for p in sample_box(&ranges, opts.seed, opts.random_points) {
            plants.push(p);
            kinds.push(PointKind::Random);
        }
        Ok(PlantSet {
            names: self.names(),
            plants,
            kinds,
            nominal,
            loop_gain: self.loop_gain(),
            nominal_loop_gain: self.nominal_loop_gain(),
        })
    }
}

impl PlantSet {
    /// Number of plants.
    pub fn len(&self) -> usize {
        self.plants.len()
    }

    /// True when there are no plants.
    pub fn is_empty(&self) -> bool {
        self.plants.is_empty()
    }

    /// Samples of the loop gain: `n` log-spaced points, endpoints included, and the
    /// distinct vertex products of the fault gains when `family` has faults.
    pub fn loop_gain_samples(&self, n: usize, family: &PlantFamily) -> Vec<f64> {
        let g = self.loop_gain;
        let mut out = Vec::new();
        if g.width() == 0.0 || n <= 1 {
            out.push(g.hi);
        } else {
            for i in 0..n {
                let t = i as f64 / (n - 1) as f64;
                out.push(g.lo * (g.hi / g.lo).powf(t));
            }
        }
        let nf = family.faults.len();
        if nf > 0 && nf <= 12 {
            for idx in 0..(1usize << nf) {
                let prod: f64 = family
                    .faults
                    .iter()
                    .enumerate()
                    .map(|(i, f)| {
                        if idx >> i & 1 == 1 {
                            f.range.hi
                        } else {
                            f.range.lo
                        }
                    })
                    .product();
                out.push(prod);
            }
        }
        out.sort_by(f64::total_cmp);
        out.dedup_by(|a, b| (*a - *b).abs() <= 1e-12 * b.abs());
        out
    }

    /// `name = value` pairs of plant `i`.
    pub fn describe(&self, i: usize) -> Vec<(String, f64)> {
        match self.plants.get(i) {
            Some(p) => self.names.iter().cloned().zip(p.iter().copied()).collect(),
            None => Vec::new(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_plant_set_has_vertices_edges_and_draws() {
        let fam = PlantFamily::beam(&BeamSet::paper());
        let opts = TemplateOptions::default();
        let set = fam.plant_set(&opts).unwrap();
        assert_eq!(set.len(), 1 + 128 + 448 + 500);
        assert_eq!(set.kinds[0], PointKind::Nominal);
        // vertices in the bit order of BeamSet::vertices
        for (i, v) in BeamSet::paper().vertices().iter().enumerate() {
            assert_eq!(set.plants[1 + i], v.to_array().to_vec());
        }
        // random points equal the shared beam draw
        let draw = BeamSet::paper().sample(opts.seed, 500);
        assert_eq!(set.plants[1 + 128 + 448], draw[0].to_array().to_vec());
        // edge midpoints lie on edges: exactly one coordinate not at an end
        for p in &set.plants[129..129 + 448] {
            let interior = p
                .iter()
                .zip(BeamSet::paper().intervals())
                .filter(|(x, r)| **x != r.lo && **x != r.hi)
                .count();
            assert_eq!(interior, 1);
        }
    }

    #[test]
    fn loop_gain_is_product_of_fault_ranges() {
        let fam = PlantFamily::beam(&BeamSet::paper()).with_faults(vec![
            Param::new("ka", Interval::new(0.4, 0.6)),
            Param::new("ks", Interval::new(0.4, 0.6)),
        ]);
        let g = fam.loop_gain();
        assert!((g.lo - 0.16).abs() < 1e-15 && (g.hi - 0.36).abs() < 1e-15);
        assert!((fam.nominal_loop_gain() - 0.25).abs() < 1e-15);
        let set = fam.plant_set(&TemplateOptions::default()).unwrap();
        let samples = set.loop_gain_samples(3, &fam);
        // 0.16, 0.24 (vertex ka=0.4, ks=0.6), geometric midpoint 0.24, 0.36
        assert_eq!(samples.len(), 3);
        assert!((samples[1] - 0.24).abs() < 1e-12);
    }

    #[test]
    fn expression_family_matches_beam_model() {
        let names: Vec<String> = BeamParams::NAMES.iter().map(|s| s.to_string()).collect();
        let e = Expr::parse(
            "k*(s^2/w3^2 + 2*z3*s/w3 + 1)/((s^2/w1^2 + 2*z1*s/w1 + 1)*(s^2/w2^2 + 2*z2*s/w2 + 1))",
            &names,
        )
        .unwrap();
        let beam = PlantFamily::beam(&BeamSet::paper());
        let expr = PlantFamily {
            model: PlantModel::Expr(e),
            ..beam.clone()
        };
        let p = BeamSet::paper().nominal().to_array();
        for w in [0.1, 33.0, 80.0, 1000.0] {
            let a = beam.freq_response(&p, w);
            let b = expr.freq_response(&p, w);
            assert!((a - b).norm() <= 1e-13 * a.norm());
        }
        assert!(beam.validate().is_ok());
        let mut bad = beam.clone();
        bad.params[0].nominal = 5.0;
        assert!(bad
            .validate()
            .err()
            .is_some_and(|e| e.contains("parameter k")));
    }
}
