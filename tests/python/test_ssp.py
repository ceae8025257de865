"""`harness export-ssp` writes the closed loop as an SSP 1.0 package that fmpy reads
(and validates against the SSP 1.0 schema), `harness run X.ssp` runs it, and fmpy's
own SSP simulator gives the same result."""

import hashlib
import re
import zipfile
from pathlib import Path

import numpy as np
import pytest
from lxml import etree
from fmpy import read_model_description
from fmpy.ssp.simulation import simulate_ssp
from fmpy.ssp.ssd import find_components, get_connections, read_ssd
from ssp_bindings import parameter_set

import loops as L
import refs
from util import assert_close, read_csv, scenario_toml

pytestmark = pytest.mark.needs_export_ssp

NS = {
    "ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription",
    "ssc": "http://ssp-standard.org/SSP1/SystemStructureCommon",
    "h": "urn:fault-tolerant-vibration-control:harness:1",
}


@pytest.fixture(scope="module")
def paper_ssp(harness, plant_fmu, controller_fmu, tmp_path_factory):
    harness.require("export-ssp")
    out = tmp_path_factory.mktemp("ssp") / "loop.ssp"
    harness.run("export-ssp", "--fmus", Path(plant_fmu).parent, "--output-file", out)
    return out


def _sha(data):
    return hashlib.sha256(data).hexdigest()


def test_exported_loop_has_the_documented_structure(paper_ssp, plant_fmu, controller_fmu):
    ssd = read_ssd(str(paper_ssp))  # validates against SystemStructureDescription.xsd (SSP 1.0)
    assert ssd.version == "1.0"
    components = {c.name: c for c in find_components(ssd.system)}
    assert list(components) == ["plant", "controller"], "components (in stepping order)"
    sources = {"plant": plant_fmu, "controller": controller_fmu}
    with zipfile.ZipFile(paper_ssp) as z:
        for name, c in components.items():
            assert c.type in (None, "application/x-fmu-sharedlibrary")
            with open(sources[name], "rb") as f:
                assert _sha(z.read(c.source)) == _sha(f.read()), f"{c.source} is not the FMU it came from"
    # connectors: each names a variable of its FMU with the matching causality
    for name, c in components.items():
        md = read_model_description(sources[name])
        causality = {v.name: v.causality for v in md.modelVariables}
        for k in c.connectors:
            assert causality.get(k.name) == k.kind, f"{name}.{k.name}: connector kind {k.kind}, FMU causality {causality.get(k.name)}"
    flows = {(a.parent.name + "." + a.name, b.parent.name + "." + b.name) for a, b in get_connections(ssd.system)}
    assert flows == set(L.CONNECTIONS), f"connections {sorted(flows)}"
    # parameter values: the paper's loop on the centre plant, fixed fault, scheduling
    values = {}
    for name, c in components.items():
        for b in c.parameterBindings:
            for ps in b.parameterValues:
                for p in ps.parameters:
                    values[f"{name}.{p.name}"] = (p.type, p.value)
    expected = {f"plant.{k}": v for k, v in L.plant_values("nominal", "fixed").items()}
    for key, want in expected.items():
        typ, got = values[key]
        if key == "plant.fault_mode":
            assert (typ, got) == ("Enumeration", "fixed")
        else:
            assert typ == "Real" and float(got) == pytest.approx(want, rel=1e-15), key
    assert values["controller.mode"] == ("Enumeration", "scheduling")
    # the default experiment and the harness's annotation
    with zipfile.ZipFile(paper_ssp) as z:
        root = etree.fromstring(z.read("SystemStructure.ssd"))
    de = root.find("ssd:DefaultExperiment", NS)
    assert (float(de.get("startTime")), float(de.get("stopTime"))) == (0.0, 10.0)
    exp = de.find("ssd:Annotations/ssc:Annotation/h:Experiment", NS)
    assert float(exp.get("stepSize")) == 1e-4 and exp.get("ordering") == "jacobi", "the study's ordering"


def test_harness_runs_the_ssp_as_it_runs_the_loop(harness, loops, paper_ssp, tmp_path):
    out = tmp_path / "ssp.csv"
    harness.run("run", paper_ssp, "--output-file", out)
    ours = read_csv(out)
    reference = loops.harness_run("nominal", "fixed", "scheduling", ordering="jacobi")
    np.testing.assert_array_equal(ours["time"], reference["time"])
    for name in ("plant.y", "plant.ym", "controller.u", "controller.fault_detected"):
        assert_close(ours[name], reference[name], 1e-12, f"run loop.ssp: {name}")


