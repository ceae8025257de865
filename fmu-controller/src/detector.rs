//! The decision of Eq. (3) with memory: latch, memoryless or hysteresis.
//!
//! A decision is a pure function of the committed state, the time and the
//! comparison `residual > threshold`, so outputs can be evaluated any number of
//! times at one communication point; only `fmi2DoStep` commits it.

use crate::params::LatchMode;

/// The detector's dynamic state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Detector {
    /// Whether a fault is currently declared.
    pub detected: bool,
    /// Communication point of the first detection.
    pub first_detection: Option<f64>,
    /// Hysteresis: since when the residual has stayed at or below the threshold
    /// while detected.
    pub below_since: Option<f64>,
}

impl Detector {
    /// No fault declared yet.
    pub const fn new() -> Self {
        Detector {
            detected: false,
            first_detection: None,
            below_since: None,
        }
    }

    /// The state after a decision at `t` with `exceeds = residual > threshold`.
    pub fn next(&self, mode: LatchMode, dwell_time: f64, t: f64, exceeds: bool) -> Self {
        let (detected, below_since) = match mode {
            LatchMode::Latch => (self.detected || exceeds, None),
            LatchMode::Memoryless => (exceeds, None),
            LatchMode::Hysteresis => {
                if exceeds {
                    (true, None)
                } else if self.detected {
                    let since = self.below_since.unwrap_or(t);
                    if t - since >= dwell_time {
                        (false, None)
                    } else {
                        (true, Some(since))
                    }
                } else {
                    (false, None)
                }
            }
        };
        Detector {
            detected,
            first_detection: self
                .first_detection
                .or(if detected { Some(t) } else { None }),
            below_since,
        }
    }
}

impl Default for Detector {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Feeds a sequence of comparisons at t = 0, 1, 2, ... and returns the states.
    fn run(mode: LatchMode, dwell: f64, exceeds: &[bool]) -> Vec<bool> {
        let mut d = Detector::new();
        exceeds
            .iter()
            .enumerate()
            .map(|(i, &x)| {
                d = d.next(mode, dwell, i as f64, x);
                d.detected
            })
            .collect()
    }

    #[test]
    fn latch_memoryless_and_hysteresis_differ_as_documented() {
        let seq = [false, true, false, false, false, true, false, false, false];
        assert_eq!(
            run(LatchMode::Latch, 0.0, &seq),
            [false, true, true, true, true, true, true, true, true]
        );
        assert_eq!(run(LatchMode::Memoryless, 0.0, &seq), seq);
        // dwell 2: released at the point 2 time units after the residual first fell
        // below (t = 2 below, release at t = 4); again at t = 8.
        assert_eq!(
            run(LatchMode::Hysteresis, 2.0, &seq),
            [false, true, true, true, false, true, true, true, false]
        );
    }

    #[test]
    fn first_detection_is_kept_and_decisions_are_pure() {
        let d = Detector::new();
        let a = d.next(LatchMode::Memoryless, 0.0, 3.0, true);
        assert_eq!(a.first_detection, Some(3.0));
        let b = a.next(LatchMode::Memoryless, 0.0, 4.0, false);
        assert!(!b.detected);
        assert_eq!(b.first_detection, Some(3.0));
        // evaluating twice from the same state gives the same answer
        assert_eq!(
            a.next(LatchMode::Hysteresis, 1.0, 5.0, false),
            a.next(LatchMode::Hysteresis, 1.0, 5.0, false)
        );
        assert_eq!(d, Detector::new());
    }
}
