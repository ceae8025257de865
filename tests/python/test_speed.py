"""fmpy's own speed on the coupled loop, written to target/bench/fmpy_loop.json for
`harness bench` to set beside its own figure.

The timed loop is the harness bench's (harness/src/bench.rs): the centre plant, the
scheduling controller, the fixed fault, h = 1e-4 s, Gauss-Seidel with the plant first,
instances created and initialized outside the timed part. Two ways of driving
FMU2Slave are timed:
- `ns_per_coupled_step`: its documented methods (setReal, doStep, getReal) in a
  hand-written loop, as a user's script would call them;
- `ns_per_coupled_step_master`: the generic master of cosim.py (its fmi2* functions
  with preallocated ctypes arrays, driven from the connection tables).
"""

import datetime
import json
import platform
import statistics
import time

import fmpy
import numpy as np

import cosim
import loops as L
import refs

STEPS = 20_000
REPEATS = 3
H = 1e-4


def _methods_loop(plant_fmu, controller_fmu, values):
    """Plain FMU2Slave methods; returns (ns per step, y trace)."""
    plant = cosim.Instance("plant", plant_fmu, values)
    ctrl = cosim.Instance("controller", controller_fmu, {"mode": refs.MODES["scheduling"]})
    stop = STEPS * H
    for i in (plant, ctrl):
        i.open(L.TOLERANCE, 0.0, stop)
    try:
        for i in (plant, ctrl):
            i.fmu.enterInitializationMode()
        for i in (plant, ctrl):
            i.fmu.exitInitializationMode()
        vr = lambda inst, n: inst.var(n).valueReference
        p_u, p_out = [vr(plant, "u")], [vr(plant, "ym"), vr(plant, "y")]
        c_ym, c_out = [vr(ctrl, "ym")], [vr(ctrl, "u")]
        pf, cf = plant.fmu, ctrl.fmu
        ym, y = pf.getReal(p_out)
        (u,) = cf.getReal(c_out)
        trace = np.empty(STEPS)
        began = time.perf_counter()
        for k in range(STEPS):
            t = k * H
            h = H  # the harness passes the nominal step
            pf.setReal(p_u, [u])
            pf.doStep(t, h)
            ym, y = pf.getReal(p_out)
            cf.setReal(c_ym, [ym])
            cf.doStep(t, h)
            (u,) = cf.getReal(c_out)
            trace[k] = y
        elapsed = time.perf_counter() - began
    finally:
        plant.close()
        ctrl.close()
    return elapsed * 1e9 / STEPS, trace


def _master_loop(plant_fmu, controller_fmu, values):
    system = cosim.loop_system(plant_fmu, controller_fmu, values, refs.MODES["scheduling"], probes=["plant.y"])
    rows, seconds = cosim.run(system, 0.0, STEPS * H, H, ["plant.y"], tolerance=L.TOLERANCE)
    return seconds * 1e9 / STEPS, rows[1:, 1]


def test_fmpy_speed_on_the_coupled_loop(plant_fmu, controller_fmu, loops, bench_dir):
    values = L.plant_values("nominal", "fixed")
    methods, master = [], []
    for _ in range(REPEATS):
        ns, trace_m = _methods_loop(plant_fmu, controller_fmu, values)
        methods.append(ns)
        ns, trace_p = _master_loop(plant_fmu, controller_fmu, values)
        master.append(ns)
    # both loops compute the harness's result
    ours = loops.harness_run("nominal", "fixed", "scheduling", stop=STEPS * H)
    at_outputs = slice(9, None, 10)  # every 1e-3 s, as the harness recorded
    np.testing.assert_array_equal(trace_m[at_outputs], ours["plant.y"][1:])
    np.testing.assert_array_equal(trace_p[at_outputs], ours["plant.y"][1:])

    figures = {
        "schema": "fmpy-loop-bench/1",
        "what": "one coupled macro step of PiezoBeam + SchedulingQFT through fmpy's FMU2Slave: "
        "set inputs, fmi2DoStep, get outputs on each, Gauss-Seidel, plant first; "
        "centre plant, scheduling controller, fixed fault, h = 1e-4 s",
        "ns_per_coupled_step": statistics.median(methods),
        "ns_per_coupled_step_min": min(methods),
        "ns_per_coupled_step_master": statistics.median(master),
        "ns_per_coupled_step_master_min": min(master),
        "steps_per_repeat": STEPS,
        "repeats": REPEATS,
        "step_size": H,
        "fmpy_version": fmpy.__version__,
        "python_version": platform.python_version(),
        "machine": platform.machine(),
        "created_utc": datetime.datetime.now(datetime.timezone.utc).isoformat(timespec="seconds"),
    }
    for key in ("ns_per_coupled_step", "ns_per_coupled_step_master"):
        assert np.isfinite(figures[key]) and figures[key] > 0
    path = bench_dir / "fmpy_loop.json"
    path.write_text(json.dumps(figures, indent=2) + "\n")
    print(f"\nfmpy coupled step: {figures['ns_per_coupled_step']:.0f} ns (methods), "
          f"{figures['ns_per_coupled_step_master']:.0f} ns (generic master); written to {path}")
