"""Each FMU alone in fmpy's simulate_fmu (co-simulation):

- the same result as `harness simulate`, to 1e-10: same binary and time grid, but
  fmpy passes t_k+1 - t_k as the step where the harness passes the nominal h; the two
  differ by up to one ulp of t, each distinct step is discretized afresh, and the
  controller's integrator accumulates the round-off (measured: 3.4e-12 over 3000
  steps). The Python master of test_closed_loop.py, which passes the nominal step,
  reproduces the harness bit for bit;
- the plant against an independent exact zero-order-hold solution of Eq. (5)
  (scipy.signal.cont2discrete), to 1e-9 relative;
- the controller's response to a step in ym against Eq. (8)/(9) with 1/s
  (python-control step response), to 1e-9 relative.

Why 1e-9: both sides are exact discretizations of the same linear system through
different realizations (scaled second-order sections here, the lti crate's there), so
they differ only by round-off in the matrix exponentials and its accumulation over
the steps; measured: 3e-15 for the plant (8000 steps), 6e-12 for the controller,
whose integrator sums the round-off of 2000 steps.
"""

import numpy as np
import pytest
import control
from fmpy import read_model_description, simulate_fmu

import refs
from util import assert_close, read_csv

PLANT_CUSTOM = dict(
    k=0.3, w1=31.0, w2=122.5, w3=78.0, z1=0.032, z2=0.095, z3=0.052,
    disturbance_amplitude=0.05, disturbance_time=0.25,
    fault_mode=3, fault_start=2.0, fault_end=3.5, ka_start=0.7, ka_end=0.45, ks_start=0.8, ks_end=0.55,
    noise_sigma=1e-3, noise_seed=7, u=0.2,
)
# envelope_sampling 0: the continuous loop's envelope; the default (the loop sampled
# every 1e-4 s) makes the controller refuse to decide after a 1e-3 s step
CONTROLLER_CUSTOM = dict(mode=2, ym=0.002, r=0.0005, envelope_sampling=0.0)


def _harness_simulate(harness, fmu, tmp_path, start_values, stop=None, step=None):
    out = tmp_path / "harness.csv"
    args = ["simulate", fmu, "--output-file", out]
    if stop is not None:
        args += ["--stop-time", repr(stop)]
    if step is not None:
        args += ["--step-size", repr(step), "--output-interval", repr(step)]
    for k, v in start_values.items():
        args += ["--start-value", f"{k}={v}"]
    harness.run(*args)
    return read_csv(out)


def _fmpy_simulate(fmu, start_values, stop=None, step=None):
    """simulate_fmu with the harness's defaults: the FMU's default experiment, its
    stepSize as the communication step (fmpy alone would pick its own interval)."""
    kwargs = {}
    if stop is not None:
        kwargs["stop_time"] = stop
    if step is None:
        step = float(read_model_description(fmu).defaultExperiment.stepSize)
    kwargs["output_interval"] = step
    return simulate_fmu(fmu, start_values=start_values, fmi_type="CoSimulation", **kwargs)


# Outputs that are discontinuous functions of the FMU's own clock t + h: the sensor
# noise (keyed on the bits of t) and the threshold (a table on a 1e-3 s grid). fmpy
# passes t_k+1 - t_k as the step, the harness the nominal h, so t + h can differ by
# one ulp between the two importers; these outputs are compared by
# test_clock_sensitive_outputs_agree_across_importers.
CLOCK_SENSITIVE = {"plant": {"ym"}, "controller": {"threshold"}}


def _compare(which, ours, theirs, names, tol=1e-10):
    assert len(ours["time"]) == len(theirs), f"rows: harness {len(ours['time'])}, fmpy {len(theirs)}"
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in names:
        assert name in ours, f"harness simulate did not record {name} (columns {list(ours)})"
        assert_close(ours[name], np.asarray(theirs[name], float), tol, f"{which} {name}")


@pytest.mark.parametrize(
    "which, start_values, stop, step",
    [
        ("plant", {}, None, None),
        ("plant", PLANT_CUSTOM, 7.0, 1e-3),
        ("controller", {}, 2.0, None),
        ("controller", CONTROLLER_CUSTOM, 3.0, 1e-3),
    ],
    ids=["plant-default", "plant-custom", "controller-default", "controller-custom"],
)
def test_fmpy_simulate_matches_harness_simulate(which, start_values, stop, step, request, harness, tmp_path):
    fmu = request.getfixturevalue(f"{which}_fmu")
    ours = _harness_simulate(harness, fmu, tmp_path, start_values, stop, step)
    theirs = _fmpy_simulate(fmu, start_values, stop, step)
    noisy = start_values.get("noise_sigma", 0.0) > 0
    names = [n for n in theirs.dtype.names if not (n in CLOCK_SENSITIVE[which] and (which == "controller" or noisy))]
    _compare(which, ours, theirs, names)


