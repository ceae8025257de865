//! Continuous state-space systems and their exact zero-order-hold discretization.

use crate::{complex_eigenvalues_bounded, LtiError};
use nalgebra::DMatrix;
use num_complex::Complex64;

/// `x' = A x + B u`, `y = C x + D u`.
#[derive(Clone, Debug, PartialEq)]
pub struct StateSpace {
    /// State matrix (n x n).
    pub a: DMatrix<f64>,
    /// Input matrix (n x m).
    pub b: DMatrix<f64>,
    /// Output matrix (p x n).
    pub c: DMatrix<f64>,
    /// Feedthrough (p x m).
    pub d: DMatrix<f64>,
}

/// Exact zero-order-hold discretization: `x[k+1] = Ad x[k] + Bd u[k]`, `y = C x + D u`.
#[derive(Clone, Debug, PartialEq)]
pub struct Discrete {
    /// Step size (s).
    pub h: f64,
    /// `exp(A h)`.
    pub ad: DMatrix<f64>,
    /// `∫₀ʰ exp(A t) dt B`.
    pub bd: DMatrix<f64>,
    /// Output matrix, unchanged by the hold.
    pub c: DMatrix<f64>,
    /// Feedthrough, unchanged by the hold.
    pub d: DMatrix<f64>,
}

fn to_complex(m: &DMatrix<f64>) -> DMatrix<Complex64> {
    m.map(|x| Complex64::new(x, 0.0))
}

impl StateSpace {
    /// Builds a system after checking the matrix dimensions agree.
    pub fn new(
        a: DMatrix<f64>,
        b: DMatrix<f64>,
        c: DMatrix<f64>,
        d: DMatrix<f64>,
    ) -> Result<Self, LtiError> {
        let n = a.nrows();
        let dim = |detail: String| {
            Err(LtiError::Dimension {
                what: "state-space matrices",
                detail,
            })
        };
        if a.ncols() != n {
            return dim(format!("A is {}x{}, must be square", n, a.ncols()));
        }
        if b.nrows() != n {
            return dim(format!("B has {} rows, A has {}", b.nrows(), n));
        }
        if c.ncols() != n {
            return dim(format!("C has {} columns, A has {}", c.ncols(), n));
        }
        if d.nrows() != c.nrows() || d.ncols() != b.ncols() {
            return dim(format!(
                "D is {}x{}, expected {}x{}",
                d.nrows(),
                d.ncols(),
                c.nrows(),
                b.ncols()
            ));
        }
        if a.iter()
            .chain(b.iter())
            .chain(c.iter())
            .chain(d.iter())
            .any(|x| !x.is_finite())
        {
            return Err(LtiError::NonFinite {
                what: "state-space matrices",
            });
        }
        Ok(StateSpace { a, b, c, d })
    }

    /// The static SISO gain `k` (order 0).
    pub fn gain(k: f64) -> Self {
        StateSpace {
            a: DMatrix::zeros(0, 0),
            b: DMatrix::zeros(0, 1),
            c: DMatrix::zeros(1, 0),
            d: DMatrix::from_element(1, 1, k),
        }
    }

    /// Number of states.
    pub fn order(&self) -> usize {
        self.a.nrows()
    }

    /// Number of inputs.
    pub fn inputs(&self) -> usize {
        self.b.ncols()
    }

    /// Number of outputs.
    pub fn outputs(&self) -> usize {
        self.c.nrows()
    }

    fn require_siso(&self, what: &'static str) -> Result<(), LtiError> {
        if self.inputs() == 1 && self.outputs() == 1 {
            Ok(())
        } else {
            Err(LtiError::NotSiso {
                what,
                inputs: self.inputs(),
                outputs: self.outputs(),
            })
        }
    }

    /// Transfer matrix `C (sI - A)^-1 B + D`, solved by LU (no explicit inverse).
    /// At a pole the result is non-finite.
    pub fn eval(&self, s: Complex64) -> DMatrix<Complex64> {
        let n = self.order();
        let d = to_complex(&self.d);
        if n == 0 {
            return d;
        }
        let m = DMatrix::<Complex64>::identity(n, n) * s - to_complex(&self.a);
        let b = to_complex(&self.b);
        match m.lu().solve(&b) {
            Some(x) => to_complex(&self.c) * x + d,
            None => DMatrix::from_element(
                self.outputs(),
                self.inputs(),
                Complex64::new(f64::INFINITY, f64::INFINITY),
            ),
        }
    }

