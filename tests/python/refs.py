"""Independent references: the paper's equations written again with numpy, scipy and
python-control, sharing no code with the Rust crates.

- Eq. (5): the beam P(s) = k q(w3, z3) / (q(w1, z1) q(w2, z2)), q(w, z) = s^2/w^2 + 2 z s/w + 1.
- Eq. (8), (9) with the factor 1/s (docs/reading.md#integrator): G and Gf, gains 13.5 and 83.
- The closed loop of section 5.3: y = P ka u + d, ym = ks y, u = g C(s) (r - ym), the
  gain g scheduled at the controller input.

Realizations are series connections of well-scaled second-order sections (a companion
form of the whole controller would carry coefficients near 4e11).
"""

import numpy as np
import scipy.integrate
import scipy.linalg
import scipy.signal
import control

# Centre of the paper's plant set (Eq. (5) intervals).
NOMINAL = dict(k=0.5, w1=33.0, w2=122.15, w3=75.75, z1=0.037, z2=0.1, z3=0.0545)
BOX = dict(
    k=(0.2, 0.8),
    w1=(30.0, 36.0),
    w2=(121.6, 122.7),
    w3=(71.5, 80.0),
    z1=(0.03, 0.044),
    z2=(0.09, 0.11),
    z3=(0.05, 0.059),
)
# Two corners of the set: the slowest, least damped beam with the lowest gain, and the
# opposite corner.
LOW_CORNER = dict(k=0.2, w1=30.0, w2=121.6, w3=80.0, z1=0.03, z2=0.09, z3=0.05)
HIGH_CORNER = dict(k=0.8, w1=36.0, w2=122.7, w3=71.5, z1=0.044, z2=0.11, z3=0.059)

GAIN_G = 13.5
GAIN_GF = 83.0
CONTROLLER_ZEROS = [(27.89, 0.1992), (233.5, 0.189)]
CONTROLLER_POLES = [(188.0, 0.3126), (3490.0, 0.6715)]

# Section 5.3: disturbance step 0.1 at 0.5 s; faults from 5 s.
DISTURBANCE = 0.1
DISTURBANCE_TIME = 0.5
FAULT_TIME = 5.0
FAULT_CASES = {
    # case (i): ka = ks = 0.5 from 5 s on
    "fixed": dict(fault_mode=2, fault_start=5.0, fault_end=6.0, ka_start=0.5, ka_end=0.5, ks_start=0.5, ks_end=0.5),
    # case (ii): ka = ks ramp 0.6 -> 0.5 over [5, 6] s
    "varying": dict(fault_mode=3, fault_start=5.0, fault_end=6.0, ka_start=0.6, ka_end=0.5, ks_start=0.6, ks_end=0.5),
}
MODES = {"fault_free": 1, "passive": 2, "scheduling": 3}


def quad(w, z):
    """Coefficients (descending powers of s) of s^2/w^2 + 2 z s/w + 1."""
    return [1.0 / w**2, 2.0 * z / w, 1.0]


def _section(num, den):
    return control.ss(control.tf(num, den))


def plant_ss(p):
    """Eq. (5) as a state-space system (two sections in series)."""
    first = _section(quad(p["w3"], p["z3"]), quad(p["w1"], p["z1"]))
    second = _section([p["k"]], quad(p["w2"], p["z2"]))
    return control.series(first, second)


def plant_tf(p):
    num = p["k"] * np.array(quad(p["w3"], p["z3"]))
    den = np.polymul(quad(p["w1"], p["z1"]), quad(p["w2"], p["z2"]))
    return control.tf(num, den)


def controller_ss(gain, integrator=True):
    """Eq. (8)/(9): gain * q(z1) q(z2) / (s q(p1) q(p2)) with the 1/s of docs/reading.md#integrator."""
    (wz1, zz1), (wz2, zz2) = CONTROLLER_ZEROS
    (wp1, zp1), (wp2, zp2) = CONTROLLER_POLES
    sys = control.series(
        _section(quad(wz1, zz1), quad(wp1, zp1)),
        _section(quad(wz2, zz2), quad(wp2, zp2)),
    )
    if integrator:
        sys = control.series(sys, control.ss(control.tf([1.0], [1.0, 0.0])))
    return control.series(sys, control.ss([], [], [], [[gain]]))


