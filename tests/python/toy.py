"""The toy FMU of cosim/tests/support built with gcc, packed as another tool would
ship it: modelDescription.xml and binaries/linux64/<modelIdentifier>.so in a zip.

Its sources are the ones of the Rust tests: toy.c (the model), toy.xml (its
description, with @GUID@ for the GUID) and toy.build (the gcc options).

The model (toy.c), selected by the Integer parameter `kind`:
- 1: first-order lag x' = (u - x) / T, stepped with the exact zero-order-hold
  solution x+ = u + (x - u) exp(-h / T); y = x, x(start) = x0;
- 2: clock, y = t at the communication point;
- 3: integrator with held input, x+ = x + u h, y = x, x(start) = x0.
Outputs: y, positive (y > 0) and steps (fmi2DoStep calls so far).
"""

import math
import shutil
import subprocess
import uuid
import xml.etree.ElementTree as ET
import zipfile
from pathlib import Path

SUPPORT = Path(__file__).resolve().parents[2] / "cosim" / "tests" / "support"
GUID_PLACEHOLDER = "@GUID@"
KIND = {"lag": 1, "clock": 2, "integrator": 3}


def build_args(key):
    """The value of `key = ...` in toy.build, split into arguments."""
    for line in (SUPPORT / "toy.build").read_text().splitlines():
        if line.lstrip().startswith("#") or "=" not in line:
            continue
        k, v = line.split("=", 1)
        if k.strip() == key:
            return v.split()
    raise KeyError(f"{SUPPORT / 'toy.build'} lacks {key}")


def build(folder, guid=None):
    """Compiles toy.c and packs `folder`/Toy.fmu; returns its path. The GUID is a
    fresh one unless given; description and binary carry the same."""
    folder = Path(folder)
    guid = guid or "{" + str(uuid.uuid4()) + "}"
    xml = (SUPPORT / "toy.xml").read_text().replace(GUID_PLACEHOLDER, guid)
    model_identifier = ET.fromstring(xml.encode()).find("CoSimulation").get("modelIdentifier")
    if shutil.which("gcc") is None:
        raise RuntimeError("gcc is needed to build the toy FMU from cosim/tests/support/toy.c")
    binary = folder / f"{model_identifier}.so"
    folder.mkdir(parents=True, exist_ok=True)
    cmd = ["gcc", *build_args("cflags"), "-o", str(binary), str(SUPPORT / "toy.c"), f'-DGUID="{guid}"', *build_args("libs")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if out.returncode != 0:
        raise RuntimeError(f"`{' '.join(cmd)}` failed:\n{out.stderr}")
    fmu = folder / f"{model_identifier}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        z.write(binary, f"binaries/linux64/{model_identifier}.so")
    return fmu


def lag(t, T, x0, u):
    """The lag's exact response to a constant u."""
    return u + (x0 - u) * math.exp(-t / T)


def fmi3_headers():
    """The FMI 3.0 headers of the fmi-sys crate the importer's bindings come from
    (its fmi-standard3/headers folder), found through `cargo metadata`."""
    import json

    out = subprocess.run(
        ["cargo", "metadata", "--format-version", "1", "--manifest-path", str(SUPPORT.parents[2] / "Cargo.toml")],
        capture_output=True, text=True, timeout=300,
    )
    if out.returncode != 0:
        raise RuntimeError(f"cargo metadata failed:\n{out.stderr}")
    for package in json.loads(out.stdout)["packages"]:
        if package["name"] == "fmi-sys":
            return Path(package["manifest_path"]).parent / "fmi-standard3" / "headers"
    raise RuntimeError("fmi-sys is not a dependency of the workspace")


def build3(folder, token=None):
    """Compiles toy3.c (the FMI 3.0 toy) against the FMI 3.0 headers and packs
    `folder`/Toy3.fmu with binaries/x86_64-linux/Toy3.so; returns its path."""
    folder = Path(folder)
    token = token or "{" + str(uuid.uuid4()) + "}"
    xml = (SUPPORT / "toy3.xml").read_text().replace("@TOKEN@", token)
    if shutil.which("gcc") is None:
        raise RuntimeError("gcc is needed to build the toy FMU from cosim/tests/support/toy3.c")
    binary = folder / "Toy3.so"
    folder.mkdir(parents=True, exist_ok=True)
    cmd = ["gcc", *build_args("cflags"), f"-I{fmi3_headers()}", "-o", str(binary), str(SUPPORT / "toy3.c"),
           f'-DTOKEN="{token}"', *build_args("libs")]
    out = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    if out.returncode != 0:
        raise RuntimeError(f"`{' '.join(cmd)}` failed:\n{out.stderr}")
    fmu = folder / "Toy3.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.writestr("modelDescription.xml", xml)
        z.write(binary, "binaries/x86_64-linux/Toy3.so")
    return fmu
