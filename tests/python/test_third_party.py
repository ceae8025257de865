"""The harness on an FMU built by another tool: the toy FMU of cosim/tests/support,
a hand-written C model compiled by gcc (toy.py), checked against fmpy.

- fmpy validates it;
- `harness simulate` against fmpy's simulate_fmu: bitwise equal for a step that is a
  power of two, 1e-12 otherwise (see test_fmpy_simulate_matches_harness_simulate);
- the start values and the output interval reach the run as asked, against the
  closed-form solution;
- coupled loops, toy instances alone and a toy between our two FMUs, run by
  `harness run` and by the Python master of cosim.py (fmpy's FMU2Slave, the
  harness's call sequence): bitwise equal.
"""

import math

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.validation import validate_fmu

import cosim
import loops as L
import refs
from test_standalone import _fmpy_simulate, _harness_simulate
from toy import KIND, lag
from util import assert_close, read_csv, scenario_toml

LAG = dict(kind=KIND["lag"], T=0.3, x0=2.0, u=-0.5)
CLOCK = dict(kind=KIND["clock"])
INTEGRATOR = dict(kind=KIND["integrator"], x0=-1.0, u=0.7)
TOY_OUTPUTS = ["y", "positive", "steps"]


def test_fmpy_validate_finds_no_problems(toy_fmu):
    problems = validate_fmu(toy_fmu)
    assert problems == [], f"fmpy validate {toy_fmu}:\n" + "\n".join(problems)


def _is_power_of_two(x):
    return math.frexp(x)[0] == 0.5


@pytest.mark.parametrize(
    "start_values, stop, step",
    [
        (LAG, 1.0, 1 / 128),
        (CLOCK, 1.0, 1 / 128),
        (INTEGRATOR, 2.0, 1 / 64),
        # the FMU's default experiment: [0, 1] s in steps of 0.01
        (LAG, None, None),
        (CLOCK, 1.0, 0.01),
        (INTEGRATOR, 2.0, 0.01),
    ],
    ids=["lag-2^-7", "clock-2^-7", "integrator-2^-6", "lag-default", "clock-0.01", "integrator-0.01"],
)
def test_fmpy_simulate_matches_harness_simulate(toy_fmu, harness, tmp_path, start_values, stop, step):
    """Same binary, same start values and communication points. fmpy passes
    t_k+1 - t_k as the step, the harness the nominal h. With h a power of two, k h is
    exact, the two are the same number, the binary gets the same calls and the
    results are bitwise equal. With h = 0.01 the steps differ by up to one ulp of t
    (eps for t < 2). The clock shows it directly (t_k + h against t_k+1); the lag and
    the integrator carry it on: per step |dy/dt| ulp(t) (at most 8.3 eps for the
    lag) and a rounding or two of y, at most 200 steps, so at most ~4e-13 relative
    to max(1, |y|); hence 1e-12 (measured: up to 8.3e-16)."""
    ours = _harness_simulate(harness, toy_fmu, tmp_path, start_values, stop, step)
    theirs = _fmpy_simulate(toy_fmu, start_values, stop, step)
    h = step if step is not None else 0.01
    n = round((stop if stop is not None else 1.0) / h)
    assert len(theirs) == n + 1, f"fmpy made {len(theirs) - 1} steps, not {n}"
    assert len(ours["time"]) == n + 1, f"rows: harness {len(ours['time'])}, fmpy {len(theirs)}"
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in TOY_OUTPUTS:
        assert name in ours, f"harness simulate did not record {name} (columns {list(ours)})"
        want = np.asarray(theirs[name], float)
        if _is_power_of_two(h):
            np.testing.assert_array_equal(ours[name], want, err_msg=f"{name} with step 2^{math.log2(h):.0f}")
        else:
            assert_close(ours[name], want, 1e-12, f"{name} with step {h}")
    np.testing.assert_array_equal(ours["steps"], np.arange(n + 1))