    /// Frequency response of input 0 to output 0 at `w` rad/s.
    pub fn freq_response_siso(&self, w: f64) -> Complex64 {
        let g = self.eval(Complex64::new(0.0, w));
        g.get((0, 0))
            .copied()
            .unwrap_or(Complex64::new(f64::NAN, f64::NAN))
    }

    /// The cascade `then ∘ self`: the outputs of `self` drive the inputs of `then`.
    /// Both must have matching dimensions (outputs of `self` = inputs of `then`);
    /// mismatched dimensions are padded by zeros, so check with [`StateSpace::try_series`].
    pub fn series(&self, then: &StateSpace) -> StateSpace {
        let (n1, n2) = (self.order(), then.order());
        let n = n1 + n2;
        let m = self.inputs();
        let p = then.outputs();
        let mut a = DMatrix::zeros(n, n);
        a.view_mut((0, 0), (n1, n1)).copy_from(&self.a);
        a.view_mut((n1, n1), (n2, n2)).copy_from(&then.a);
        let mut b = DMatrix::zeros(n, m);
        b.view_mut((0, 0), (n1, m)).copy_from(&self.b);
        let mut c = DMatrix::zeros(p, n);
        c.view_mut((0, n1), (p, n2)).copy_from(&then.c);
        let d = if then.inputs() == self.outputs() {
            a.view_mut((n1, 0), (n2, n1))
                .copy_from(&(&then.b * &self.c));
            b.view_mut((n1, 0), (n2, m)).copy_from(&(&then.b * &self.d));
            c.view_mut((0, 0), (p, n1)).copy_from(&(&then.d * &self.c));
            &then.d * &self.d
        } else {
            DMatrix::zeros(p, m)
        };
        StateSpace { a, b, c, d }
    }

    /// [`StateSpace::series`] with a dimension check.
    pub fn try_series(&self, then: &StateSpace) -> Result<StateSpace, LtiError> {
        if then.inputs() != self.outputs() {
            return Err(LtiError::Dimension {
                what: "series connection",
                detail: format!(
                    "first system has {} outputs, second has {} inputs",
                    self.outputs(),
                    then.inputs()
                ),
            });
        }
        Ok(self.series(then))
    }

    /// The system preceded by the static gain `k` on its input.
    pub fn scaled_input(&self, k: f64) -> StateSpace {
        StateSpace {
            a: self.a.clone(),
            b: &self.b * k,
            c: self.c.clone(),
            d: &self.d * k,
        }
    }

    /// Standard loop: e = r - y, u = controller(e), y = plant(u) + d.
    /// Inputs [r, d], outputs [y, u]. Errors if 1 + Dp Dc == 0.
    ///
    /// States are ordered `[plant; controller]`. Works for square MIMO loops too
    /// (plant p x m, controller m x p); then `r`, `d`, `y` have p entries, `u` has m.
    pub fn closed_loop(
        plant: &StateSpace,
        controller: &StateSpace,
    ) -> Result<StateSpace, LtiError> {
        let (p, m) = (plant.outputs(), plant.inputs());
        if controller.inputs() != p || controller.outputs() != m {
            return Err(LtiError::Dimension {
                what: "closed loop",
                detail: format!(
                    "plant is {p}x{m} (outputs x inputs), controller is {}x{}, expected {m}x{p}",
                    controller.outputs(),
                    controller.inputs()
                ),
            });
        }
        let (np, nc) = (plant.order(), controller.order());
        let n = np + nc;
        // u = F (Cc xc - Dc Cp xp + Dc r - Dc d),  F = (I + Dc Dp)^-1
        let ia = DMatrix::<f64>::identity(m, m) + &controller.d * &plant.d;
        let det = ia.determinant();
        let scale = 1.0 + (&controller.d * &plant.d).abs().max();
        if !det.is_finite() || det.abs() <= 1e-12 * scale {
            return Err(LtiError::IllPosedLoop { det });
        }
        let f = ia.try_inverse().ok_or(LtiError::IllPosedLoop { det })?;
        let mut ux = DMatrix::zeros(m, n);
        ux.view_mut((0, 0), (m, np))
            .copy_from(&(-(&f * &controller.d * &plant.c)));
        ux.view_mut((0, np), (m, nc))
            .copy_from(&(&f * &controller.c));
        let ur = &f * &controller.d;
        let ud = -&ur;
        // y = [Cp 0] x + Dp u + d
        let mut cpx = DMatrix::zeros(p, n);
        cpx.view_mut((0, 0), (p, np)).copy_from(&plant.c);
        let yx = &cpx + &plant.d * &ux;
        let yr = &plant.d * &ur;
        let yd = &plant.d * &ud + DMatrix::<f64>::identity(p, p);
        // e = r - y
        let ex = -&yx;
        let er = DMatrix::<f64>::identity(p, p) - &yr;
        let ed = -&yd;
        let mut bp = DMatrix::zeros(n, m);
        bp.view_mut((0, 0), (np, m)).copy_from(&plant.b);
        let mut bc = DMatrix::zeros(n, p);
        bc.view_mut((np, 0), (nc, p)).copy_from(&controller.b);
        let mut a0 = DMatrix::zeros(n, n);
        a0.view_mut((0, 0), (np, np)).copy_from(&plant.a);
        a0.view_mut((np, np), (nc, nc)).copy_from(&controller.a);
        let a = a0 + &bp * &ux + &bc * &ex;
        let mut b = DMatrix::zeros(n, 2 * p);
        b.view_mut((0, 0), (n, p))
            .copy_from(&(&bp * &ur + &bc * &er));
        b.view_mut((0, p), (n, p))
            .copy_from(&(&bp * &ud + &bc * &ed));
        let mut c = DMatrix::zeros(p + m, n);
        c.view_mut((0, 0), (p, n)).copy_from(&yx);
        c.view_mut((p, 0), (m, n)).copy_from(&ux);
        let mut d = DMatrix::zeros(p + m, 2 * p);
        d.view_mut((0, 0), (p, p)).copy_from(&yr);
        d.view_mut((0, p), (p, p)).copy_from(&yd);
        d.view_mut((p, 0), (m, p)).copy_from(&ur);
        d.view_mut((p, p), (m, p)).copy_from(&ud);
        Ok(StateSpace { a, b, c, d })
    }

