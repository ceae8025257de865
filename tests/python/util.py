"""Utilities: CSV reading, comparisons with a stated tolerance, scenario files."""

import math

import numpy as np


def read_csv(path):
    """A CSV with a header row as {column: float array}."""
    data = np.genfromtxt(path, delimiter=",", names=True, dtype=float, deletechars="", replace_space="_")
    if data.shape == ():
        data = data.reshape(1)
    return {name: np.asarray(data[name], dtype=float) for name in data.dtype.names}


def max_rel_error(got, want):
    """max |got - want| / max(1, max |want|): relative to the signal's scale, absolute
    for signals below 1."""
    got = np.asarray(got, float)
    want = np.asarray(want, float)
    assert got.shape == want.shape, f"shapes differ: {got.shape} vs {want.shape}"
    scale = max(1.0, float(np.max(np.abs(want))) if want.size else 1.0)
    return float(np.max(np.abs(got - want))) / scale if want.size else 0.0


def assert_close(got, want, tol, what):
    err = max_rel_error(got, want)
    if not err <= tol:
        diff = np.abs(np.asarray(got, float) - np.asarray(want, float))
        i = int(np.argmax(diff))
        raise AssertionError(
            f"{what}: max error {err:.3e} (relative to max(1, max|reference|)) exceeds {tol:.1e}; "
            f"worst at index {i}: got {np.asarray(got).flat[i]!r}, reference {np.asarray(want).flat[i]!r}"
        )
    return err


def toml_value(v):
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError(f"{v} cannot be written to a scenario")
        text = repr(v)
        return text if any(c in text for c in ".eE") else text + ".0"
    return '"' + str(v).replace("\\", "\\\\").replace('"', '\\"') + '"'


def scenario_toml(instances, connections, record, start, stop, step, ordering="gauss-seidel", output_interval=None):
    """A harness scenario file (format of cosim/src/scenario/mod.rs)."""
    lines = [
        'description = "fmpy cross-check"',
        "connections = [" + ", ".join(f'"{a} -> {b}"' for a, b in connections) + "]",
        "record = [" + ", ".join(f'"{r}"' for r in record) + "]",
        "",
        "[experiment]",
        f"start = {toml_value(float(start))}",
        f"stop = {toml_value(float(stop))}",
        f"step = {toml_value(float(step))}",
    ]
    if ordering is not None:
        lines.append(f'ordering = "{ordering}"')
    if output_interval is not None:
        lines.append(f"output_interval = {toml_value(float(output_interval))}")
    for name, fmu, start_values in instances:
        lines += ["", "[[instance]]", f'name = "{name}"', f"fmu = {toml_value(str(fmu))}"]
        if start_values:
            lines.append("start = { " + ", ".join(f"{k} = {toml_value(v)}" for k, v in start_values.items()) + " }")
    return "\n".join(lines) + "\n"
