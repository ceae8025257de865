"""The FMI 3.0 FMUs are the FMI 2.0 ones in FMI 3.0's terms: fmpy validates them,
their descriptions declare the same variables, and the same runs give the same
numbers bit for bit, alone (fmpy's simulate_fmu) and in the paper's loop (the
Python master of cosim.py, which drives either version call for call)."""

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

import loops as L
from test_standalone import CONTROLLER_CUSTOM, PLANT_CUSTOM

WHICH = ["plant", "controller"]


def _paths(which, request):
    return request.getfixturevalue(f"{which}_fmu"), request.getfixturevalue(f"{which}_fmu3")


@pytest.mark.parametrize("which", WHICH)
def test_fmpy_validate_finds_no_problems(which, request):
    _, path = _paths(which, request)
    problems = validate_fmu(path)
    assert problems == [], f"fmpy validate {path}:\n" + "\n".join(problems)


FMI3_TYPE = {"Real": "Float64", "Integer": "Int32", "Boolean": "Boolean", "Enumeration": "Enumeration"}


@pytest.mark.parametrize("which", WHICH)
def test_descriptions_declare_the_same_variables(which, request):
    """Every FMI 2.0 variable, with its value reference, causality, variability,
    start, unit and bounds, in FMI 3.0's type; plus the independent `time`."""
    md2, md3 = (read_model_description(p) for p in _paths(which, request))
    assert md3.fmiVersion == "3.0" and md3.instantiationToken
    assert md3.coSimulation.modelIdentifier == md2.coSimulation.modelIdentifier
    v3 = {v.name: v for v in md3.modelVariables}
    time = v3.pop("time")
    assert time.causality == "independent" and time.type == "Float64"
    assert time.valueReference not in {v.valueReference for v in md2.modelVariables}
    assert list(v3) == [v.name for v in md2.modelVariables]
    for a in md2.modelVariables:
        b = v3[a.name]
        assert b.type == FMI3_TYPE[a.type], a.name
        for attr in ("valueReference", "causality", "variability", "initial", "start", "unit", "min", "max", "nominal"):
            assert getattr(b, attr) == getattr(a, attr), f"{a.name}.{attr}"
    names = lambda unknowns: [u.variable.name for u in unknowns]
    assert names(md3.outputs) == names(md2.outputs)
    assert names(md3.initialUnknowns) == names(md2.initialUnknowns)
    de2, de3 = md2.defaultExperiment, md3.defaultExperiment
    assert (de3.startTime, de3.stopTime, de3.tolerance, de3.stepSize) == (de2.startTime, de2.stopTime, de2.tolerance, de2.stepSize)


def _same(r2, r3, what):
    assert r2.dtype.names == r3.dtype.names, what
    for name in r2.dtype.names:
        np.testing.assert_array_equal(r3[name], r2[name], err_msg=f"{what}: {name}")


@pytest.mark.parametrize("which, start_values", [("plant", PLANT_CUSTOM), ("controller", CONTROLLER_CUSTOM)], ids=WHICH)
def test_standalone_equals_fmi2_bit_for_bit(which, start_values, request):
    """fmpy's simulate_fmu on both versions: every output at every point, equal."""
    p2, p3 = _paths(which, request)
    step = float(read_model_description(p2).defaultExperiment.stepSize)
    for sv in ({}, start_values):
        runs = [simulate_fmu(p, start_values=sv, stop_time=4.0, output_interval=step, fmi_type="CoSimulation") for p in (p2, p3)]
        assert len(runs[0]) == round(4.0 / step) + 1
        _same(*runs, f"{which} {sv or 'defaults'}")


LOOP_RUNS = [
    ("nominal", "fixed", "scheduling", 10.0),
    ("nominal", "varying", "scheduling", 10.0),
    ("nominal", "fixed", "passive", 6.5),
    ("low_corner", "varying", "fault_free", 6.5),
]


@pytest.mark.parametrize("plant, case, mode, stop", LOOP_RUNS, ids=["-".join(r[:3]) for r in LOOP_RUNS])
def test_closed_loop_equals_fmi2_bit_for_bit(loops, loops3, plant, case, mode, stop):
    """The same master, the same calls in each version's names: the same loop. The
    FMI 2.0 run is the one test_closed_loop.py holds equal to `harness run`."""
    ours = loops.python_run(plant, case, mode, stop=stop)
    theirs = loops3.python_run(plant, case, mode, stop=stop)
    np.testing.assert_array_equal(theirs["time"], ours["time"])
    for name in L.RECORD:
        np.testing.assert_array_equal(theirs[name], ours[name], err_msg=f"{plant} {case} {mode}: {name}")
    if mode == "scheduling":
        assert theirs["controller.active_controller"][-1] == 1


def test_closed_loop_jacobi_equals_fmi2_bit_for_bit(loops, loops3):
    ours = loops.python_run("nominal", "fixed", "scheduling", stop=6.0, ordering="jacobi")
    theirs = loops3.python_run("nominal", "fixed", "scheduling", stop=6.0, ordering="jacobi")
    for name in L.RECORD:
        np.testing.assert_array_equal(theirs[name], ours[name], err_msg=f"Jacobi: {name}")
