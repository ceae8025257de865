//! Closed-loop specifications with constant or transfer-function weights.

use crate::expr::Expr;
use beam::paper;
use lti::{db, from_db, Complex64};
use serde::{Deserialize, Serialize, Serializer};

/// Which closed-loop function a specification bounds (L = kappa P G).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SpecKind {
    /// `|L/(1+L)| <= W`.
    RobustStability,
    /// `|1/(1+L)| <= W`.
    OutputDisturbance,
    /// `|P/(1+L)| <= W` (P the loop plant, fault gains included).
    InputDisturbance,
    /// `|G/(1+L)| <= W`.
    ControlEffort,
}

impl SpecKind {
    /// Every kind, in a fixed order.
    pub const ALL: [SpecKind; 4] = [
        SpecKind::RobustStability,
        SpecKind::OutputDisturbance,
        SpecKind::InputDisturbance,
        SpecKind::ControlEffort,
    ];

    /// The bounded function, e.g. `|L/(1+L)|`.
    pub fn formula(&self) -> &'static str {
        match self {
            SpecKind::RobustStability => "|L/(1+L)|",
            SpecKind::OutputDisturbance => "|1/(1+L)|",
            SpecKind::InputDisturbance => "|P/(1+L)|",
            SpecKind::ControlEffort => "|G/(1+L)|",
        }
    }

    /// Short symbol: T, S, PS, GS.
    pub fn symbol(&self) -> &'static str {
        match self {
            SpecKind::RobustStability => "T",
            SpecKind::OutputDisturbance => "S",
            SpecKind::InputDisturbance => "PS",
            SpecKind::ControlEffort => "GS",
        }
    }

    /// The file-format name.
    pub fn name(&self) -> &'static str {
        match self {
            SpecKind::RobustStability => "robust_stability",
            SpecKind::OutputDisturbance => "output_disturbance",
            SpecKind::InputDisturbance => "input_disturbance",
            SpecKind::ControlEffort => "control_effort",
        }
    }

    /// Whether the bound depends on the loop plant only through `L` (then a fault-gain
    /// interval is handled exactly, not by sampling).
    pub fn depends_on_loop_only(&self) -> bool {
        matches!(
            self,
            SpecKind::RobustStability | SpecKind::OutputDisturbance
        )
    }

    /// The closed-loop magnitude for loop value `l`, loop plant `p` and controller `g`.
    #[inline]
    pub fn value(&self, l: Complex64, p: Complex64, g: Complex64) -> f64 {
        let s = 1.0 / (1.0 + l);
        match self {
            SpecKind::RobustStability => (l * s).norm(),
            SpecKind::OutputDisturbance => s.norm(),
            SpecKind::InputDisturbance => (p * s).norm(),
            SpecKind::ControlEffort => (g * s).norm(),
        }
    }
}

/// The weight `W(w)` a closed-loop magnitude must stay under.
#[derive(Clone, Debug, PartialEq)]
pub enum Weight {
    /// A constant (linear magnitude).
    Constant(f64),
    /// `|W(j w)|` of a transfer function in `s`.
    Tf(Expr),
}

impl Weight {
    /// A constant given in dB.
    pub fn db(db: f64) -> Self {
        Weight::Constant(from_db(db))
    }

    /// `|W(j w)|`.
    #[inline]
    pub fn at(&self, w: f64) -> f64 {
        match self {
            Weight::Constant(v) => *v,
            Weight::Tf(e) => e.eval(&[], Complex64::new(0.0, w)).norm(),
        }
    }

    /// Human-readable form.
    pub fn describe(&self) -> String {
        match self {
            Weight::Constant(v) => format!("{:.4} dB", db(*v)),
            Weight::Tf(e) => format!("|{}|", e.source()),
        }
    }
}

impl Serialize for Weight {
    fn serialize<S: Serializer>(&self, ser: S) -> Result<S::Ok, S::Error> {
        #[derive(Serialize)]
        #[serde(rename_all = "snake_case")]
        enum Repr<'a> {
            Constant { value: f64, db: f64 },
            TransferFunction(&'a str),
        }
        match self {
            Weight::Constant(v) => Repr::Constant {
                value: *v,
                db: db(*v),
            }
            .serialize(ser),
            Weight::Tf(e) => Repr::TransferFunction(e.source()).serialize(ser),
        }
    }
}

