"""PiezoBeam through Model Exchange in fmpy (CVODE, relative tolerance 1e-10)
against its own Co-Simulation interface, on a 10 s response to a piecewise-constant
u that changes only at communication points, with the disturbance step and a fault.

- Fixed fault: both interfaces describe the same linear system with the same inputs
  (the exact zero-order hold is exact for an input held over each step), so they
  agree to the solver's tolerance: 1e-6 of each output's largest magnitude.
- Ramp fault: Co-Simulation holds ka(t_k) over the step [t_k, t_k + h), Model
  Exchange integrates ka(t). The applied input then differs by
  delta(t) = (ka(t_k) - ka(t)) ka_ext u_k, |delta| <= |r| h max|u| with r the
  ramp's slope, and the beam being linear, y differs by the convolution of its
  impulse response g with delta: |e_y| <= ||g||_1 |r| h max|u| (ym = ks y: times
  max|ks| <= 1). The test checks that bound, computed from the model, and that the
  difference is not far below it (the hold is what it measures).

The Co-Simulation side is driven here step by step (set u(t_k), read, step), so
both sides record, at an input step, the outputs with the new input. The same for
the FMI 3.0 Model Exchange interface, against the FMI 2.0 Co-Simulation run (the
two versions' Co-Simulation results are the same bit for bit).
"""

import numpy as np
import pytest
import control
from fmpy import read_model_description, extract, simulate_fmu
from fmpy.fmi2 import FMU2Slave
from fmpy.validation import validate_fmu

import refs

STOP, H = 10.0, 1e-3
# u: piecewise constant, switching only at communication points (k h)
U_STEPS = [(0.0, 0.0), (0.2, 1.0), (1.7, -0.5), (3.0, 0.8), (5.5, -1.2), (7.25, 0.3), (8.6, 0.0)]
OUTPUTS = ["y", "ym", "u_applied", "ka", "ks"]
ME_TOLERANCE = 1e-6


def _u_at(t):
    value = 0.0
    for ts, v in U_STEPS:
        if t >= ts - 1e-12:
            value = v
    return value


def _me_input():
    """fmpy's input table: a repeated time stamp marks a step (a time event)."""
    rows = [(0.0, U_STEPS[0][1])]
    for (ts, v), (_, before) in zip(U_STEPS[1:], U_STEPS[:-1]):
        rows += [(ts, before), (ts, v)]
    rows.append((STOP, U_STEPS[-1][1]))
    return np.array(rows, dtype=[("time", float), ("u", float)])


def _cs_run(fmu_path, start_values):
    md = read_model_description(fmu_path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(fmu_path),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="cs")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0, stopTime=STOP)
    fmu.enterInitializationMode()
    for k, v in start_values.items():
        if isinstance(v, int):
            fmu.setInteger([vr[k]], [v])
        else:
            fmu.setReal([vr[k]], [float(v)])
    fmu.exitInitializationMode()
    n = round(STOP / H)
    out = np.zeros((n + 1, len(OUTPUTS)))
    refs_out = [vr[o] for o in OUTPUTS]
    for k in range(n + 1):
        t = k * H
        fmu.setReal([vr["u"]], [_u_at(t)])
        out[k] = fmu.getReal(refs_out)
        if k < n:
            fmu.doStep(t, H)
    fmu.terminate()
    fmu.freeInstance()
    return np.arange(n + 1) * H, out


def _me_run(fmu_path, start_values):
    res = simulate_fmu(fmu_path, fmi_type="ModelExchange", solver="CVode", relative_tolerance=1e-10,
                       start_values=start_values, input=_me_input(), stop_time=STOP, output_interval=H,
                       output=OUTPUTS)
    return res


def _on_grid(res, t):
    """ME rows at the times t: the last one recorded at each (after its events)."""
    times = res["time"]
    idx = np.searchsorted(times, t + 1e-9 * np.maximum(1.0, t), side="right") - 1
    assert np.allclose(times[idx], t, rtol=0, atol=1e-9), "fmpy's ME output grid is not k h"
    return np.stack([np.asarray(res[o], float)[idx] for o in OUTPUTS], axis=1)