def controller_freq(gain, w, integrator=True):
    """G(jw) evaluated directly from the factors."""
    s = 1j * np.asarray(w, dtype=float)
    q = lambda wn, z: s**2 / wn**2 + 2 * z * s / wn + 1
    (wz1, zz1), (wz2, zz2) = CONTROLLER_ZEROS
    (wp1, zp1), (wp2, zp2) = CONTROLLER_POLES
    g = gain * q(wz1, zz1) * q(wz2, zz2) / (q(wp1, zp1) * q(wp2, zp2))
    return g / s if integrator else g


def plant_freq(p, w):
    s = 1j * np.asarray(w, dtype=float)
    q = lambda wn, z: s**2 / wn**2 + 2 * z * s / wn + 1
    return p["k"] * q(p["w3"], p["z3"]) / (q(p["w1"], p["z1"]) * q(p["w2"], p["z2"]))


def matrices(sys):
    return (np.asarray(sys.A, float), np.asarray(sys.B, float), np.asarray(sys.C, float), np.asarray(sys.D, float))


def zoh_response(sys, u, h, x0=None):
    """Output samples y_k of `sys` driven by u held constant over [t_k, t_k + h)
    (scipy.signal.cont2discrete, method 'zoh')."""
    a, b, c, d = matrices(sys)
    ad, bd, cd, dd, _ = scipy.signal.cont2discrete((a, b, c, d), h, method="zoh")
    x = np.zeros(a.shape[0]) if x0 is None else np.array(x0, float)
    y = np.empty(len(u))
    for k, uk in enumerate(u):
        y[k] = (cd @ x)[0] + dd[0, 0] * uk
        x = ad @ x + bd[:, 0] * uk
    return y


def fault_gain(case, t):
    """ka(t) = ks(t) of a fault case (the plant FMU's schedule, as section 5.3 reads)."""
    c = FAULT_CASES[case]
    if np.ndim(t) == 0:
        t = float(t)
        if c["fault_mode"] == 1 or t < c["fault_start"]:
            return 1.0
        if c["fault_mode"] == 2:
            return c["ka_start"]
        s = min(max((t - c["fault_start"]) / (c["fault_end"] - c["fault_start"]), 0.0), 1.0)
        return c["ka_start"] + (c["ka_end"] - c["ka_start"]) * s
    return np.array([fault_gain(case, x) for x in np.asarray(t, float)])