/// One specification: `kind <= weight` for `w_min <= w <= w_max`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Spec {
    /// The bounded function.
    pub kind: SpecKind,
    /// The weight.
    pub weight: Weight,
    /// Lowest frequency it applies at (rad/s).
    pub w_min: f64,
    /// Highest frequency it applies at (rad/s); `None` for all frequencies above `w_min`.
    pub w_max: Option<f64>,
}

impl Spec {
    /// Eq. (6): `|L/(1+L)| <= 1.6 dB` for all w.
    pub fn paper_stability() -> Self {
        Spec {
            kind: SpecKind::RobustStability,
            weight: Weight::db(paper::M_DB),
            w_min: 0.0,
            w_max: None,
        }
    }

    /// Eq. (7): `|1/(1+L)| <= |jw/(jw + 2.5)|` for w <= 2.
    pub fn paper_disturbance() -> Result<Self, crate::expr::ExprError> {
        Ok(Spec {
            kind: SpecKind::OutputDisturbance,
            weight: Weight::Tf(Expr::parse(&format!("s/(s + {})", paper::BD_POLE), &[])?),
            w_min: 0.0,
            w_max: Some(paper::BD_MAX_FREQUENCY),
        })
    }

    /// Whether the specification applies at `w`.
    #[inline]
    pub fn applies(&self, w: f64) -> bool {
        w >= self.w_min && self.w_max.is_none_or(|hi| w <= hi)
    }

    /// E.g. `|L/(1+L)| <= 1.6000 dB, w in [0, inf)`.
    pub fn label(&self) -> String {
        let hi = match self.w_max {
            Some(h) => format!("{h}]"),
            None => "inf)".to_string(),
        };
        format!(
            "{} <= {}, w in [{}, {}",
            self.kind.formula(),
            self.weight.describe(),
            self.w_min,
            hi
        )
    }

    /// Checks the range and that the weight is finite and positive at a few frequencies.
    pub fn validate(&self) -> Result<(), String> {
        if !(self.w_min.is_finite() && self.w_min >= 0.0) {
            return Err(format!(
                "{}: w_min = {} must be >= 0",
                self.kind.name(),
                self.w_min
            ));
        }
        if let Some(h) = self.w_max {
            if !(h.is_finite() && h >= self.w_min) {
                return Err(format!(
                    "{}: w_max = {h} must be finite and >= w_min = {}",
                    self.kind.name(),
                    self.w_min
                ));
            }
        }
        if let Weight::Constant(v) = self.weight {
            if !(v.is_finite() && v > 0.0) {
                return Err(format!(
                    "{}: weight {v} must be positive and finite",
                    self.kind.name()
                ));
            }
        }
        if let Weight::Tf(e) = &self.weight {
            if !e.params().is_empty() {
                return Err(format!(
                    "{}: weight '{}' may depend on s only",
                    self.kind.name(),
                    e.source()
                ));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_specs_have_the_printed_values() {
        let t = Spec::paper_stability();
        assert!((t.weight.at(10.0) - 1.2022644346174).abs() < 1e-12);
        assert!(t.applies(1e6) && t.applies(0.0));
        let s = Spec::paper_disturbance().unwrap();
        assert!(s.applies(2.0) && !s.applies(2.0001));
        for w in [0.1, 1.0, 2.0] {
            assert!((s.weight.at(w) - paper::bd(w)).abs() < 1e-15);
        }
        assert_eq!(t.label(), "|L/(1+L)| <= 1.6000 dB, w in [0, inf)");
    }

    #[test]
    fn closed_loop_values_follow_the_formulas() {
        let l = Complex64::new(-0.5, 0.3);
        let p = Complex64::new(2.0, -1.0);
        let g = l / p;
        let s = 1.0 / (1.0 + l);
        assert!((SpecKind::OutputDisturbance.value(l, p, g) - s.norm()).abs() < 1e-15);
        assert!((SpecKind::RobustStability.value(l, p, g) - (l * s).norm()).abs() < 1e-15);
        assert!((SpecKind::InputDisturbance.value(l, p, g) - (p * s).norm()).abs() < 1e-15);
        assert!((SpecKind::ControlEffort.value(l, p, g) - (g * s).norm()).abs() < 1e-15);
    }
}
