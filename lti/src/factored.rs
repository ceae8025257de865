//! Transfer functions in the factored form QFT designs are written in.

use crate::{LtiError, Poly, Rational, StateSpace};
use nalgebra::DMatrix;
use num_complex::Complex64;
use serde::{Deserialize, Serialize};
use std::fmt;

/// The quadratic term `s²/w² + 2ζ s/w + 1`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Quadratic {
    /// Natural frequency (rad/s), > 0.
    pub w: f64,
    /// Damping ratio, >= 0.
    pub zeta: f64,
}

impl Quadratic {
    /// Value of the term at `s`.
    #[inline]
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let x = s / self.w;
        x * x + x * (2.0 * self.zeta) + 1.0
    }

    /// Ascending coefficients `[1, 2ζ/w, 1/w²]`.
    pub fn poly(&self) -> Poly {
        Poly(vec![1.0, 2.0 * self.zeta / self.w, 1.0 / (self.w * self.w)])
    }
}

/// Transfer function in the factored form the paper uses:
/// `gain * s^s_power * prod(s/wz + 1) * prod(quadratic zeros) / (prod(s/wp + 1) * prod(quadratic poles))`.
/// `s_power = -1` is one integrator (1/s).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Factored {
    /// Overall gain (the high-frequency-independent constant of the factored form).
    pub gain: f64,
    /// Power of `s`: positive for differentiators, negative for integrators.
    pub s_power: i32,
    /// Corner frequencies `wz` of the terms `(s/wz + 1)` in the numerator.
    pub real_zeros: Vec<f64>,
    /// Corner frequencies `wp` of the terms `(s/wp + 1)` in the denominator.
    pub real_poles: Vec<f64>,
    /// Quadratic terms in the numerator.
    pub complex_zeros: Vec<Quadratic>,
    /// Quadratic terms in the denominator.
    pub complex_poles: Vec<Quadratic>,
}

/// One factor of a numerator or denominator, as used to build sections.
#[derive(Clone, Copy, Debug)]
enum Term {
    /// `s`
    S,
    /// `s/w + 1`
    Real(f64),
    /// quadratic term
    Quad(Quadratic),
}

impl Term {
    fn poly(self) -> Poly {
        match self {
            Term::S => Poly(vec![0.0, 1.0]),
            Term::Real(w) => Poly(vec![1.0, 1.0 / w]),
            Term::Quad(q) => q.poly(),
        }
    }
}

/// A proper section `num/den` with `den` of degree 1 or 2.
struct Section {
    den_terms: Vec<Term>,
    num_terms: Vec<Term>,
}

impl Section {
    fn capacity(&self) -> usize {
        degree_of(&self.den_terms) - degree_of(&self.num_terms)
    }
}

fn degree_of(terms: &[Term]) -> usize {
    terms
        .iter()
        .map(|t| match t {
            Term::Quad(_) => 2,
            _ => 1,
        })
        .sum()
}

fn product(terms: &[Term]) -> Poly {
    terms
        .iter()
        .fold(Poly::constant(1.0), |acc, t| acc.mul(&t.poly()))
}

impl Factored {
    /// The constant gain `gain`; add dynamics with the `with_*` builders.
    pub fn new(gain: f64) -> Self {
        Factored {
            gain,
            s_power: 0,
            real_zeros: Vec::new(),
            real_poles: Vec::new(),
            complex_zeros: Vec::new(),
            complex_poles: Vec::new(),
        }
    }

    /// Sets the power of `s` (-1: one integrator).
    pub fn with_s_power(mut self, p: i32) -> Self {
        self.s_power = p;
        self
    }

    /// Adds a numerator term `(s/w + 1)`.
    pub fn with_real_zero(mut self, w: f64) -> Self {
        self.real_zeros.push(w);
        self
    }

    /// Adds a denominator term `(s/w + 1)`.
    pub fn with_real_pole(mut self, w: f64) -> Self {
        self.real_poles.push(w);
        self
    }

    /// Adds a quadratic numerator term.
    pub fn with_complex_zero(mut self, q: Quadratic) -> Self {
        self.complex_zeros.push(q);
        self
    }

