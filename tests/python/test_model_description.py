"""fmpy reads both FMUs as their documentation describes them: no validation
problem, the documented variables, units, start values and capability flags; and
the checker behind these tests catches a description that regresses."""

import subprocess
import sys
import zipfile

import pytest
from fmpy import dump, read_model_description
from fmpy.validation import validate_fmu

import interface


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_fmpy_validate_finds_no_problems(which, request):
    path = request.getfixturevalue(f"{which}_fmu")
    problems = validate_fmu(path)
    assert problems == [], f"fmpy validate {path}:\n" + "\n".join(problems)


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_fmpy_command_line_validate_and_info(which, request):
    path = request.getfixturevalue(f"{which}_fmu")
    out = subprocess.run([sys.executable, "-m", "fmpy", "validate", path], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0 and "No problems found" in out.stdout, out.stdout + out.stderr
    info = subprocess.run([sys.executable, "-m", "fmpy", "info", path], capture_output=True, text=True, timeout=120)
    assert info.returncode == 0, info.stderr
    model = "PiezoBeam" if which == "plant" else "SchedulingQFT"
    assert model in info.stdout


def test_plant_interface(plant_fmu):
    problems = interface.check(plant_fmu, "PiezoBeam", interface.PLANT, interface.PLANT_ENUMS, interface.PLANT_STATES)
    assert problems == [], "PiezoBeam.fmu departs from its documented interface:\n" + "\n".join(problems)


def test_controller_interface(controller_fmu):
    problems = interface.check(controller_fmu, "SchedulingQFT", interface.CONTROLLER, interface.CONTROLLER_ENUMS)
    assert problems == [], "SchedulingQFT.fmu departs from its documented interface:\n" + "\n".join(problems)


def test_connected_variables_agree(plant_fmu, controller_fmu):
    """Every connection of the loop joins an output to an input of the same type and
    unit (the harness copies values without converting them)."""
    mds = {"plant": read_model_description(plant_fmu), "controller": read_model_description(controller_fmu)}
    problems = []
    for a, b in interface.CONNECTIONS:
        (ia, na), (ib, nb) = a.split("."), b.split(".")
        va = next(v for v in mds[ia].modelVariables if v.name == na)
        vb = next(v for v in mds[ib].modelVariables if v.name == nb)
        if (va.causality, vb.causality) != ("output", "input"):
            problems.append(f"{a} -> {b}: causalities {va.causality} -> {vb.causality}")
        if va.type != vb.type:
            problems.append(f"{a} -> {b}: types {va.type} -> {vb.type}")
        if va.unit != vb.unit:
            problems.append(f"{a} -> {b}: units {va.unit!r} -> {vb.unit!r}")
    assert problems == [], "the loop's connections are inconsistent:\n" + "\n".join(problems)


@pytest.mark.parametrize("which", ["plant", "controller"])
def test_dump_shows_the_documented_inputs_and_outputs(which, request, capsys):
    """`fmpy dump` (what a user sees first) lists each input and output with its unit."""
    path = request.getfixturevalue(f"{which}_fmu")
    expected = interface.PLANT if which == "plant" else interface.CONTROLLER
    dump(path)
    text = capsys.readouterr().out
    section = text.split("Variables (input, output)", 1)[1].splitlines()
    rows = {}
    for line in section:
        parts = line.split()
        if len(parts) >= 2 and parts[1] in ("input", "output"):
            rows[parts[0]] = line
    problems = []
    for name, (causality, _, _, unit, _) in expected.items():
        if causality not in ("input", "output"):
            continue
        line = rows.get(name)
        if line is None:
            problems.append(f"{name} ({causality}) is not listed")
        elif unit is not None and f" {unit} " not in f"{line} ":
            problems.append(f"{name}: unit {unit} not shown in: {line.strip()}")
    assert problems == [], f"fmpy dump {path}:\n" + "\n".join(problems)


# --- the checker catches regressions -------------------------------------------------


def _patched_copy(src, dst, old, new):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        for item in zin.infolist():
            data = zin.read(item.filename)
            if item.filename == "modelDescription.xml":
                text = data.decode("utf-8")
                assert old in text, f"'{old}' not found in the modelDescription.xml of {src}"
                data = text.replace(old, new, 1).encode("utf-8")
            zout.writestr(item, data)
    return str(dst)


def _variable_block(path, name):
    with zipfile.ZipFile(path) as z:
        text = z.read("modelDescription.xml").decode("utf-8")
    start = text.index(f'<ScalarVariable name="{name}"')
    end = text.index("</ScalarVariable>", start)
    return text[start:end]


@pytest.mark.parametrize(
    "what, edit",
    [
        ("a wrong unit on y", lambda block: block.replace('unit="mm"', 'unit="m"')),
        ("y turned into a local", lambda block: block.replace('causality="output"', 'causality="local"')),
        ("a wrong documented start of k", lambda block: block.replace('start="0.5"', 'start="0.6"')),
    ],
)
def test_checker_rejects_a_regressed_description(plant_fmu, tmp_path, what, edit):
    name = "k" if "start of k" in what else "y"
    block = _variable_block(plant_fmu, name)
    patched = _patched_copy(plant_fmu, tmp_path / "PiezoBeam.fmu", block, edit(block))
    problems = interface.check(patched, "PiezoBeam", interface.PLANT, interface.PLANT_ENUMS, interface.PLANT_STATES)
    assert problems, f"the interface check did not notice {what}"
