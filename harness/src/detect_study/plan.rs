//! What runs the detection study makes: its settings, sizes and seeds, and the
//! fixed list of jobs drawn from them.

use beam::{BeamParams, BeamSet};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

use super::{FaultSpec, Job, Loop, Setting};
use cosim::error::{Error, Result};

/// Seed of the study's plant and fault draws; the controller's envelope uses
/// seed 1, so these plants are independent of it.
pub const DEFAULT_SEED: u64 = 8;
/// Seed of the controller FMU's envelope plants (its `seed` parameter default).
pub const ENVELOPE_SEED: u64 = 1;
/// The floor the verdict runs use unless told, and the controller FMU's default:
/// with [`DEFAULT_SETTING`], the lowest floor of the grid with no false alarm in
/// 3040 fault-free 10 s runs at noise 1e-4 (4e-4 gave 1, 3e-4 gave 3, 2e-4 4.4%).
pub const DEFAULT_FLOOR: f64 = 5e-4;
/// The margin and filter the verdict runs use unless told, and the controller
/// FMU's defaults. Unfiltered, with margin 1 (Eq. (3) as written) any sensor noise
/// alarms at the disturbance step, where y and y_max both equal the step, and
/// margin 1.2 needs a floor of 8e-4 at noise 1e-4, which delays detection past
/// 5 ms; the 0.5 ms filter divides the noise by 3 at a lag of about 0.5 ms.
pub const DEFAULT_SETTING: Setting = Setting {
    margin: 1.2,
    filter: 5e-4,
    window: 0.1,
    random_plants: 128,
    bank_floor: None,
};
/// The model-bank detector at the default margin, filter and floor.
pub const BANK: Setting = Setting {
    bank_floor: Some(DEFAULT_FLOOR),
    ..DEFAULT_SETTING
};

/// The settings of the sweeps: [`SETTINGS`], and the verdict setting when it
/// is not one of them (the model bank).
pub fn sweep_settings(o: &DetectOptions) -> Vec<Setting> {
    let mut s = SETTINGS.to_vec();
    if !s.contains(&o.setting) {
        s.push(o.setting);
    }
    s
}
/// A denser, less widened envelope (2128 plants, 20 ms window): tighter during
/// the disturbance transient, where faults hide inside the default envelope.
pub const DENSE_ENVELOPE: Setting = Setting {
    window: 0.02,
    random_plants: 2000,
    ..DEFAULT_SETTING
};
/// Settings of the trade-off curves: margin 1 unfiltered is Eq. (3) as written.
pub const SETTINGS: [Setting; 5] = [
    Setting {
        margin: 1.0,
        filter: 0.0,
        ..DEFAULT_SETTING
    },
    Setting {
        filter: 0.0,
        ..DEFAULT_SETTING
    },
    Setting {
        margin: 1.0,
        ..DEFAULT_SETTING
    },
    DEFAULT_SETTING,
    DENSE_ENVELOPE,
];
/// Floors of the trade-off curve (m).
pub const FLOORS: [f64; 13] = [
    0.0, 5e-5, 1e-4, 2e-4, 3e-4, 4e-4, 5e-4, 6e-4, 7e-4, 8e-4, 1e-3, 1.5e-3, 2e-3,
];
/// Sensor noise levels (standard deviation, m); 1e-4 is 0.1% of the step.
pub const NOISE_LEVELS: [f64; 4] = [0.0, 3e-5, 1e-4, 3e-4];
/// Onset times of the transient study (s): the disturbance hits at 0.5 s.
pub const ONSETS: [f64; 7] = [0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0];
/// Onsets of the model bank's transient study: [`ONSETS`] and 0.05 s after the
/// disturbance, where the bank has seen the least of the transient.
pub const BANK_ONSETS: [f64; 8] = [0.55, 0.6, 0.8, 1.0, 1.5, 2.0, 3.0, 5.0];
/// Onsets of the model bank's single-channel runs: early and late in the
/// transient, and settled.
pub const CHANNEL_ONSETS: [f64; 3] = [0.6, 1.0, SETTLED_ONSET];
/// Sensor noise of the model bank's noisy onset runs (m).
pub const ONSET_NOISE: f64 = 1e-4;
/// The paper's time-varying fault, case (ii): ka = ks from 0.6 at 5 s to 0.5
/// at 6 s.
pub const PAPER_RAMP: FaultSpec = FaultSpec {
    onset: 5.0,
    ka: 0.5,
    ks: 0.5,
    ramp: true,
    from: Some((0.6, 0.6)),
    duration: Some(1.0),
};
/// Onsets of the model bank's ramp runs (s): ka, ks from [0.6, 0.9] to
/// [0.3, 0.6] over 0.5 to 2 s, in the transient and on the settled loop.
pub const RAMP_ONSETS: [f64; 5] = [0.6, 1.0, 2.0, 4.0, 6.0];
/// Length of the ramp runs (s): the paper's.
pub const RAMP_STOP: f64 = 10.0;
/// Onset of the "after the disturbance has settled" runs (s): the worst fault-free
/// plant is in the 0.005 band 1.12 s after the disturbance (docs/reading.md#tolerance).
pub const SETTLED_ONSET: f64 = 3.0;