@pytest.mark.parametrize(
    "which, start_values, stop", [("plant", PLANT_CUSTOM, 7.0), ("controller", {}, 2.0)], ids=["plant-noise", "controller-threshold"]
)
def test_clock_sensitive_outputs_agree_across_importers(which, start_values, stop, request, harness, tmp_path):
    """The noise and the threshold at a communication point must not depend on how an
    importer rounds t + h: an FMU snaps its clock to the communication grid (as the
    plant does for its events, within 1e-9 relative)."""
    fmu = request.getfixturevalue(f"{which}_fmu")
    ours = _harness_simulate(harness, fmu, tmp_path, start_values, stop, 1e-4)
    theirs = _fmpy_simulate(fmu, start_values, stop, 1e-4)
    _compare(which, ours, theirs, sorted(CLOCK_SENSITIVE[which]))


def test_plant_open_loop_is_the_exact_zoh_of_eq5(plant_fmu):
    """A sinusoid plus offset into u, the ramp fault and the disturbance: y, ym and
    u_applied against cont2discrete(zoh) of Eq. (5)."""
    p = dict(refs.LOW_CORNER)
    h, stop = 1e-3, 8.0
    n = round(stop / h)
    t = np.arange(n + 1) * h
    u = 0.3 * np.sin(40.0 * t) + 0.2
    signal = np.array(list(zip(t, u)), dtype=[("time", float), ("u", float)])
    case = refs.FAULT_CASES["varying"]
    start_values = {**p, **case, "disturbance_amplitude": 0.1, "disturbance_time": 0.5}
    res = simulate_fmu(
        plant_fmu, start_values=start_values, input=signal, stop_time=stop, output_interval=h,
        output=["y", "ym", "ka", "ks", "u_applied"], fmi_type="CoSimulation",
    )
    assert np.array_equal(res["time"], t), "fmpy's time grid is not k h"
    kt = refs.fault_gain("varying", t)
    assert_close(res["ka"], kt, 1e-12, "ka schedule (linear ramp 0.6 -> 0.5 over [5, 6] s)")
    # outputs recorded at t_k+1 come from the step that held u(t_k)
    held = np.concatenate([[u[0]], u[:-1]])
    assert_close(res["u_applied"], kt * held, 1e-12, "u_applied = ka u")
    d = np.where(t >= 0.5, 0.1, 0.0)
    y_ref = refs.zoh_response(refs.plant_ss(p), kt * u, h) + d
    err = assert_close(res["y"], y_ref, 1e-9, "y against the exact ZOH of Eq. (5)")
    assert_close(res["ym"], kt * y_ref, 1e-9, "ym = ks y")
    # the reference is not trivially close: a plant off by 1% in k is far outside
    wrong = refs.zoh_response(refs.plant_ss({**p, "k": p["k"] * 1.01}), kt * u, h) + d
    assert np.max(np.abs(wrong - y_ref)) > 1e3 * max(err, 1e-15)


@pytest.mark.parametrize(
    "mode, ym, gain",
    [
        (1, 0.01, refs.GAIN_G),
        (2, 0.01, refs.GAIN_GF),
        # |ym| far above the threshold and the residual unfiltered (the filter starts
        # at rest, so it would see ym one step later): detected at t = 0, Gf from
        # the first step
        (3, 0.5, refs.GAIN_GF),
    ],
    ids=["fault_free-G", "passive-Gf", "scheduling-detected"],
)
def test_controller_step_response_is_eq8_eq9_with_integrator(controller_fmu, mode, ym, gain):
    h, stop = 1e-3, 2.0
    # margin 0: no y_max envelope, which bounds the closed loop sampled every
    # envelope_sampling (the controller refuses to decide after a longer step)
    res = simulate_fmu(
        controller_fmu, start_values={"mode": mode, "ym": ym, "residual_filter": 0.0, "margin": 0.0},
        stop_time=stop, output_interval=h,
        output=["u", "fault_detected", "active_controller"], fmi_type="CoSimulation",
    )
    t = np.asarray(res["time"], float)
    ref = control.step_response(refs.controller_ss(gain), T=t)
    # e = r - ym = -ym held constant: the exact hold reproduces the continuous step response
    u_ref = -ym * np.asarray(ref.outputs, float).reshape(-1)
    assert_close(res["u"], u_ref, 1e-9, f"u of mode {mode} against {gain} * Eq. (8)/(9) / s")
    # the integrator: after the fast modes died out, u grows at -ym * gain per second
    slope = (res["u"][-1] - res["u"][-1001]) / (t[-1] - t[-1001])
    assert slope == pytest.approx(-ym * gain, rel=1e-6)
    if mode == 3:
        assert np.all(res["fault_detected"][1:] == 1) and np.all(res["active_controller"][1:] == 1)
