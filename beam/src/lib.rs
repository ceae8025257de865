//! The piezo-actuated beam of Eq. (5): parameter intervals, vertices and random draws,
//! and (in [`paper`]) every number the paper gives. Shared by the FMUs, `qft` and the
//! studies, so a model crate needs neither `qft` nor its file formats.

pub mod paper;

use lti::{Factored, Quadratic};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// A closed interval `[lo, hi]` of a real parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Interval {
    /// Lower end.
    pub lo: f64,
    /// Upper end.
    pub hi: f64,
}

impl Interval {
    /// `[lo, hi]`.
    pub const fn new(lo: f64, hi: f64) -> Self {
        Interval { lo, hi }
    }

    /// The degenerate interval `[x, x]`.
    pub const fn point(x: f64) -> Self {
        Interval { lo: x, hi: x }
    }

    /// Midpoint.
    pub const fn mid(&self) -> f64 {
        0.5 * (self.lo + self.hi)
    }

    /// `lo <= x <= hi`.
    pub fn contains(&self, x: f64) -> bool {
        self.lo <= x && x <= self.hi
    }

    /// `hi - lo`.
    pub fn width(&self) -> f64 {
        self.hi - self.lo
    }

    /// The point a fraction `t` in [0, 1] of the way from `lo` to `hi`.
    pub fn lerp(&self, t: f64) -> f64 {
        self.lo + (self.hi - self.lo) * t
    }

    /// Both ends finite and `lo <= hi`; the message names the parameter.
    pub fn validate(&self, name: &str) -> Result<(), String> {
        if !self.lo.is_finite() || !self.hi.is_finite() {
            return Err(format!(
                "parameter {name}: interval [{}, {}] has a non-finite end",
                self.lo, self.hi
            ));
        }
        if self.lo > self.hi {
            return Err(format!(
                "parameter {name}: interval [{}, {}] has lo > hi",
                self.lo, self.hi
            ));
        }
        Ok(())
    }
}

/// Ranges the FMUs declare and enforce for gains, frequencies (rad/s) and damping
/// ratios: wide enough for any physical beam or design, narrow enough that
/// realizations and matrix exponentials stay finite.
pub const GAIN_RANGE: (f64, f64) = (1e-9, 1e9);
pub const FREQUENCY_RANGE: (f64, f64) = (1e-3, 1e7);
pub const DAMPING_RANGE: (f64, f64) = (0.0, 1e3);

/// One plant of Eq. (5):
/// `k (s²/w3² + 2 z3 s/w3 + 1) / ((s²/w1² + 2 z1 s/w1 + 1)(s²/w2² + 2 z2 s/w2 + 1))`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamParams {
    /// DC gain.
    pub k: f64,
    /// First mode (rad/s).
    pub w1: f64,
    /// Second mode (rad/s).
    pub w2: f64,
    /// Anti-resonance (rad/s).
    pub w3: f64,
    /// First mode damping.
    pub z1: f64,
    /// Second mode damping.
    pub z2: f64,
    /// Anti-resonance damping.
    pub z3: f64,
}

