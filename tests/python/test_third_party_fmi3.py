"""The harness on an FMI 3.0 FMU built by another tool: the toy of
cosim/tests/support/toy3.c, compiled by gcc against the standard's headers
(toy.py), checked against fmpy.

- fmpy validates it;
- `harness simulate` against fmpy's simulate_fmu, bitwise, for Float64, Int32,
  Boolean and Enumeration variables (steps a power of two, so both importers pass
  the same step);
- an input file (a continuous Float64 input interpolated, an Int32 input held)
  gives fmpy's result bitwise;
- the step at which the FMU asks to terminate gives the last row, as in fmpy;
- a Float32 variable is refused by name and type.
"""

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

from util import read_csv

OUTPUTS = ["y", "steps", "label_length", "positive"]


def test_fmpy_validate_finds_no_problems(toy3_fmu):
    problems = validate_fmu(toy3_fmu)
    assert problems == [], f"fmpy validate {toy3_fmu}:\n" + "\n".join(problems)


def _harness(harness, fmu, tmp_path, start_values, stop, step, extra=()):
    out = tmp_path / "harness.csv"
    args = ["simulate", fmu, "--stop-time", repr(stop), "--output-interval", repr(step), "--output-file", out, *extra]
    for k, v in start_values.items():
        args += ["--start-value", f"{k}={v}"]
    for name in OUTPUTS:
        args += ["--record", name]
    harness.run(*args)
    return read_csv(out)


def _compare(ours, theirs):
    assert len(ours["time"]) == len(theirs), f"rows: harness {len(ours['time'])}, fmpy {len(theirs)}"
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in OUTPUTS:
        np.testing.assert_array_equal(ours[name], np.asarray(theirs[name], float), err_msg=name)


@pytest.mark.parametrize(
    "start_values",
    [dict(T=0.3, x0=2.0, u=-0.5, label="FMI 3.0"), dict(mode=2, x0=-1.0, u=0.7, offset=3)],
    ids=["lag", "integrator"],
)
def test_fmpy_simulate_matches_harness_simulate(toy3_fmu, harness, tmp_path, start_values):
    stop, h = 1.0, 1 / 128
    ours = _harness(harness, toy3_fmu, tmp_path, start_values, stop, h)
    theirs = simulate_fmu(toy3_fmu, start_values=start_values, stop_time=stop, output_interval=h, output=OUTPUTS)
    _compare(ours, theirs)
    np.testing.assert_array_equal(ours["steps"], np.arange(len(ours["time"])))


def test_input_file_matches_fmpy_input(toy3_fmu, harness, tmp_path):
    """u ramps through rows of its own (interpolated) and jumps at 1 s, offset
    changes (held), once between communication points (0.3 s: both importers step
    to it, the toy accepts a changing step): the same steps, values and rows."""
    rows = [(0.0, 0.0, 0), (0.3, 1.5, 2), (0.5, -1.0, 4), (1.0, 2.0, -2), (1.0, 3.0, -2), (1.5, 2.0, -2)]
    signals = np.array(rows, dtype=[("time", float), ("u", float), ("offset", np.int32)])
    path = tmp_path / "in.csv"
    path.write_text("time,u,offset\n" + "".join(f"{t!r},{u!r},{o}\n" for t, u, o in rows))
    start_values = dict(mode=2)
    stop, h = 1.5, 1 / 64
    ours = _harness(harness, toy3_fmu, tmp_path, start_values, stop, h, ["--input-file", path])
    theirs = simulate_fmu(
        toy3_fmu, start_values=start_values, stop_time=stop, output_interval=h, input=signals, output=OUTPUTS
    )
    _compare(ours, theirs)
    assert len(set(ours["y"])) > 50, "the input reaches the FMU"
    assert 0.3 in ours["time"], "a communication point at the input event"


def test_terminate_gives_the_last_row_as_fmpy(toy3_fmu, harness, tmp_path):
    start_values = dict(stop_after=10, u=1.0)
    stop, h = 1.0, 1 / 32
    ours = _harness(harness, toy3_fmu, tmp_path, start_values, stop, h)
    theirs = simulate_fmu(toy3_fmu, start_values=start_values, stop_time=stop, output_interval=h, output=OUTPUTS)
    _compare(ours, theirs)
    assert ours["steps"][-1] == 10 and ours["time"][-1] == 10 * h


def test_a_float32_variable_is_refused_by_name_and_type(toy3_fmu, harness, tmp_path):
    out = harness.run("simulate", toy3_fmu, "--record", "y32", expect_ok=False)
    assert out.returncode != 0
    assert "'y32'" in out.stderr and "Float32" in out.stderr, out.stderr
