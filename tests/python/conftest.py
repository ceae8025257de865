"""Shared fixtures of the fmpy cross-checks.

Paths (override with environment variables):
- FMU_DIR: folder holding PiezoBeam.fmu and SchedulingQFT.fmu (default target/fmu,
  written by `cargo xtask fmu`);
- FMI3_DIR: the same for the FMI 3.0 FMUs (default target/fmi3, written alongside);
- HARNESS: the harness binary (default target/release/harness).

The toy FMUs (cosim/tests/support/toy.c, FMI 2.0, and toy3.c, FMI 3.0: hand-written
C models) are built with gcc into a temporary folder once per test run.

A test that needs an artefact that is not there fails with a message saying how to
make it; nothing is skipped silently.
"""

import os
import subprocess
import sys
from pathlib import Path

import pytest

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT / "python"))  # the helpers the README imports

FMU_DIR = Path(os.environ.get("FMU_DIR", ROOT / "target" / "fmu"))
FMI3_DIR = Path(os.environ.get("FMI3_DIR", ROOT / "target" / "fmi3"))
HARNESS = Path(os.environ.get("HARNESS", ROOT / "target" / "release" / "harness"))
BENCH_DIR = Path(os.environ.get("BENCH_DIR", ROOT / "target" / "bench"))


def _require_fmu(name, folder=FMU_DIR, variable="FMU_DIR"):
    path = folder / name
    if not path.is_file():
        pytest.fail(
            f"{path} not found: run `cargo xtask fmu` first (or point {variable} at a folder holding {name})",
            pytrace=False,
        )
    return str(path)


@pytest.fixture(scope="session")
def toy3_fmu(tmp_path_factory):
    """Path of the FMI 3.0 toy FMU, compiled from C by gcc (tests/python/toy.py)."""
    import toy

    try:
        return str(toy.build3(tmp_path_factory.mktemp("toy3")))
    except RuntimeError as e:
        pytest.fail(str(e), pytrace=False)


@pytest.fixture(scope="session")
def plant_fmu():
    """Path of PiezoBeam.fmu."""
    return _require_fmu("PiezoBeam.fmu")


@pytest.fixture(scope="session")
def controller_fmu():
    """Path of SchedulingQFT.fmu."""
    return _require_fmu("SchedulingQFT.fmu")


@pytest.fixture(scope="session")
def plant_fmu3():
    """Path of the FMI 3.0 PiezoBeam.fmu."""
    return _require_fmu("PiezoBeam.fmu", FMI3_DIR, "FMI3_DIR")


@pytest.fixture(scope="session")
def controller_fmu3():
    """Path of the FMI 3.0 SchedulingQFT.fmu."""
    return _require_fmu("SchedulingQFT.fmu", FMI3_DIR, "FMI3_DIR")


@pytest.fixture(scope="session")
def toy_fmu(tmp_path_factory):
    """Path of the toy FMU, compiled from C by gcc (tests/python/toy.py)."""
    import toy

    try:
        return str(toy.build(tmp_path_factory.mktemp("toy")))
    except RuntimeError as e:
        pytest.fail(str(e), pytrace=False)


class Harness:
    """The harness command line."""

    def __init__(self, path):
        self.path = Path(path)
        self._commands = None

    def commands(self):
        """Subcommand names listed by `harness --help`."""
        if self._commands is None:
            out = subprocess.run([str(self.path), "--help"], capture_output=True, text=True, timeout=60)
            names = []
            in_commands = False
            for line in out.stdout.splitlines():
                if line.strip().lower().startswith("commands:"):
                    in_commands = True
                    continue
                if in_commands:
                    if not line.startswith("  "):
                        in_commands = False
                        continue
                    names.append(line.split()[0])
            self._commands = names
        return self._commands

    def require(self, *words):
        """Fails the test unless `harness WORDS... --help` exists."""
        if words[0] not in self.commands():
            pytest.fail(
                f"`harness {' '.join(words)}` does not exist in {self.path} "
                f"(its commands: {', '.join(self.commands())}); this test checks that command",
                pytrace=False,
            )
        if len(words) > 1:
            out = subprocess.run(
                [str(self.path), *words, "--help"], capture_output=True, text=True, timeout=60
            )
            if out.returncode != 0:
                pytest.fail(
                    f"`harness {' '.join(words)}` does not exist in {self.path}: {out.stderr.strip()}",
                    pytrace=False,
                )

    def run(self, *args, cwd=None, expect_ok=True, timeout=600):
        """Runs the harness; a failure fails the test with its stderr."""
        cmd = [str(self.path), *map(str, args)]
        out = subprocess.run(cmd, capture_output=True, text=True, cwd=cwd, timeout=timeout)
        if expect_ok and out.returncode != 0:
            pytest.fail(
                f"`{' '.join(cmd)}` exited with {out.returncode}:\n{out.stderr.strip()}",
                pytrace=False,
            )
        return out


@pytest.fixture(scope="session")
def harness():
    if not HARNESS.is_file():
        pytest.fail(
            f"{HARNESS} not found: run `cargo build --release -p harness` (or set HARNESS)",
            pytrace=False,
        )
    return Harness(HARNESS)


@pytest.fixture(scope="session")
def bench_dir():
    BENCH_DIR.mkdir(parents=True, exist_ok=True)
    return BENCH_DIR


@pytest.fixture(scope="session")
def loops(harness, plant_fmu, controller_fmu, tmp_path_factory):
    """Runs of the paper's loop by the harness and by the Python master, cached."""
    from loops import Loops

    return Loops(harness, plant_fmu, controller_fmu, tmp_path_factory.mktemp("loops"))


@pytest.fixture(scope="session")
def loops3(plant_fmu3, controller_fmu3, tmp_path_factory):
    """Runs of the paper's loop by the Python master on the FMI 3.0 FMUs, cached."""
    from loops import Loops

    return Loops(None, plant_fmu3, controller_fmu3, tmp_path_factory.mktemp("loops3"))