    /// Adds a quadratic denominator term.
    pub fn with_complex_pole(mut self, q: Quadratic) -> Self {
        self.complex_poles.push(q);
        self
    }

    /// The same dynamics with the gain multiplied by `k`.
    pub fn scaled(&self, k: f64) -> Self {
        let mut out = self.clone();
        out.gain *= k;
        out
    }

    /// Value at a complex point, evaluated factor by factor (no polynomial expansion).
    pub fn eval(&self, s: Complex64) -> Complex64 {
        let mut num = Complex64::new(self.gain, 0.0) * s.powi(self.s_power);
        for &w in &self.real_zeros {
            num *= s / w + 1.0;
        }
        for q in &self.complex_zeros {
            num *= q.eval(s);
        }
        let mut den = Complex64::new(1.0, 0.0);
        for &w in &self.real_poles {
            den *= s / w + 1.0;
        }
        for q in &self.complex_poles {
            den *= q.eval(s);
        }
        num / den
    }

    /// Frequency response `eval(j w)`.
    #[inline]
    pub fn freq_response(&self, w: f64) -> Complex64 {
        self.eval(Complex64::new(0.0, w))
    }

    fn numerator_terms(&self) -> Vec<Term> {
        let mut t = Vec::new();
        t.extend(self.complex_zeros.iter().map(|&q| Term::Quad(q)));
        t.extend(self.real_zeros.iter().map(|&w| Term::Real(w)));
        t.extend((0..self.s_power.max(0)).map(|_| Term::S));
        t
    }

    fn denominator_terms(&self) -> Vec<Term> {
        let mut t = Vec::new();
        t.extend(self.complex_poles.iter().map(|&q| Term::Quad(q)));
        t.extend(self.real_poles.iter().map(|&w| Term::Real(w)));
        t.extend((0..(-self.s_power).max(0)).map(|_| Term::S));
        t
    }

    /// Numerator polynomial (gain included), ascending coefficients.
    pub fn numerator(&self) -> Poly {
        product(&self.numerator_terms()).scaled(self.gain)
    }

    /// Denominator polynomial, ascending coefficients.
    pub fn denominator(&self) -> Poly {
        product(&self.denominator_terms())
    }

    /// The same transfer function as numerator over denominator.
    pub fn rational(&self) -> Rational {
        Rational {
            num: self.numerator(),
            den: self.denominator(),
        }
    }

    /// Number of zeros.
    pub fn zero_count(&self) -> usize {
        degree_of(&self.numerator_terms())
    }

    /// Number of poles.
    pub fn pole_count(&self) -> usize {
        degree_of(&self.denominator_terms())
    }

    /// Poles minus zeros.
    pub fn relative_degree(&self) -> i32 {
        self.pole_count() as i32 - self.zero_count() as i32
    }

    /// Checks that every number is finite, corner frequencies are positive and
    /// damping ratios are non-negative.
    pub fn validate(&self) -> Result<(), LtiError> {
        let bad = |what: String, value: f64, reason| {
            Err(LtiError::InvalidParameter {
                what,
                value,
                reason,
            })
        };
        if !self.gain.is_finite() {
            return bad("gain".into(), self.gain, "must be finite");
        }
        let freq = |list: &[f64], name: &str| -> Result<(), LtiError> {
            for (i, &w) in list.iter().enumerate() {
                if !(w.is_finite() && w > 0.0) {
                    return bad(
                        format!("{name} {} corner frequency", i + 1),
                        w,
                        "must be positive and finite",
                    );
                }
            }
            Ok(())
        };
        freq(&self.real_zeros, "real zero")?;
        freq(&self.real_poles, "real pole")?;
        let quad = |list: &[Quadratic], name: &str| -> Result<(), LtiError> {
            for (i, q) in list.iter().enumerate() {
                if !(q.w.is_finite() && q.w > 0.0) {
                    return bad(
                        format!("{name} {} natural frequency w", i + 1),
                        q.w,
                        "must be positive and finite",
                    );
                }
                if !(q.zeta.is_finite() && q.zeta >= 0.0) {
                    return bad(
                        format!("{name} {} damping ratio zeta", i + 1),
                        q.zeta,
                        "must be non-negative and finite",
                    );
                }
            }
            Ok(())
        };
        quad(&self.complex_zeros, "complex zero")?;
        quad(&self.complex_poles, "complex pole")?;
        Ok(())
    }

