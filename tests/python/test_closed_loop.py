"""The paper's closed loop (section 5.3) co-simulated by a Python master on fmpy's
FMU2Slave, call for call as the harness does, against `harness run`; and against the
continuous-time loop of Eq. (5) with Eq. (8)/(9).

Plants: the centre of the set over the whole 10 s, and two corners of the set up to
6.5 s (past the fault at 5 s and the ramp's end at 6 s, keeping pure-Python stepping
short). Both fault cases, the three designs.
"""

import numpy as np
import pytest

import loops as L
import refs
from util import assert_close, max_rel_error

RUNS = [("nominal", 10.0)] + [(p, 6.5) for p in ("low_corner", "high_corner")]
CASES = list(refs.FAULT_CASES)
MODES = list(refs.MODES)


@pytest.mark.parametrize("plant, stop", RUNS, ids=[r[0] for r in RUNS])
@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("mode", MODES)
def test_python_master_reproduces_harness_run(loops, plant, stop, case, mode):
    """Same binaries, same call sequence and time grid: the results agree to 1e-12
    (relative to max(1, |signal|)); in practice they are bitwise equal."""
    ours = loops.harness_run(plant, case, mode, stop=stop)
    theirs = loops.python_run(plant, case, mode, stop=stop)
    assert len(ours["time"]) == len(theirs["time"]), "different numbers of output rows"
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in L.RECORD:
        assert_close(theirs[name], ours[name], 1e-12, f"{plant} {case} {mode}: {name}")
    # the run is not trivial: the disturbance is rejected, and the fault is seen
    assert np.max(np.abs(ours["plant.y"])) == pytest.approx(refs.DISTURBANCE, rel=1e-9)
    assert ours["controller.detection_time"][-1] >= refs.FAULT_TIME
    active = ours["controller.active_controller"]
    if mode == "scheduling":
        assert active[0] == 0 and active[-1] == 1
    else:
        assert np.all(active == (1 if mode == "passive" else 0))


def test_python_master_reproduces_harness_run_jacobi(loops):
    ours = loops.harness_run("nominal", "fixed", "scheduling", stop=6.0, ordering="jacobi")
    theirs = loops.python_run("nominal", "fixed", "scheduling", stop=6.0, ordering="jacobi")
    for name in L.RECORD:
        assert_close(theirs[name], ours[name], 1e-12, f"Jacobi: {name}")
    # Jacobi is a different algorithm: its result is not the Gauss-Seidel one
    gs = loops.harness_run("nominal", "fixed", "scheduling", stop=6.0)
    assert max_rel_error(ours["controller.u"], gs["controller.u"]) > 1e-6


H = 1e-4
_continuous = {}


def continuous(case, mode, switch, times):
    """The continuous loop at `times`, computed once per (case, mode, switch time)."""
    key = (case, mode, switch, len(times), float(times[-1]))
    if key not in _continuous:
        _continuous[key] = refs.ContinuousLoop(refs.NOMINAL, case, switch_time=switch, mode=mode).simulate(times)
    return _continuous[key]


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("mode", MODES)
def test_harness_loop_converges_to_the_continuous_loop(loops, case, mode):
    """The sampled loop against the continuous one (refs.ContinuousLoop: exact matrix
    exponentials, an adaptive Runge-Kutta over the fault ramp), on the nominal plant.

    What separates them is the hold. With the plant stepped first, the plant holds
    u(t_k) over [t_k, t_k+1] and the controller holds e(t_k+1): at the disturbance
    step the controller reacts one step early, so its output is the continuous one
    shifted by up to one step h. Tolerance: |x_h - x| <= 2 h max|dx/dt| for x = y, u
    (one step of shift, and as much again for the hold's distortion of the dynamics).
    That this is the hold's error and not a modelling one is shown by its convergence:
    halving h must shrink it by at least 1.5 (first order gives 2; a wrong model
    would not shrink at all).
    """
    errors = {}
    for h in (H, H / 2):
        run = loops.harness_run("nominal", case, mode, step=h)
        det = run["controller.detection_time"][-1]
        switch = det if (mode == "scheduling" and det >= 0) else None
        y, u, _, dy, du = continuous(case, mode, switch, run["time"])
        ey = float(np.max(np.abs(run["plant.y"] - y)))
        eu = float(np.max(np.abs(run["controller.u"] - u)))
        tol_y = 2 * h * float(np.max(np.abs(dy)))
        tol_u = 2 * h * float(np.max(np.abs(du)))
        assert ey <= tol_y, f"h = {h}: max |y_h - y| = {ey:.3e} > 2 h max|dy/dt| = {tol_y:.3e}"
        assert eu <= tol_u, f"h = {h}: max |u_h - u| = {eu:.3e} > 2 h max|du/dt| = {tol_u:.3e}"
        errors[h] = (ey, eu)
    for j, name in enumerate(["y", "u"]):
        ratio = errors[H][j] / errors[H / 2][j]
        assert ratio >= 1.5, f"{name}: error {errors[H][j]:.3e} at h = {H}, {errors[H / 2][j]:.3e} at h/2: ratio {ratio:.2f} < 1.5"