/// Sizes and seeds of the study.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct DetectOptions {
    /// Fault-free verdict runs on plants drawn uniformly (independent of the envelope).
    pub fault_free_interior: usize,
    /// Fault-free verdict runs on plants on the faces of the plant set.
    pub fault_free_boundary: usize,
    /// Horizon of the fault-free verdict runs (s).
    pub fault_free_horizon: f64,
    /// Sweep runs per noise level, fault-free, over the full 10 s.
    pub noise_runs: usize,
    /// Paired (scheduling, passive) runs per fault shape (fixed, ramp).
    pub paired_runs: usize,
    /// Sweep runs with ka, ks in [0.3, 0.9].
    pub range_runs: usize,
    /// Sweep runs per single-channel fault (actuator only, sensor only).
    pub channel_runs: usize,
    /// Sweep runs per onset time.
    pub onset_runs: usize,
    /// Sweep runs per noise level with a fault.
    pub noisy_fault_runs: usize,
    /// Extra fault-free 10 s sweep runs at noise 1e-4 and the verdict setting: the
    /// false-alarm target is per mille, which 40 runs cannot resolve.
    pub noise_target_runs: usize,
    /// Model bank: 10 s ramp runs per ramp (the paper's, and one per onset of
    /// [`RAMP_ONSETS`]), plant group (drawn, faces) and noise level (0, [`ONSET_NOISE`]).
    #[serde(default)]
    pub ramp_runs: usize,
    /// Floor and setting of the verdict runs and of the single-setting sweeps.
    pub floor: f64,
    pub setting: Setting,
    pub seed: u64,
    pub step: f64,
    pub threads: Option<usize>,
}

impl Default for DetectOptions {
    fn default() -> Self {
        DetectOptions {
            fault_free_interior: 9000,
            fault_free_boundary: 1000,
            fault_free_horizon: 2.0,
            noise_runs: 40,
            paired_runs: 60,
            range_runs: 200,
            channel_runs: 60,
            onset_runs: 40,
            noisy_fault_runs: 40,
            noise_target_runs: 3000,
            ramp_runs: 40,
            floor: DEFAULT_FLOOR,
            setting: DEFAULT_SETTING,
            seed: DEFAULT_SEED,
            step: crate::paper::DEFAULT_STEP,
            threads: None,
        }
    }
}

impl DetectOptions {
    /// Sizes for a quick check (tests, smoke runs).
    pub fn quick() -> Self {
        DetectOptions {
            fault_free_interior: 8,
            fault_free_boundary: 4,
            noise_runs: 2,
            paired_runs: 3,
            range_runs: 8,
            channel_runs: 3,
            onset_runs: 2,
            noisy_fault_runs: 2,
            noise_target_runs: 2,
            ramp_runs: 2,
            ..DetectOptions::default()
        }
    }