    /// Groups poles and zeros into proper sections of order 1 or 2.
    fn sections(&self) -> Result<Vec<Section>, LtiError> {
        let zeros = self.zero_count();
        let poles = self.pole_count();
        if zeros > poles {
            return Err(LtiError::Improper { zeros, poles });
        }
        let mut second: Vec<Section> = self
            .complex_poles
            .iter()
            .map(|&q| Section {
                den_terms: vec![Term::Quad(q)],
                num_terms: Vec::new(),
            })
            .collect();
        let mut first: Vec<Term> = self.real_poles.iter().map(|&w| Term::Real(w)).collect();
        first.extend((0..(-self.s_power).max(0)).map(|_| Term::S));
        // Quadratic zeros each need a second-order denominator; merge first-order
        // poles pairwise when there are not enough quadratic poles.
        while second.len() < self.complex_zeros.len() && first.len() >= 2 {
            let a = first.remove(0);
            let b = first.remove(0);
            second.push(Section {
                den_terms: vec![a, b],
                num_terms: Vec::new(),
            });
        }
        for (sec, &q) in second.iter_mut().zip(self.complex_zeros.iter()) {
            sec.num_terms.push(Term::Quad(q));
        }
        let mut sections = second;
        sections.extend(first.into_iter().map(|t| Section {
            den_terms: vec![t],
            num_terms: Vec::new(),
        }));
        let mut rest: Vec<Term> = self.real_zeros.iter().map(|&w| Term::Real(w)).collect();
        rest.extend((0..self.s_power.max(0)).map(|_| Term::S));
        // First-order sections first, so quadratic sections keep their own zeros.
        sections.sort_by_key(|s| degree_of(&s.den_terms));
        for z in rest {
            match sections.iter_mut().find(|s| s.capacity() > 0) {
                Some(s) => s.num_terms.push(z),
                None => return Err(LtiError::Improper { zeros, poles }),
            }
        }
        Ok(sections)
    }

    /// A state-space realization (SISO, proper only): a cascade of first- and
    /// second-order sections, each in a scaled companion form, so the matrices stay
    /// well conditioned even with corner frequencies spread over decades.
    pub fn realize(&self) -> Result<StateSpace, LtiError> {
        self.validate()?;
        let sections = self.sections()?;
        let mut ss = StateSpace::gain(self.gain);
        for sec in &sections {
            let num = product(&sec.num_terms);
            let den = product(&sec.den_terms);
            ss = ss.series(&realize_section(&num, &den)?);
        }
        Ok(ss)
    }
}

/// Realizes `num/den`, `deg num <= deg den`, `deg den` in {1, 2}.
fn realize_section(num: &Poly, den: &Poly) -> Result<StateSpace, LtiError> {
    let m = den.0.len() - 1;
    let lead = den.0[m];
    let a: Vec<f64> = den.0.iter().map(|c| c / lead).collect();
    let mut b: Vec<f64> = num.0.iter().map(|c| c / lead).collect();
    b.resize(m + 1, 0.0);
    let dd = b[m];
    match m {
        1 => {
            // y/u = dd + (b0 - dd a0)/(s + a0)
            let a0 = a[0];
            let sigma = if a0 > 0.0 { a0 } else { 1.0 };
            Ok(StateSpace {
                a: DMatrix::from_element(1, 1, -a0),
                b: DMatrix::from_element(1, 1, sigma),
                c: DMatrix::from_element(1, 1, (b[0] - dd * a0) / sigma),
                d: DMatrix::from_element(1, 1, dd),
            })
        }
        2 => {
            let (a0, a1) = (a[0], a[1]);
            let sigma = if a0 > 0.0 {
                a0.sqrt()
            } else if a1 > 0.0 {
                a1
            } else {
                1.0
            };
            let c0 = b[0] - dd * a0;
            let c1 = b[1] - dd * a1;
            Ok(StateSpace {
                a: DMatrix::from_row_slice(2, 2, &[0.0, sigma, -a0 / sigma, -a1]),
                b: DMatrix::from_row_slice(2, 1, &[0.0, sigma]),
                c: DMatrix::from_row_slice(1, 2, &[c0 / (sigma * sigma), c1 / sigma]),
                d: DMatrix::from_element(1, 1, dd),
            })
        }
        _ => Err(LtiError::Dimension {
            what: "section realization",
            detail: format!("denominator degree {m}, expected 1 or 2"),
        }),
    }
}