impl BeamParams {
    /// Parameter names in the order of [`BeamParams::to_array`].
    pub const NAMES: [&'static str; 7] = ["k", "w1", "w2", "w3", "z1", "z2", "z3"];

    /// Eq. (5).
    pub fn transfer_function(&self) -> Factored {
        Factored::new(self.k)
            .with_complex_zero(Quadratic {
                w: self.w3,
                zeta: self.z3,
            })
            .with_complex_pole(Quadratic {
                w: self.w1,
                zeta: self.z1,
            })
            .with_complex_pole(Quadratic {
                w: self.w2,
                zeta: self.z2,
            })
    }

    /// All finite, k nonzero, frequencies positive, dampings non-negative.
    pub fn validate(&self) -> Result<(), String> {
        for (name, v) in Self::NAMES.iter().zip(self.to_array()) {
            if !v.is_finite() {
                return Err(format!("beam parameter {name} = {v} is not finite"));
            }
        }
        if self.k == 0.0 {
            return Err("beam parameter k = 0: the plant would be identically zero".into());
        }
        for (name, v) in [("w1", self.w1), ("w2", self.w2), ("w3", self.w3)] {
            if v <= 0.0 {
                return Err(format!("beam parameter {name} = {v} must be positive"));
            }
        }
        for (name, v) in [("z1", self.z1), ("z2", self.z2), ("z3", self.z3)] {
            if v < 0.0 {
                return Err(format!("beam parameter {name} = {v} must be non-negative"));
            }
        }
        Ok(())
    }

    /// `[k, w1, w2, w3, z1, z2, z3]`.
    pub fn to_array(&self) -> [f64; 7] {
        [self.k, self.w1, self.w2, self.w3, self.z1, self.z2, self.z3]
    }

    /// Inverse of [`BeamParams::to_array`].
    pub fn from_array(a: [f64; 7]) -> Self {
        let [k, w1, w2, w3, z1, z2, z3] = a;
        BeamParams {
            k,
            w1,
            w2,
            w3,
            z1,
            z2,
            z3,
        }
    }
}

/// The uncertain beam: one interval per parameter.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct BeamSet {
    /// Gain interval.
    pub k: Interval,
    /// First mode interval.
    pub w1: Interval,
    /// Second mode interval.
    pub w2: Interval,
    /// Anti-resonance interval.
    pub w3: Interval,
    /// First mode damping interval.
    pub z1: Interval,
    /// Second mode damping interval.
    pub z2: Interval,
    /// Anti-resonance damping interval.
    pub z3: Interval,
}

impl BeamSet {
    /// The intervals printed with Eq. (5).
    pub const fn paper() -> Self {
        BeamSet {
            k: Interval::new(0.2, 0.8),
            w1: Interval::new(30.0, 36.0),
            w2: Interval::new(121.6, 122.7),
            w3: Interval::new(71.5, 80.0),
            z1: Interval::new(0.03, 0.044),
            z2: Interval::new(0.09, 0.11),
            z3: Interval::new(0.05, 0.059),
        }
    }

    /// Intervals in [`BeamParams::NAMES`] order.
    pub fn intervals(&self) -> [Interval; 7] {
        [self.k, self.w1, self.w2, self.w3, self.z1, self.z2, self.z3]
    }

    /// Every interval's midpoint (a `const fn`, so the FMUs' start values are it).
    pub const fn nominal(&self) -> BeamParams {
        BeamParams {
            k: self.k.mid(),
            w1: self.w1.mid(),
            w2: self.w2.mid(),
            w3: self.w3.mid(),
            z1: self.z1.mid(),
            z2: self.z2.mid(),
            z3: self.z3.mid(),
        }
    }

    /// All 128 vertices; bit i of the index selects `hi` for parameter i in
    /// [`BeamParams::NAMES`] order.
    pub fn vertices(&self) -> Vec<BeamParams> {
        let iv = self.intervals();
        (0..128u32)
            .map(|idx| {
                let mut a = [0.0; 7];
                for (i, (slot, int)) in a.iter_mut().zip(iv.iter()).enumerate() {
                    *slot = if idx >> i & 1 == 1 { int.hi } else { int.lo };
                }
                BeamParams::from_array(a)
            })
            .collect()
    }

    /// n plants drawn uniformly, reproducible: `ChaCha8Rng::seed_from_u64(seed)`,
    /// parameters drawn in [`BeamParams::NAMES`] order per plant, each as
    /// `lo + (hi - lo) * u` with `u` a standard uniform `f64` in [0, 1).
    /// This is the one plant draw used by the controller FMU and the Monte Carlo.
    pub fn sample(&self, seed: u64, n: usize) -> Vec<BeamParams> {
        sample_box(&self.intervals(), seed, n)
            .into_iter()
            .map(|v| {
                let mut a = [0.0; 7];
                for (slot, x) in a.iter_mut().zip(v) {
                    *slot = x;
                }
                BeamParams::from_array(a)
            })
            .collect()
    }

    /// Every interval well formed and every vertex a valid plant.
    pub fn validate(&self) -> Result<(), String> {
        for (name, int) in BeamParams::NAMES.iter().zip(self.intervals()) {
            int.validate(name)?;
        }
        let lo = BeamParams::from_array(self.intervals().map(|i| i.lo));
        let hi = BeamParams::from_array(self.intervals().map(|i| i.hi));
        lo.validate()?;
        hi.validate()?;
        if self.k.contains(0.0) {
            return Err(format!(
                "parameter k: interval [{}, {}] contains 0; the plant gain must not vanish",
                self.k.lo, self.k.hi
            ));
        }
        Ok(())
    }
}