    pub fn validate(&self) -> Result<()> {
        if !(self.floor.is_finite() && self.floor >= 0.0) {
            return Err(Error::config(
                "detect-study --floor",
                format!("must be >= 0, got {}", self.floor),
            ));
        }
        let margin = self.setting.margin;
        if !(margin.is_finite() && margin > 0.0) {
            return Err(Error::config(
                "detect-study --margin",
                format!("must be > 0 (0 would switch y_max off), got {margin}"),
            ));
        }
        let filter = self.setting.filter;
        if !(filter.is_finite() && filter >= 0.0) {
            return Err(Error::config(
                "detect-study --filter",
                format!("must be >= 0 s, got {filter}"),
            ));
        }
        if !(self.step.is_finite() && self.step > 0.0) {
            return Err(Error::config(
                "detect-study --step",
                format!("must be > 0, got {}", self.step),
            ));
        }
        let h = self.fault_free_horizon;
        if !(h.is_finite() && (1.0..=10.0).contains(&h)) {
            return Err(Error::config(
                "detect-study --fault-free-horizon",
                format!("must be in [1, 10] s (the disturbance hits at 0.5 s), got {h}"),
            ));
        }
        if self.seed == ENVELOPE_SEED {
            return Err(Error::config(
                "detect-study --seed",
                format!(
                    "seed {ENVELOPE_SEED} draws the controller's own envelope plants; \
                     the study needs plants independent of them"
                ),
            ));
        }
        Ok(())
    }
}

/// Which part of the study a job belongs to.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize, PartialOrd, Ord)]
#[serde(rename_all = "snake_case")]
pub enum Group {
    FaultFreeInterior,
    FaultFreeBoundary,
    /// The interior and boundary plants again, at [`DENSE_ENVELOPE`].
    FaultFreeDense,
    NoiseSweep,
    PairedFixed,
    PairedRamp,
    Range,
    ActuatorOnly,
    SensorOnly,
    Onset,
    NoisyFault,
    /// Model bank: onset runs on plants on the faces of the set.
    OnsetFaces,
    /// Model bank: onset runs at sensor noise [`ONSET_NOISE`], the FMU deciding
    /// (scheduling mode at the verdict floor).
    OnsetNoisy,
    /// Model bank: one faulty channel, at the onsets of [`CHANNEL_ONSETS`].
    Channel,
    /// Model bank: 10 s ramp runs (the paper's and [`RAMP_ONSETS`]), the FMU
    /// deciding, on plants drawn from the set.
    Ramp,
    /// The same on plants on the faces of the set.
    RampFaces,
}

/// Plants on the faces of the set: a uniform draw with a random non-empty subset
/// of the parameters moved to a random end of their interval.
pub fn boundary_plants(seed: u64, n: usize) -> Vec<BeamParams> {
    let set = BeamSet::paper();
    let iv = set.intervals();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    set.sample(seed.wrapping_add(1), n)
        .into_iter()
        .map(|p| {
            let mut a = p.to_array();
            let mask: u32 = rng.random_range(1..128);
            for (i, (slot, int)) in a.iter_mut().zip(iv.iter()).enumerate() {
                if mask >> i & 1 == 1 {
                    *slot = if rng.random_bool(0.5) { int.hi } else { int.lo };
                }
            }
            BeamParams::from_array(a)
        })
        .collect()
}

/// Every job of the study, in a fixed order.
pub fn plan(o: &DetectOptions) -> Vec<Job> {
    let mut p = Planner {
        o,
        set: BeamSet::paper(),
        rng: ChaCha8Rng::seed_from_u64(o.seed ^ 0x5eed_fa17),
        jobs: Vec::new(),
    };
    // The order of the sections is the order of the draws from `rng`.
    p.fault_free_verdicts();
    p.noise_sweeps();
    p.paired();
    p.range_and_channels();
    p.onsets_and_noisy_faults();
    if o.setting.bank_floor.is_some() {
        // After every other draw, so that the jobs above are those of any setting.
        p.bank_transient();
    }
    for (i, j) in p.jobs.iter_mut().enumerate() {
        j.index = i;
    }
    p.jobs
}