fn fmt_num(x: f64) -> String {
    format!("{}", (x * 1e6).round() / 1e6)
}

impl fmt::Display for Factored {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let side = |terms: Vec<Term>| -> String {
            let mut out = Vec::new();
            let s_count = terms.iter().filter(|t| matches!(t, Term::S)).count();
            if s_count == 1 {
                out.push("s".to_string());
            } else if s_count > 1 {
                out.push(format!("s^{s_count}"));
            }
            for t in terms {
                match t {
                    Term::S => {}
                    Term::Real(w) => out.push(format!("(s/{} + 1)", fmt_num(w))),
                    Term::Quad(q) => out.push(format!(
                        "(s²/{w}² + 2·{z} s/{w} + 1)",
                        w = fmt_num(q.w),
                        z = fmt_num(q.zeta)
                    )),
                }
            }
            out.join(" ")
        };
        let num = side(self.numerator_terms());
        let den = side(self.denominator_terms());
        write!(f, "{}", fmt_num(self.gain))?;
        if !num.is_empty() {
            write!(f, " {num}")?;
        }
        if !den.is_empty() {
            write!(f, " / [{den}]")?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn paper_g() -> Factored {
        Factored::new(13.5)
            .with_s_power(-1)
            .with_complex_zero(Quadratic {
                w: 27.89,
                zeta: 0.1992,
            })
            .with_complex_zero(Quadratic {
                w: 233.5,
                zeta: 0.189,
            })
            .with_complex_pole(Quadratic {
                w: 188.0,
                zeta: 0.3126,
            })
            .with_complex_pole(Quadratic {
                w: 3490.0,
                zeta: 0.6715,
            })
    }

    #[test]
    fn display_shows_every_term() {
        let text = paper_g().to_string();
        assert!(text.starts_with("13.5 (s²/27.89² + 2·0.1992 s/27.89 + 1)"));
        assert!(text.contains("/ [s (s²/188² + 2·0.3126 s/188 + 1)"));
        let lag = Factored::new(2.0).with_real_pole(5.0);
        assert_eq!(lag.to_string(), "2 / [(s/5 + 1)]");
    }

    #[test]
    fn polynomials_match_factored_evaluation() {
        let g = paper_g();
        let s = Complex64::new(-3.0, 40.0);
        let ratio = g.numerator().eval(s) / g.denominator().eval(s);
        let direct = g.eval(s);
        assert!((ratio - direct).norm() / direct.norm() < 1e-12);
        assert_eq!(g.relative_degree(), 1);
        assert_eq!(g.numerator().degree(), 4);
        assert_eq!(g.denominator().degree(), 5);
    }

    #[test]
    fn validate_names_the_bad_quantity() {
        let g = paper_g().with_complex_pole(Quadratic {
            w: 10.0,
            zeta: -0.1,
        });
        let msg = g.validate().map_err(|e| e.to_string()).err();
        assert_eq!(
            msg.as_deref(),
            Some(
                "invalid complex pole 3 damping ratio zeta: -0.1 (must be non-negative and finite)"
            )
        );
        let g = Factored::new(1.0).with_real_zero(0.0);
        assert!(g
            .validate()
            .err()
            .map(|e| e.to_string().contains("real zero 1"))
            .unwrap_or(false));
        assert!(Factored::new(f64::NAN).validate().is_err());
    }

    #[test]
    fn improper_is_rejected() {
        let g = Factored::new(1.0).with_real_zero(3.0);
        assert_eq!(
            g.realize().err(),
            Some(LtiError::Improper { zeros: 1, poles: 0 })
        );
        let g = Factored::new(1.0)
            .with_complex_zero(Quadratic { w: 3.0, zeta: 0.1 })
            .with_real_pole(2.0);
        assert!(matches!(g.realize(), Err(LtiError::Improper { .. })));
    }
}