class ContinuousLoop:
    """The closed loop of section 5.3 in continuous time.

    States x = [plant, controller]; with e = r - ks y, y = Cp xp + d:
        xp' = Ap xp + Bp ka Cc xc
        xc' = Ac xc + Bc g (r - ks (Cp xp + d))
    Both P and the controller are strictly proper, so u = Cc xc and y need no D terms.
    """

    def __init__(self, plant, case, switch_time=None, gains=(GAIN_G, GAIN_GF), mode="scheduling"):
        self.p = matrices(plant_ss(plant))
        self.c = matrices(controller_ss(1.0))
        assert abs(self.p[3][0, 0]) == 0.0 and abs(self.c[3][0, 0]) == 0.0
        self.case = case
        self.mode = mode
        self.switch_time = switch_time
        self.gains = gains
        self.np = self.p[0].shape[0]
        self.nc = self.c[0].shape[0]

    def gain(self, t):
        if self.mode == "fault_free":
            return self.gains[0]
        if self.mode == "passive":
            return self.gains[1]
        if self.switch_time is not None and t >= self.switch_time:
            return self.gains[1]
        return self.gains[0]

    def system(self, ka, ks, g, d):
        """x' = M x + n for constant ka, ks, g and disturbance d."""
        ap, bp, cp, _ = self.p
        ac, bc, cc, _ = self.c
        m = np.block([[ap, bp @ cc * ka], [-bc @ cp * (g * ks), ac]])
        n = np.concatenate([np.zeros(self.np), -bc[:, 0] * (g * ks * d)])
        return m, n

    def outputs(self, x, t, ks):
        """y, u, ym and the right derivatives of y and u at t."""
        ap, bp, cp, _ = self.p
        ac, bc, cc, _ = self.c
        d = DISTURBANCE if t >= DISTURBANCE_TIME else 0.0
        xp, xc = x[: self.np], x[self.np :]
        y = cp[0] @ xp + d
        u = cc[0] @ xc
        ka = ks  # the section 5.3 faults act together
        dy = cp[0] @ (ap @ xp + bp[:, 0] * (ka * u))
        du = cc[0] @ (ac @ xc + bc[:, 0] * (self.gain(t) * -(ks * y)))
        return y, u, ks * y, dy, du

    def simulate(self, times):
        """y, u, ym, dy/dt, du/dt at `times` (increasing, from 0): exact matrix exponentials where the
        coefficients are constant, an adaptive Runge-Kutta (DOP853, rtol 1e-10) over the
        fault ramp."""
        times = np.asarray(times, float)
        breaks = [DISTURBANCE_TIME, FAULT_CASES[self.case]["fault_start"]]
        ramp = FAULT_CASES[self.case]["fault_mode"] == 3
        if ramp:
            breaks.append(FAULT_CASES[self.case]["fault_end"])
        if self.mode == "scheduling" and self.switch_time is not None:
            breaks.append(self.switch_time)
        breaks = sorted(b for b in set(breaks) if times[0] < b < times[-1])
        edges = [times[0], *breaks, times[-1]]
        x = np.zeros(self.np + self.nc)
        out = np.empty((len(times), 5))
        t_prev = times[0]
        ramp_span = (FAULT_CASES[self.case]["fault_start"], FAULT_CASES[self.case]["fault_end"])
        for lo, hi in zip(edges[:-1], edges[1:]):
            mid = 0.5 * (lo + hi)
            d = DISTURBANCE if mid >= DISTURBANCE_TIME else 0.0
            g = self.gain(mid)
            in_ramp = ramp and ramp_span[0] <= mid < ramp_span[1]
            # the sample points inside [lo, hi] (the last segment includes hi)
            last = hi == edges[-1]
            sel = np.nonzero((times >= lo) & ((times <= hi) if last else (times < hi)))[0]
            if in_ramp:
                # M(kappa) = A0 + kappa A1 and n(kappa) = kappa n1, kappa = ka = ks linear in t
                m0, _ = self.system(0.0, 0.0, g, d)
                m1, n1 = self.system(1.0, 1.0, g, d)
                a1 = m1 - m0
                c = FAULT_CASES[self.case]
                t0, t1, k0, k1 = c["fault_start"], c["fault_end"], c["ka_start"], c["ka_end"]

                def rhs(t, x):
                    kt = k0 + (k1 - k0) * (t - t0) / (t1 - t0)
                    return m0 @ x + kt * (a1 @ x + n1)

                pts = np.concatenate([[t_prev], times[sel], [hi]])
                sol = scipy.integrate.solve_ivp(
                    rhs, (t_prev, hi), x, method="DOP853", rtol=1e-10, atol=1e-13, t_eval=np.unique(pts)
                )
                if not sol.success:
                    raise RuntimeError(f"continuous reference over the ramp: {sol.message}")
                table = dict(zip(sol.t, sol.y.T))
                for i in sel:
                    kt = float(fault_gain(self.case, times[i]))
                    out[i] = self.outputs(table[times[i]], times[i], kt)
                x = table[hi]
            else:
                kt = float(fault_gain(self.case, mid))
                m, n = self.system(kt, kt, g, d)
                nx = len(x)
                aug = np.zeros((nx + 1, nx + 1))
                aug[:nx, :nx] = m
                aug[:nx, nx] = n
                cache = {}

                def advance(x, dt):
                    key = round(dt, 15)
                    if key not in cache:
                        cache[key] = scipy.linalg.expm(aug * dt)
                    e = cache[key]
                    return e[:nx, :nx] @ x + e[:nx, nx]

                t = t_prev
                for i in sel:
                    x = advance(x, times[i] - t)
                    t = times[i]
                    ks = float(fault_gain(self.case, t))
                    out[i] = self.outputs(x, t, ks)
                x = advance(x, hi - t)
            t_prev = hi
        return out.T