/// The study's draws and the jobs planned so far.
struct Planner<'a> {
    o: &'a DetectOptions,
    set: BeamSet,
    /// Fault sizes, drawn in plan order.
    rng: ChaCha8Rng,
    jobs: Vec<Job>,
}

impl Planner<'_> {
    /// `n` plants of draw `g`, independent of the other draws.
    fn draw(&self, g: u64, n: usize) -> Vec<BeamParams> {
        self.set
            .sample(self.o.seed.wrapping_mul(1000).wrapping_add(g), n)
    }

    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.rng.random::<f64>()
    }

    /// A noise-free verdict run at the options' floor and setting.
    fn verdict(&self, group: Group, plant: BeamParams, fault: Option<FaultSpec>, stop: f64) -> Job {
        Job {
            group,
            plant,
            fault,
            noise_sigma: 0.0,
            noise_seed: 0,
            stop,
            loop_kind: Loop::Scheduling {
                floor: self.o.floor,
                setting: self.o.setting,
            },
            index: 0,
        }
    }

    /// A sweep run; `noise` is the sensor noise's standard deviation and seed.
    fn sweep(
        &self,
        group: Group,
        plant: BeamParams,
        fault: Option<FaultSpec>,
        (noise_sigma, noise_seed): (f64, u64),
        stop: f64,
        setting: Setting,
    ) -> Job {
        Job {
            group,
            plant,
            fault,
            noise_sigma,
            noise_seed,
            stop,
            loop_kind: Loop::Sweep { setting },
            index: 0,
        }
    }

    /// Fault-free verdict runs on interior and boundary plants, then the same
    /// plants at the denser envelope.
    fn fault_free_verdicts(&mut self) {
        let o = self.o;
        for p in self.draw(1, o.fault_free_interior) {
            let job = self.verdict(Group::FaultFreeInterior, p, None, o.fault_free_horizon);
            self.jobs.push(job);
        }
        for p in boundary_plants(
            o.seed.wrapping_mul(1000).wrapping_add(2),
            o.fault_free_boundary,
        ) {
            let job = self.verdict(Group::FaultFreeBoundary, p, None, o.fault_free_horizon);
            self.jobs.push(job);
        }
        // The denser envelope is tighter; its false alarms are measured on the same plants.
        let dense: Vec<Job> = self
            .jobs
            .iter()
            .map(|j| Job {
                group: Group::FaultFreeDense,
                loop_kind: Loop::Scheduling {
                    floor: o.floor,
                    setting: DENSE_ENVELOPE,
                },
                ..*j
            })
            .collect();
        self.jobs.extend(dense);
    }

    /// Fault-free 10 s sweep runs per setting and noise level, and the extra runs
    /// at noise 1e-4 that resolve the per-mille false-alarm target.
    fn noise_sweeps(&mut self) {
        let o = self.o;
        for setting in sweep_settings(o) {
            for (li, &sigma) in NOISE_LEVELS.iter().enumerate() {
                for (i, p) in self.draw(3, o.noise_runs).into_iter().enumerate() {
                    let seed = (li * 100_000 + i) as u64 + 1;
                    let job = self.sweep(Group::NoiseSweep, p, None, (sigma, seed), 10.0, setting);
                    self.jobs.push(job);
                }
            }
        }
        {
            for (i, p) in self.draw(21, o.noise_target_runs).into_iter().enumerate() {
                let seed = i as u64 + 900_001;
                let job = self.sweep(Group::NoiseSweep, p, None, (1e-4, seed), 10.0, o.setting);
                self.jobs.push(job);
            }
        }
    }

    /// Scheduling and passive runs on the same plant and fault, fixed and ramp.
    fn paired(&mut self) {
        let o = self.o;
        let stop_after = SETTLED_ONSET + 3.0;
        for (group, ramp) in [(Group::PairedFixed, false), (Group::PairedRamp, true)] {
            for p in self.draw(if ramp { 5 } else { 4 }, o.paired_runs) {
                let (ka, ks) = (self.uniform(0.4, 0.6), self.uniform(0.4, 0.6));
                let fault = Some(FaultSpec::new(SETTLED_ONSET, ka, ks, ramp));
                let sched = Loop::Scheduling {
                    floor: o.floor,
                    setting: o.setting,
                };
                for loop_kind in [sched, Loop::Passive] {
                    let job = Job {
                        loop_kind,
                        ..self.verdict(group, p, fault, stop_after)
                    };
                    self.jobs.push(job);
                }
            }
        }
    }

    /// Sweep runs over the fault range, then with one faulty channel each.
    fn range_and_channels(&mut self) {
        let o = self.o;
        let stop = SETTLED_ONSET + 1.0;
        for p in self.draw(6, o.range_runs) {
            let (ka, ks) = (self.uniform(0.3, 1.0), self.uniform(0.3, 1.0));
            let fault = Some(FaultSpec::new(SETTLED_ONSET, ka, ks, false));
            let job = self.sweep(Group::Range, p, fault, (0.0, 0), stop, o.setting);
            self.jobs.push(job);
        }
        for (group, g) in [(Group::ActuatorOnly, 7), (Group::SensorOnly, 8)] {
            for p in self.draw(g, o.channel_runs) {
                let x = self.uniform(0.3, 1.0);
                let (ka, ks) = if group == Group::ActuatorOnly {
                    (x, 1.0)
                } else {
                    (1.0, x)
                };
                let fault = Some(FaultSpec::new(SETTLED_ONSET, ka, ks, false));
                let job = self.sweep(group, p, fault, (0.0, 0), stop, o.setting);
                self.jobs.push(job);
            }
        }
    }

    /// Sweep runs per onset time and per noise level with a fault, for every
    /// setting on the same plants and faults, so that settings compare on paired runs.
    fn onsets_and_noisy_faults(&mut self) {
        let o = self.o;
        let mut onset_draws = Vec::new();
        for (oi, &onset) in ONSETS.iter().enumerate() {
            for p in self.draw(9 + oi as u64, o.onset_runs) {
                let (ka, ks) = (self.uniform(0.4, 0.6), self.uniform(0.4, 0.6));
                onset_draws.push((p, FaultSpec::new(onset, ka, ks, false)));
            }
        }
        let mut noisy_draws = Vec::new();
        for p in self.draw(20, o.noisy_fault_runs) {
            let (ka, ks) = (self.uniform(0.4, 0.6), self.uniform(0.4, 0.6));
            noisy_draws.push((p, FaultSpec::new(SETTLED_ONSET, ka, ks, false)));
        }
        for setting in sweep_settings(o) {
            for &(p, f) in &onset_draws {
                let job = self.sweep(Group::Onset, p, Some(f), (0.0, 0), f.onset + 1.0, setting);
                self.jobs.push(job);
            }
            for (li, &sigma) in NOISE_LEVELS.iter().enumerate() {
                for (i, &(p, f)) in noisy_draws.iter().enumerate() {
                    let seed = (li * 100_000 + i) as u64 + 50_001;
                    let stop = SETTLED_ONSET + 1.0;
                    let job =
                        self.sweep(Group::NoisyFault, p, Some(f), (sigma, seed), stop, setting);
                    self.jobs.push(job);
                }
            }
        }
    }

    /// The model bank's own runs (its setting only): the onsets beyond
    /// [`ONSETS`], every onset on the faces of the set and at sensor noise
    /// [`ONSET_NOISE`], and single-channel faults in and after the transient.
    fn bank_transient(&mut self) {
        let o = self.o;
        let setting = o.setting;
        let faces = boundary_plants(o.seed.wrapping_mul(1000).wrapping_add(30), o.onset_runs);
        for (oi, &onset) in BANK_ONSETS.iter().enumerate() {
            let fresh = if ONSETS.contains(&onset) {
                None
            } else {
                Some(self.draw(40 + oi as u64, o.onset_runs))
            };
            let noisy = self.draw(50 + oi as u64, o.onset_runs);
            let variants = fresh
                .into_iter()
                .map(|plants| (Group::Onset, plants, 0.0))
                .chain([
                    (Group::OnsetFaces, faces.clone(), 0.0),
                    (Group::OnsetNoisy, noisy, ONSET_NOISE),
                ]);
            for (group, plants, sigma) in variants {
                for (i, p) in plants.into_iter().enumerate() {
                    let (ka, ks) = (self.uniform(0.4, 0.6), self.uniform(0.4, 0.6));
                    let fault = Some(FaultSpec::new(onset, ka, ks, false));
                    let noise = (sigma, (oi * 100_000 + i) as u64 + 70_001);
                    let mut job = self.sweep(group, p, fault, noise, onset + 1.0, setting);
                    if sigma > 0.0 {
                        // The sweep's floor 0 lets noise raise Eq. (3)'s flag, and the
                        // estimate splits its data at the flag: the FMU decides here.
                        job.loop_kind = Loop::Scheduling {
                            floor: o.floor,
                            setting,
                        };
                    }
                    self.jobs.push(job);
                }
            }
        }
        for (ci, &onset) in CHANNEL_ONSETS.iter().enumerate() {
            for (actuator, g) in [(true, 60), (false, 61)] {
                for p in self.draw(g + 2 * ci as u64, o.channel_runs) {
                    let x = self.uniform(0.4, 0.6);
                    let (ka, ks) = if actuator { (x, 1.0) } else { (1.0, x) };
                    let fault = Some(FaultSpec::new(onset, ka, ks, false));
                    let job = self.sweep(Group::Channel, p, fault, (0.0, 0), onset + 1.0, setting);
                    self.jobs.push(job);
                }
            }
        }
        self.ramps();
    }

    /// The model bank's ramp runs: the paper's ramp and ramps from ka, ks in
    /// [0.6, 0.9] to [0.3, 0.6] over 0.5 to 2 s at [`RAMP_ONSETS`], on plants
    /// drawn from the set and on its faces, noise-free and at [`ONSET_NOISE`],
    /// the FMU deciding over the paper's 10 s.
    fn ramps(&mut self) {
        let o = self.o;
        let n = o.ramp_runs;
        let faces = boundary_plants(o.seed.wrapping_mul(1000).wrapping_add(90), n);
        for (ri, onset) in std::iter::once(None)
            .chain(RAMP_ONSETS.map(Some))
            .enumerate()
        {
            for (vi, sigma) in [0.0, ONSET_NOISE].into_iter().enumerate() {
                let drawn = self.draw(91 + (2 * ri + vi) as u64, n);
                for (group, plants) in [(Group::Ramp, drawn), (Group::RampFaces, faces.clone())] {
                    for (i, p) in plants.into_iter().enumerate() {
                        let fault = match onset {
                            None => PAPER_RAMP,
                            Some(t) => {
                                let from = (self.uniform(0.6, 0.9), self.uniform(0.6, 0.9));
                                let to = (self.uniform(0.3, 0.6), self.uniform(0.3, 0.6));
                                FaultSpec::ramp_between(t, from, to, self.uniform(0.5, 2.0))
                            }
                        };
                        let seed = ((ri * 2 + vi) * 100_000 + i) as u64 + 80_001;
                        let job = Job {
                            loop_kind: Loop::Scheduling {
                                floor: o.floor,
                                setting: o.setting,
                            },
                            ..self.sweep(group, p, Some(fault), (sigma, seed), RAMP_STOP, o.setting)
                        };
                        self.jobs.push(job);
                    }
                }
            }
        }
    }
}
