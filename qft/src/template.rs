//! Plant templates: the plant set's frequency responses at one frequency.

use crate::family::{PlantFamily, PlantSet};
use beam::Interval;
use lti::{db, Complex64};
use serde::Serialize;

/// The template at one frequency.
///
/// The loop sees `kappa * P_i(j w)` for every plant `i` and every loop gain `kappa` in
/// `loop_gain`; `nominal` is `kappa0 * P0(j w)`, the plant the bounds refer to.
#[derive(Clone, Debug, PartialEq)]
pub struct Template {
    /// Frequency (rad/s).
    pub w: f64,
    /// Nominal loop plant, fault gain included.
    pub nominal: Complex64,
    /// Plant responses without the fault gain.
    pub points: Vec<Complex64>,
    /// Range of the fault loop gain.
    pub loop_gain: Interval,
    /// Fault loop gain of the nominal plant.
    pub nominal_loop_gain: f64,
}

/// Phase in degrees wrapped into (-360, 0].
pub fn phase_deg(z: Complex64) -> f64 {
    let d = z.arg().to_degrees();
    if d > 0.0 {
        d - 360.0
    } else {
        d
    }
}

/// A template point on the Nichols chart.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct NicholsPoint {
    /// Phase (degrees, in (-360, 0]).
    pub phase_deg: f64,
    /// Magnitude (dB).
    pub db: f64,
}

impl NicholsPoint {
    /// From a complex value.
    pub fn of(z: Complex64) -> Self {
        NicholsPoint {
            phase_deg: phase_deg(z),
            db: db(z.norm()),
        }
    }
}

/// Serializable form of a template.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct TemplateView {
    /// Frequency (rad/s).
    pub w: f64,
    /// Nominal loop plant.
    pub nominal: NicholsPoint,
    /// Every plant at the lowest loop gain, then at the highest (once if they are equal).
    pub points: Vec<NicholsPoint>,
}

impl Template {
    /// Responses of every plant of `set` at `w`.
    pub fn at(family: &PlantFamily, set: &PlantSet, w: f64) -> Self {
        let s = Complex64::new(0.0, w);
        Template {
            w,
            nominal: family.eval(&set.nominal, s) * set.nominal_loop_gain,
            points: set.plants.iter().map(|p| family.eval(p, s)).collect(),
            loop_gain: set.loop_gain,
            nominal_loop_gain: set.nominal_loop_gain,
        }
    }

    /// Templates at every frequency of `ws`.
    pub fn all(family: &PlantFamily, set: &PlantSet, ws: &[f64]) -> Vec<Self> {
        ws.iter().map(|&w| Template::at(family, set, w)).collect()
    }

    /// Number of plants.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Nichols-chart form (the loop-gain range shown by its two ends).
    pub fn view(&self) -> TemplateView {
        let mut points: Vec<NicholsPoint> = self
            .points
            .iter()
            .map(|p| NicholsPoint::of(p * self.loop_gain.lo))
            .collect();
        if self.loop_gain.width() > 0.0 {
            points.extend(
                self.points
                    .iter()
                    .map(|p| NicholsPoint::of(p * self.loop_gain.hi)),
            );
        }
        TemplateView {
            w: self.w,
            nominal: NicholsPoint::of(self.nominal),
            points,
        }
    }

    /// Non-finite or zero responses, named by plant index.
    pub fn check(&self) -> Result<(), String> {
        if !self.nominal.is_finite() || self.nominal.norm() == 0.0 {
            return Err(format!(
                "nominal plant is {} at w = {}: bounds need a finite nonzero nominal",
                self.nominal, self.w
            ));
        }
        for (i, p) in self.points.iter().enumerate() {
            if !p.is_finite() {
                return Err(format!(
                    "plant {i} of the template is not finite at w = {} (a pole on the imaginary axis?)",
                    self.w
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::family::TemplateOptions;
    use beam::BeamSet;

    #[test]
    fn phase_wraps_into_minus_360_to_0() {
        assert_eq!(phase_deg(Complex64::new(1.0, 0.0)), 0.0);
        assert!((phase_deg(Complex64::new(0.0, 1.0)) + 270.0).abs() < 1e-12);
        assert!((phase_deg(Complex64::new(-1.0, -1e-12)) + 180.0).abs() < 1e-9);
        assert!((db(Complex64::new(10.0, 0.0).norm()) - 20.0).abs() < 1e-12);
    }

    #[test]
    fn template_holds_every_plant_response() {
        let fam = PlantFamily::beam(&BeamSet::paper());
        let set = fam.plant_set(&TemplateOptions::default()).unwrap();
        let t = Template::at(&fam, &set, 30.0);
        assert_eq!(t.len(), set.len());
        assert!(t.check().is_ok());
        let tf = BeamSet::paper().vertices()[5].transfer_function();
        assert!((t.points[6] - tf.freq_response(30.0)).norm() < 1e-12 * t.points[6].norm());
        assert_eq!(t.view().points.len(), set.len());
    }
}