def test_fmpy_simulates_the_ssp_like_the_harness(harness, plant_fmu, controller_fmu, tmp_path):
    """fmpy's SSP master is Jacobi with time accumulated as t += h; the harness runs
    the same package with ordering jacobi. Over 2 s (the disturbance at 0.5 s): equal
    to 1e-9 relative, the room left for the accumulated time's round-off (1e-13 s)."""
    harness.require("export-ssp")
    stop, h = 2.0, 1e-4
    toml = tmp_path / "jacobi.toml"
    toml.write_text(
        scenario_toml(
            [
                ("plant", plant_fmu, L.plant_values("low_corner", "fixed")),
                ("controller", controller_fmu, {"mode": refs.MODES["passive"]}),
            ],
            L.CONNECTIONS,
            ["plant.y", "plant.ym", "controller.u"],
            0.0,
            stop,
            h,
            ordering="jacobi",
        )
    )
    ssp = tmp_path / "jacobi.ssp"
    harness.run("export-ssp", toml, "--output-file", ssp)
    harness.run("run", ssp, "--output-file", tmp_path / "ssp.csv")
    harness.run("run", toml, "--output-file", tmp_path / "toml.csv")
    ours, scenario = read_csv(tmp_path / "ssp.csv"), read_csv(tmp_path / "toml.csv")
    for name in ("plant.y", "controller.u"):
        assert_close(ours[name], scenario[name], 1e-12, f"scenario vs its SSP: {name}")

    res = simulate_ssp(str(ssp), stop_time=stop, step_size=h, parameter_set=parameter_set(ssp))
    # fmpy's row at t holds the values after the step from t; its accumulated time
    # may add one step at the end
    n = len(ours["time"]) - 1
    assert len(res) in (n, n + 1), f"fmpy made {len(res)} steps, the harness {n}"
    for name in ("plant.y", "plant.ym", "controller.u"):
        assert_close(res[name][:n], ours[name][1:], 1e-9, f"fmpy simulate_ssp vs harness: {name}")
    assert np.max(np.abs(ours["controller.u"])) > 0.1, "the loop did not react to the disturbance"


def test_the_exported_loop_detects_when_the_study_and_fmpy_do(harness, loops, paper_ssp, tmp_path):
    """`harness run loop.ssp`, the Python loop in the study's (Jacobi) ordering and fmpy
    on the package with its bindings detect the fault at the same communication point."""
    out = tmp_path / "ssp.csv"
    harness.run("run", paper_ssp, "--output-file", out)
    ours = read_csv(out)["controller.detection_time"][-1]
    python = loops.python_run("nominal", "fixed", "scheduling", ordering="jacobi")["controller.detection_time"][-1]
    assert ours == python, f"harness run loop.ssp detects at {ours} s, the Python loop (Jacobi) at {python} s"
    res = simulate_ssp(str(paper_ssp), stop_time=5.1, step_size=1e-4, parameter_set=parameter_set(paper_ssp))
    # fmpy accumulates its time (t += h): equal up to that round-off
    fmpy = res["controller.detection_time"][-1]
    assert fmpy == pytest.approx(ours, abs=1e-9), f"fmpy detects at {fmpy} s, harness run loop.ssp at {ours} s"


def _without_ordering(ssp, out):
    """A copy of the package whose annotation names no ordering."""
    with zipfile.ZipFile(ssp) as src, zipfile.ZipFile(out, "w") as dst:
        for item in src.infolist():
            data = src.read(item.filename)
            if item.filename == "SystemStructure.ssd":
                data = re.sub(rb' ordering="[^"]*"', b"", data)
            dst.writestr(item, data)
    return out


@pytest.mark.parametrize("ordering", [None, "jacobi", "gauss-seidel"])
def test_run_says_which_ordering_it_steps_with(harness, plant_fmu, controller_fmu, tmp_path, ordering):
    toml = tmp_path / "loop.toml"
    toml.write_text(
        scenario_toml(
            [("plant", plant_fmu, {}), ("controller", controller_fmu, {})],
            L.CONNECTIONS,
            ["plant.y"],
            0.0,
            0.01,
            1e-4,  # the step the controller's envelope describes
            ordering=ordering,
        )
    )
    ssp = tmp_path / "loop.ssp"
    harness.run("export-ssp", toml, "--output-file", ssp)
    runs = {toml: ordering, ssp: ordering or "gauss-seidel"}  # the package states what its scenario ran with
    if ordering is None:
        runs[_without_ordering(ssp, tmp_path / "bare.ssp")] = None
    for path, stated in runs.items():
        out = harness.run("run", path, "--output-file", tmp_path / "out.csv").stdout
        if stated is None:
            assert "ordering: gauss-seidel (the default" in out, f"{path.name}: {out}"
        else:
            assert f"ordering: {stated}\n" in out, f"{path.name}: {out}"