@pytest.mark.parametrize("start_values", [LAG, CLOCK, INTEGRATOR], ids=list(KIND))
def test_start_values_and_output_interval_reach_the_fmu(toy_fmu, harness, tmp_path, start_values):
    """`harness simulate` with an output interval of five steps that does not divide
    the run: rows at t_0, every fifth step and the stop time, each the row of fmpy's
    every-step run at that time bit for bit, and the closed-form solution of the
    start values given (to 1e-13: the ulp of each step's rounding, 128 steps)."""
    h, stop, every = 1 / 128, 1.0, 5
    out = tmp_path / "harness.csv"
    args = ["simulate", toy_fmu, "--stop-time", stop, "--step-size", h, "--output-interval", every * h, "--output-file", out]
    for k, v in start_values.items():
        args += ["--start-value", f"{k}={v}"]
    harness.run(*args)
    ours = read_csv(out)
    n = round(stop / h)
    rows = list(range(0, n + 1, every)) + ([n] if n % every else [])
    t = np.array(rows, float) * h
    np.testing.assert_array_equal(ours["time"], t, err_msg="output points")
    theirs = _fmpy_simulate(toy_fmu, start_values, stop, h)
    for name in TOY_OUTPUTS:
        np.testing.assert_array_equal(ours[name], np.asarray(theirs[name], float)[rows], err_msg=name)
    np.testing.assert_array_equal(ours["steps"], rows)
    p = {"T": 1.0, "x0": 0.0, "u": 0.0, **start_values}
    closed = {
        KIND["lag"]: lambda t: np.array([lag(s, p["T"], p["x0"], p["u"]) for s in t]),
        KIND["clock"]: lambda t: t,
        KIND["integrator"]: lambda t: p["x0"] + p["u"] * t,
    }[p["kind"]]
    assert_close(ours["y"], closed(t), 1e-13, f"y of kind {p['kind']} against its closed form")
    np.testing.assert_array_equal(ours["positive"], ours["y"] > 0)


# Two lags in a loop, and an integrator of the first: x_a' = (x_b - x_a) / Ta,
# x_b' = (x_a - x_b) / Tb, x_c' = x_a.
TOY_LOOP = [
    ("a", dict(kind=KIND["lag"], T=0.2, x0=1.0)),
    ("b", dict(kind=KIND["lag"], T=0.5, x0=0.0)),
    ("c", dict(kind=KIND["integrator"], x0=0.0)),
]
TOY_CONNECTIONS = [("a.y", "b.u"), ("b.y", "a.u"), ("a.y", "c.u")]
TOY_RECORD = ["a.y", "b.y", "c.y", "a.positive", "c.steps"]


def _both_ways(harness, tmp_path, instances, connections, record, stop, step, ordering, output_interval, tolerance=None):
    """The system run by `harness run` on a scenario written here, and by cosim.run."""
    toml = tmp_path / f"{ordering}.toml"
    csv = tmp_path / f"{ordering}.csv"
    toml.write_text(scenario_toml(instances, connections, record, 0.0, stop, step, ordering, output_interval))
    harness.run("run", toml, "--output-file", csv)
    ours = read_csv(csv)
    system = cosim.System(
        [cosim.Instance(name, fmu, values) for name, fmu, values in instances], connections, probes=record, ordering=ordering
    )
    rows, _ = cosim.run(system, 0.0, stop, step, record, output_interval=output_interval, tolerance=tolerance)
    theirs = {"time": rows[:, 0], **{name: rows[:, j + 1] for j, name in enumerate(record)}}
    assert len(ours["time"]) == len(theirs["time"]), "different numbers of output rows"
    np.testing.assert_array_equal(ours["time"], theirs["time"])
    for name in record:
        np.testing.assert_array_equal(ours[name], theirs[name], err_msg=f"{ordering}: {name}")
    return ours


def _toy_loop_recurrence(n, h, ordering):
    """The toy loop's states at every step, from toy.c's update formulas."""
    (_, pa), (_, pb), (_, pc) = TOY_LOOP
    ea, eb = math.exp(-h / pa["T"]), math.exp(-h / pb["T"])
    a, b, c = pa["x0"], pb["x0"], pc["x0"]
    out = [(a, b, c)]
    for _ in range(n):
        a1 = b + (a - b) * ea
        # Gauss-Seidel: b and c see a's new output, Jacobi the one of t_k
        seen = a1 if ordering == "gauss-seidel" else a
        a, b, c = a1, seen + (b - seen) * eb, c + seen * h
        out.append((a, b, c))
    return np.array(out)