    /// Eigenvalues of A ([`complex_eigenvalues_bounded`]). NaN entries stand for
    /// eigenvalues that could not be computed: A not finite, or the Schur iteration
    /// not converging within [`crate::SCHUR_ITERATIONS`].
    pub fn poles(&self) -> Vec<Complex64> {
        complex_eigenvalues_bounded(&self.a)
            .unwrap_or_else(|_| vec![Complex64::new(f64::NAN, f64::NAN); self.order()])
    }

    /// All poles in the open left half plane, by a margin of `1e-10 (1 + max|A|)`:
    /// an exact integrator computes as a pole within rounding of zero, which must not
    /// count as stable.
    pub fn is_stable(&self) -> bool {
        let margin = 1e-10 * (1.0 + self.a.abs().max());
        self.poles()
            .iter()
            .all(|p| p.re < -margin && p.re.is_finite())
    }

    /// Exact zero-order-hold discretization with step h: matrix exponential of
    /// `[[A B],[0 0]] h` (nalgebra's Matrix::exp, Padé with scaling and squaring).
    pub fn discretize(&self, h: f64) -> Result<Discrete, LtiError> {
        if !(h.is_finite() && h > 0.0) {
            return Err(LtiError::InvalidStep { h });
        }
        // Scaling and squaring takes log2 of the norm: an infinite or NaN entry
        // would make it square without end.
        if self
            .a
            .iter()
            .chain(self.b.iter())
            .any(|v| !(v * h).is_finite())
        {
            return Err(LtiError::NonFinite {
                what: "state-space matrices (A h, B h)",
            });
        }
        let (n, m) = (self.order(), self.inputs());
        let mut big = DMatrix::zeros(n + m, n + m);
        big.view_mut((0, 0), (n, n)).copy_from(&(&self.a * h));
        big.view_mut((0, n), (n, m)).copy_from(&(&self.b * h));
        let e = if n + m == 0 { big } else { big.exp() };
        let ad = e.view((0, 0), (n, n)).into_owned();
        let bd = e.view((0, n), (n, m)).into_owned();
        if ad.iter().chain(bd.iter()).any(|x| !x.is_finite()) {
            return Err(LtiError::NonFinite {
                what: "matrix exponential",
            });
        }
        Ok(Discrete {
            h,
            ad,
            bd,
            c: self.c.clone(),
            d: self.d.clone(),
        })
    }

    /// Checks the system is SISO.
    pub fn check_siso(&self, what: &'static str) -> Result<(), LtiError> {
        self.require_siso(what)
    }
}

impl Discrete {
    /// Number of states.
    pub fn order(&self) -> usize {
        self.ad.nrows()
    }

    /// Transfer matrix `C (zI - Ad)^-1 Bd + D` at a complex `z`.
    pub fn eval(&self, z: Complex64) -> DMatrix<Complex64> {
        let as_ss = StateSpace {
            a: self.ad.clone(),
            b: self.bd.clone(),
            c: self.c.clone(),
            d: self.d.clone(),
        };
        as_ss.eval(z)
    }
}