/// `n` points drawn uniformly from the box `intervals`, reproducibly:
/// `ChaCha8Rng::seed_from_u64(seed)`, coordinates drawn in order per point, each as
/// `lo + (hi - lo) * u` with `u` a standard uniform `f64` in [0, 1).
pub fn sample_box(intervals: &[Interval], seed: u64, n: usize) -> Vec<Vec<f64>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    (0..n)
        .map(|_| {
            intervals
                .iter()
                .map(|int| {
                    let u: f64 = rng.random();
                    int.lerp(u)
                })
                .collect()
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use lti::Complex64;

    #[test]
    fn vertices_follow_bit_order_and_cover_all_corners() {
        let set = BeamSet::paper();
        let v = set.vertices();
        assert_eq!(v.len(), 128);
        assert_eq!(v[0].to_array(), set.intervals().map(|i| i.lo));
        assert_eq!(v[127].to_array(), set.intervals().map(|i| i.hi));
        // index 1: only k high; index 64: only z3 high
        assert_eq!(v[1].k, 0.8);
        assert_eq!(v[1].w1, 30.0);
        assert_eq!(v[64].z3, 0.059);
        assert_eq!(v[64].k, 0.2);
        let mut keys: Vec<[u64; 7]> = v.iter().map(|p| p.to_array().map(f64::to_bits)).collect();
        keys.sort();
        keys.dedup();
        assert_eq!(keys.len(), 128);
    }

    #[test]
    fn sample_is_reproducible_and_inside_the_box() {
        let set = BeamSet::paper();
        let a = set.sample(42, 500);
        let b = set.sample(42, 500);
        assert_eq!(a, b);
        assert_ne!(a, set.sample(43, 500));
        // prefix property: a shorter draw is the start of a longer one
        assert_eq!(&a[..10], &set.sample(42, 10)[..]);
        for p in &a {
            for (x, int) in p.to_array().iter().zip(set.intervals()) {
                assert!(int.contains(*x));
            }
        }
        // uniform: the mean of k over 500 draws is near 0.5 (sd of mean = 0.6/sqrt(12*500) = 0.0077)
        let mean = a.iter().map(|p| p.k).sum::<f64>() / 500.0;
        assert!((mean - 0.5).abs() < 0.04, "mean k {mean}");
    }

    #[test]
    fn transfer_function_is_eq_5() {
        let p = BeamSet::paper().nominal();
        assert!((p.w1 - 33.0).abs() < 1e-12 && (p.k - 0.5).abs() < 1e-12);
        let tf = p.transfer_function();
        let w = 50.0;
        let s = Complex64::new(0.0, w);
        let quad = |wn: f64, z: f64| s * s / (wn * wn) + 2.0 * z * s / wn + 1.0;
        let direct = p.k * quad(p.w3, p.z3) / (quad(p.w1, p.z1) * quad(p.w2, p.z2));
        assert!((tf.freq_response(w) - direct).norm() < 1e-14);
        assert_eq!(BeamParams::from_array(p.to_array()), p);
    }

    #[test]
    fn validation_names_the_parameter() {
        let mut set = BeamSet::paper();
        assert!(set.validate().is_ok());
        set.w2 = Interval::new(130.0, 120.0);
        assert_eq!(
            set.validate().err().as_deref(),
            Some("parameter w2: interval [130, 120] has lo > hi")
        );
        set = BeamSet::paper();
        set.z1 = Interval::new(-0.1, 0.1);
        assert!(set.validate().err().is_some_and(|e| e.contains("z1")));
        set = BeamSet::paper();
        set.k = Interval::new(-1.0, 1.0);
        assert!(set
            .validate()
            .err()
            .is_some_and(|e| e.contains("parameter k")));
        let mut p = BeamSet::paper().nominal();
        p.w3 = f64::NAN;
        assert!(p.validate().err().is_some_and(|e| e.contains("w3")));
    }
}