@pytest.mark.parametrize("ordering", ["gauss-seidel", "jacobi"])
def test_toy_loop_python_master_reproduces_harness_run(toy_fmu, harness, tmp_path, ordering):
    """Three instances of one third-party binary coupled in a loop. Both masters make
    the same calls in the same order with the same arguments, so the results are
    bitwise equal. Both follow toy.c's update formulas stepped in the declared
    order (to 1e-13: a few ulp per step on the 512 steps of the integrator's sum)."""
    h, stop, every = 1 / 256, 2.0, 4
    instances = [(name, toy_fmu, values) for name, values in TOY_LOOP]
    ours = _both_ways(harness, tmp_path, instances, TOY_CONNECTIONS, TOY_RECORD, stop, h, ordering, every * h)
    n = round(stop / h)
    want = _toy_loop_recurrence(n, h, ordering)[::every]
    for j, name in enumerate(["a.y", "b.y", "c.y"]):
        assert_close(ours[name], want[:, j], 1e-13, f"{ordering}: {name} against the recurrence")
    np.testing.assert_array_equal(ours["c.steps"], np.arange(0, n + 1, every))
    # the loop couples: a and b meet at the mean Ta xa(0) / (Ta + Tb) that the
    # continuous loop conserves, up to the hold's O(h) drift of it (measured: 0.7 h)
    ta, tb = TOY_LOOP[0][1]["T"], TOY_LOOP[1][1]["T"]
    mean = ta * TOY_LOOP[0][1]["x0"] / (ta + tb)
    for name in ["a.y", "b.y"]:
        assert abs(ours[name][-1] - mean) < 2 * h, f"{ordering}: {name} ends at {ours[name][-1]}, not near {mean}"


def test_toy_between_our_fmus_python_master_reproduces_harness_run(toy_fmu, plant_fmu, controller_fmu, harness, tmp_path):
    """The paper's loop with the toy as a 1 ms actuator lag between controller and
    plant: a third-party FMU coupled with ours, past the disturbance at 0.5 s.
    Bitwise equal, as for the toy loop."""
    instances = [
        ("plant", plant_fmu, L.plant_values("nominal", "fixed")),
        ("actuator", toy_fmu, dict(kind=KIND["lag"], T=1e-3)),
        ("controller", controller_fmu, {"mode": refs.MODES["scheduling"]}),
    ]
    connections = [("plant.ym", "controller.ym"), ("controller.u", "actuator.u"), ("actuator.y", "plant.u")]
    record = ["plant.y", "actuator.y", "actuator.steps", "controller.u", "controller.active_controller"]
    stop, h = 1.0, 1e-4
    ours = _both_ways(
        harness, tmp_path, instances, connections, record, stop, h, "gauss-seidel", L.OUTPUT_INTERVAL, tolerance=L.TOLERANCE
    )
    # the actuator lags the controller
    assert max(abs(ours["controller.u"] - ours["actuator.y"])) > 1e-3 * max(abs(ours["controller.u"]))
    # the disturbance is rejected
    assert np.max(np.abs(ours["plant.y"])) == pytest.approx(refs.DISTURBANCE, rel=1e-9)
    assert abs(ours["plant.y"][-1]) < 0.1 * refs.DISTURBANCE


def test_input_file_matches_fmpy_input(toy_fmu, harness, tmp_path):
    """`harness simulate --input-file` on the FMI 2.0 toy (an integrator of its Real
    input u, interpolated between rows, with a jump at 0.5 s) gives fmpy's run with
    the same signals bitwise."""
    rows = [(0.0, 0.0), (0.25, 1.5), (0.5, -1.0), (0.5, 2.0), (1.0, 0.5)]
    signals = np.array(rows, dtype=[("time", float), ("u", float)])
    path = tmp_path / "in.csv"
    path.write_text("time,u\n" + "".join(f"{t!r},{u!r}\n" for t, u in rows))
    stop, h = 1.0, 1 / 64
    out = tmp_path / "harness.csv"
    harness.run("simulate", toy_fmu, "--stop-time", stop, "--output-interval", h, "--start-value",
                f"kind={KIND['integrator']}", "--input-file", path, "--output-file", out)
    ours = read_csv(out)
    theirs = simulate_fmu(toy_fmu, start_values={"kind": KIND["integrator"]}, stop_time=stop, output_interval=h,
                          input=signals, output=TOY_OUTPUTS)
    assert len(ours["time"]) == len(theirs)
    for name in TOY_OUTPUTS:
        np.testing.assert_array_equal(ours[name], np.asarray(theirs[name], float), err_msg=name)
    assert len(set(ours["y"])) > 50, "the input reaches the FMU"
