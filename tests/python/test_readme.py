"""The shell and Python blocks of the README and of the pages under docs/ run as
written, so the documentation cannot drift from what works.

Every ```sh and ```python block of README.md and docs/*.md carries a marker on the line
before it:
- `<!-- readme-test: run -->`: run on its own;
- `<!-- readme-test: continue (why) -->`: a Python block run after the Python block
  before it, in the same interpreter (it uses what that one defines);
- `<!-- readme-test: skip (why) -->`: not run; the reason is required.
A block without a marker fails the test. The blocks run in README order, then page by
page in file-name order (a block continues one of its own page), in a folder
that mirrors the repository root (every top-level entry linked, `target/fmu`, `target/fmi3` and
`target/release/harness` being FMU_DIR, FMI3_DIR and HARNESS), so what they write stays out of the
working tree. `venv/bin/...` is the venv these tests run in: the README's line that
creates `venv` is not run, but the fmpy it pins must be the one of requirements.txt.
A comment `# prints: TEXT` in a block says TEXT is in what the block prints.
"""

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import FMI3_DIR, FMU_DIR, HARNESS, ROOT

PAGES = [ROOT / "README.md"] + sorted((ROOT / "docs").glob("*.md"))
LANGUAGES = {"sh", "python"}
MARK = re.compile(r"^<!--\s*readme-test:\s*(\w+)\s*(.*?)\s*-->$")
VENV_LINE = re.compile(r"^python3 -m venv venv && venv/bin/pip install (\S+)$")
PRINTS = re.compile(r"#\s*prints:\s*(.+?)\s*$", re.MULTILINE)


def readme_blocks(page):
    """(page, first line, language, code, marker, note) of every fenced sh/python
    block of `page`; marker is None when the line before the fence is no marker."""
    text = page.read_text()
    lines = text.splitlines()
    blocks = []
    i = 0
    while i < len(lines):
        fence = re.match(r"^```(\w*)\s*$", lines[i])
        if not fence:
            i += 1
            continue
        end = i + 1
        while end < len(lines) and not lines[end].startswith("```"):
            end += 1
        lang = fence.group(1)
        if lang in LANGUAGES:
            mark = MARK.match(lines[i - 1].strip()) if i > 0 else None
            blocks.append(
                (
                    page.relative_to(ROOT).as_posix(),
                    i + 1,
                    lang,
                    "\n".join(lines[i + 1 : end]) + "\n",
                    mark.group(1) if mark else None,
                    mark.group(2) if mark else "",
                )
            )
        i = end + 1
    return blocks


BLOCKS = [b for page in PAGES for b in readme_blocks(page)]
TO_RUN = [b for b in BLOCKS if b[4] in ("run", "continue")]


def test_every_block_is_marked():
    problems = []
    for page, line, lang, _, mark, note in BLOCKS:
        if mark is None:
            problems.append(f"{page}:{line}: ```{lang} block without a `<!-- readme-test: ... -->` marker")
        elif mark not in ("run", "continue", "skip"):
            problems.append(f"{page}:{line}: marker '{mark}' is none of run, continue, skip")
        elif mark == "skip" and not note:
            problems.append(f"{page}:{line}: a skipped block needs a reason")
        elif mark == "continue" and lang != "python":
            problems.append(f"{page}:{line}: only Python blocks continue another")
    assert not problems, "\n".join(problems)
    assert any(b[0] == "README.md" for b in TO_RUN), "no README block is run"


def _requirement(name):
    for line in (ROOT / "tests" / "python" / "requirements.txt").read_text().splitlines():
        if line.split("==")[0].strip() == name:
            return line.strip()
    raise AssertionError(f"{name} is not in tests/python/requirements.txt")


@pytest.fixture(scope="module")
def root_copy(tmp_path_factory):
    """A folder that looks like the repository root with the FMUs and the harness built,
    and `venv/` standing for the venv these tests run in."""
    for name, path in (("FMU_DIR", FMU_DIR / "PiezoBeam.fmu"), ("HARNESS", HARNESS)):
        if not path.is_file():
            pytest.fail(f"{path} not found (set {name}, or run `cargo xtask fmu` and build the harness)", pytrace=False)
    top = tmp_path_factory.mktemp("root")
    for entry in ROOT.iterdir():
        if entry.name not in ("target", "venv", ".git"):
            (top / entry.name).symlink_to(entry)
    (top / "target" / "release").mkdir(parents=True)
    (top / "target" / "fmu").symlink_to(FMU_DIR.resolve())
    (top / "target" / "fmi3").symlink_to(FMI3_DIR.resolve())
    (top / "target" / "release" / "harness").symlink_to(HARNESS.resolve())
    bin_dir = Path(sys.executable).parent
    (top / "venv" / "bin").mkdir(parents=True)
    for tool in ("python", "fmpy"):
        if not (bin_dir / tool).exists():
            pytest.fail(f"{bin_dir / tool} not found: run the tests in the venv of requirements.txt", pytrace=False)
        (top / "venv" / "bin" / tool).symlink_to(bin_dir / tool)
    return top


def _shell(code):
    """The block's commands, the line that makes `venv` left out (checked instead)."""
    kept = []
    for line in code.splitlines():
        m = VENV_LINE.match(line.strip())
        if m:
            assert m.group(1) == _requirement("fmpy"), (
                f"the README installs {m.group(1)}, the tests run {_requirement('fmpy')}"
            )
            continue
        kept.append(line)
    return "set -eu\n" + "\n".join(kept) + "\n"


def _run(cmd, cwd, label):
    env = dict(os.environ, PYTHONDONTWRITEBYTECODE="1", HARNESS_PROGRESS="off")
    out = subprocess.run(cmd, cwd=cwd, capture_output=True, text=True, timeout=900, env=env)
    assert out.returncode == 0, f"{label} exited with {out.returncode}:\n{out.stdout[-3000:]}\n{out.stderr[-3000:]}"
    return out.stdout


@pytest.mark.parametrize("block", TO_RUN, ids=[f"{b[0]}:{b[1]}-{b[2]}" for b in TO_RUN])
def test_readme_block_runs_as_written(block, root_copy):
    page, line, lang, code, mark, _ = block
    label = f"{page}:{line} ({lang})"
    if lang == "sh":
        stdout = _run(["bash", "-c", _shell(code)], root_copy, label)
    else:
        if mark == "continue":
            before = [b for b in BLOCKS if b[0] == page and b[2] == "python" and b[1] < line]
            assert before, f"{label} continues no Python block of its page"
            code = before[-1][3] + code
        stdout = _run([sys.executable, "-c", code], root_copy, label)
    for want in PRINTS.findall(block[3]):
        assert want in stdout, f"{label} says it prints '{want}'; it printed:\n{stdout}"