def _errors(cs, me):
    """max |ME - CS| / max |CS| per output."""
    return {o: float(np.max(np.abs(me[:, i] - cs[:, i])) / max(np.max(np.abs(cs[:, i])), 1e-300))
            for i, o in enumerate(OUTPUTS)}


@pytest.fixture(params=["fmi2", "fmi3"])
def me_fmu(request):
    """PiezoBeam.fmu of each FMI version, run through Model Exchange."""
    return request.getfixturevalue("plant_fmu" if request.param == "fmi2" else "plant_fmu3")


def test_fmpy_validates_the_model_exchange_description(me_fmu):
    md = read_model_description(me_fmu, validate=True)
    assert md.modelExchange is not None and md.coSimulation is not None
    assert [u.variable.name for u in md.derivatives] == ["der(x1)", "der(x2)", "der(x3)", "der(x4)"]
    assert [u.variable.derivative.name for u in md.derivatives] == ["x1", "x2", "x3", "x4"]
    assert validate_fmu(me_fmu) == []


def test_the_controller_stays_co_simulation_only(controller_fmu):
    md = read_model_description(controller_fmu)
    assert md.modelExchange is None


@pytest.mark.parametrize("case", ["fixed"])
def test_model_exchange_equals_co_simulation_with_a_fixed_fault(plant_fmu, me_fmu, case):
    start = {**refs.FAULT_CASES[case], "disturbance_amplitude": 0.1, "disturbance_time": 0.5}
    t, cs = _cs_run(plant_fmu, start)
    me = _on_grid(_me_run(me_fmu, start), t)
    errors = _errors(cs, me)
    print("ME vs CS, fixed fault, max relative error:", errors)
    assert all(e <= ME_TOLERANCE for e in errors.values()), errors


def _impulse_l1(p):
    """||g||_1 of Eq. (5): its impulse response integrated until it has decayed."""
    t = np.linspace(0.0, 20.0, 400001)
    g = control.impulse_response(refs.plant_ss(p), T=t).outputs
    return float(np.trapezoid(np.abs(g), t))


def test_model_exchange_ramp_differs_from_co_simulation_by_the_hold_of_the_ramp(plant_fmu, me_fmu):
    case = refs.FAULT_CASES["varying"]
    start = {**case, "disturbance_amplitude": 0.1, "disturbance_time": 0.5}
    t, cs = _cs_run(plant_fmu, start)
    me = _on_grid(_me_run(me_fmu, start), t)
    slope = (case["ka_end"] - case["ka_start"]) / (case["fault_end"] - case["fault_start"])
    u_max = max(abs(v) for _, v in U_STEPS)
    hold = _impulse_l1(refs.NOMINAL) * abs(slope) * H * u_max
    scale = np.max(np.abs(cs), axis=0)
    i_y, i_ym = OUTPUTS.index("y"), OUTPUTS.index("ym")
    e_y = np.max(np.abs(me[:, i_y] - cs[:, i_y]))
    e_ym = np.max(np.abs(me[:, i_ym] - cs[:, i_ym]))
    print(f"ME vs CS, ramp: |e_y| {e_y:.3e}, |e_ym| {e_ym:.3e}, hold bound {hold:.3e}")
    assert e_y <= hold + ME_TOLERANCE * scale[i_y]
    assert e_ym <= hold + ME_TOLERANCE * scale[i_ym]
    # the difference is the hold, not noise: of its order
    assert e_y >= 0.05 * hold
    # outputs the hold does not reach agree as in the fixed case
    errors = _errors(cs, me)
    for o in ("ka", "ks", "u_applied"):
        assert errors[o] <= ME_TOLERANCE, (o, errors[o])


def test_model_exchange_refuses_sensor_noise(me_fmu):
    with pytest.raises(Exception):
        simulate_fmu(me_fmu, fmi_type="ModelExchange", start_values={"noise_sigma": 1e-4}, stop_time=0.1)
