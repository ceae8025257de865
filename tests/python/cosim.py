"""A co-simulation master on fmpy's FMU2Slave and FMU3Slave that repeats the
harness's loop call for call (cosim/src/master/, cosim/src/experiment/); an FMI 3.0
FMU gets the same calls in FMI 3.0's names (its experiment arrives with
fmi3EnterInitializationMode, after the start values):

- instantiate every instance, fmi2SetupExperiment(tolerance, start, stop), set the
  start values one by one in the order given;
- fmi2EnterInitializationMode on each instance in declaration order, then
  fmi2ExitInitializationMode on each, then read every instance's outputs;
- macro step t_k -> t_k+1 with t_k = start + k h, passing the nominal step h to
  fmi2DoStep (only a shorter last step passes t_k+1 - t_k):
  Gauss-Seidel: per instance in order: set its connected inputs from the latest
  values, fmi2DoStep(t_k, h), read its outputs;
  Jacobi: all set and step with the values of t_k, then all outputs are read;
- record at t_0, then at the first communication point at or past each multiple of
  the output interval (every point without one), and at the stop time.
"""

import shutil
import time as clock
from ctypes import byref

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave, fmi2Boolean, fmi2Integer, fmi2Real, fmi2True, fmi2ValueReference
from fmpy.fmi3 import FMU3Slave, fmi3Boolean, fmi3Float64, fmi3Int32, fmi3Int64


class Fmi2:
    """The FMI 2.0 calls of the master."""

    slave = FMU2Slave
    # variable type -> (C type, getter, setter)
    wires = {
        "Real": (fmi2Real, "fmi2GetReal", "fmi2SetReal"),
        "Integer": (fmi2Integer, "fmi2GetInteger", "fmi2SetInteger"),
        "Boolean": (fmi2Boolean, "fmi2GetBoolean", "fmi2SetBoolean"),
    }

    @staticmethod
    def wire(var_type):
        """The key of `wires` a variable is exchanged as: Enumerations as Integers."""
        return "Integer" if var_type == "Enumeration" else var_type

    @staticmethod
    def before_start_values(fmu, tolerance, start, stop):
        fmu.setupExperiment(tolerance=tolerance, startTime=start, stopTime=stop)

    @staticmethod
    def enter_initialization_mode(fmu, tolerance, start, stop):
        fmu.enterInitializationMode()

    @staticmethod
    def access(f):
        """`f(c, vr, n, values)` of a getter or setter."""
        return f

    @staticmethod
    def do_step(fmu):
        """fmi2DoStep and its arguments after (c, t, h)."""
        return fmu.fmi2DoStep, (fmi2True,)


class Fmi3:
    """The FMI 3.0 calls of the master."""

    slave = FMU3Slave
    wires = {
        "Float64": (fmi3Float64, "fmi3GetFloat64", "fmi3SetFloat64"),
        "Int32": (fmi3Int32, "fmi3GetInt32", "fmi3SetInt32"),
        "Enumeration": (fmi3Int64, "fmi3GetInt64", "fmi3SetInt64"),
        "Boolean": (fmi3Boolean, "fmi3GetBoolean", "fmi3SetBoolean"),
    }

    @staticmethod
    def wire(var_type):
        return var_type

    @staticmethod
    def before_start_values(fmu, tolerance, start, stop):
        pass

    @staticmethod
    def enter_initialization_mode(fmu, tolerance, start, stop):
        fmu.enterInitializationMode(tolerance=tolerance, startTime=start, stopTime=stop)

    @staticmethod
    def access(f):
        """`f(c, vr, n, values)` of a getter or setter, nValues = n."""
        return lambda c, vr, n, values: f(c, vr, n, values, n)

    @staticmethod
    def do_step(fmu):
        """fmi3DoStep and its arguments after (c, t, h), the out-arguments
        preallocated."""
        outs = (fmi3Boolean(), fmi3Boolean(), fmi3Boolean(), fmi3Float64())
        return fmu.fmi3DoStep, (fmi3Boolean(True), *(byref(o) for o in outs))


def api(md):
    """Fmi2 or Fmi3, as the model description's fmiVersion says."""
    return Fmi3 if md.fmiVersion.startswith("3.") else Fmi2


class Instance:
    def __init__(self, name, fmu_path, start_values=()):
        self.name = name
        self.path = str(fmu_path)
        self.md = read_model_description(self.path)
        self.api = api(self.md)
        self.variables = {v.name: v for v in self.md.modelVariables}
        self.start_values = list(start_values.items()) if isinstance(start_values, dict) else list(start_values)
        for n, _ in self.start_values:
            if n not in self.variables:
                raise KeyError(f"instance {name}: {self.md.modelName} has no variable '{n}'")
        self.unzipdir = None
        self.fmu = None

    def var(self, name):
        try:
            return self.variables[name]
        except KeyError:
            raise KeyError(f"instance {self.name}: {self.md.modelName} has no variable '{name}'") from None

    def open(self, tolerance, start, stop):
        self.unzipdir = extract(self.path)
        self.fmu = self.api.slave(
            guid=self.md.guid,
            unzipDirectory=self.unzipdir,
            modelIdentifier=self.md.coSimulation.modelIdentifier,
            instanceName=self.name,
        )
        self.fmu.instantiate()
        self.api.before_start_values(self.fmu, tolerance, start, stop)
        for n, value in self.start_values:
            v = self.var(n)
            if self.api.wire(v.type) in self.api.wires:
                ctype, _, setter = self.api.wires[self.api.wire(v.type)]
                vr = (fmi2ValueReference * 1)(v.valueReference)
                convert = float if ctype in (fmi2Real, fmi3Float64) else int
                values = (ctype * 1)(convert(value))
                self.api.access(getattr(self.fmu, setter))(self.fmu.component, vr, 1, values)
            else:
                self.fmu.setString([v.valueReference], [str(value)])

    def enter_initialization_mode(self, tolerance, start, stop):
        self.api.enter_initialization_mode(self.fmu, tolerance, start, stop)

    def close(self):
        if self.fmu is not None:
            self.fmu.terminate()
            self.fmu.freeInstance()
            self.fmu = None
        if self.unzipdir is not None:
            shutil.rmtree(self.unzipdir, ignore_errors=True)
            self.unzipdir = None


class _Block:
    """One typed get or set call: preallocated value references and values."""

    def __init__(self, api, wire, vrs):
        self.wire = wire
        ctype, self.getter, self.setter = api.wires[wire]
        self.n = len(vrs)
        self.vr = (fmi2ValueReference * self.n)(*vrs)
        self.values = (ctype * self.n)()


class System:
    """Instances coupled output -> input, stepped like the harness."""

    def __init__(self, instances, connections, probes=(), ordering="gauss-seidel"):
        if ordering not in ("gauss-seidel", "jacobi"):
            raise ValueError(f"unknown ordering '{ordering}'")
        self.instances = list(instances)
        self.by_name = {i.name: i for i in self.instances}
        self.ordering = ordering
        self.connections = [self._resolve_pair(c) for c in connections]
        self.probes = list(probes)
        # outputs read after each step: connected outputs and probes
        self.reads = {i.name: {} for i in self.instances}
        for (fi, fv), _ in self.connections:
            self._add_read(fi, fv)
        for p in self.probes:
            self._add_read(*self._resolve(p))

    def _resolve(self, qualified):
        inst, _, var = qualified.partition(".")
        if inst not in self.by_name or not var:
            raise KeyError(f"'{qualified}' is not of the form instance.variable of this system")
        return inst, self.by_name[inst].var(var)

    def _resolve_pair(self, pair):
        a, b = pair
        return self._resolve(a), self._resolve(b)

    def _add_read(self, inst, v):
        wire = self.by_name[inst].api.wire(v.type)
        self.reads[inst].setdefault(wire, [])
        if v.valueReference not in self.reads[inst][wire]:
            self.reads[inst][wire].append(v.valueReference)

    def _prepare(self):
        self.get_blocks = {}
        self.slot = {}
        for inst in self.instances:
            blocks = []
            for wire, vrs in self.reads[inst.name].items():
                b = _Block(inst.api, wire, vrs)
                blocks.append(b)
                for j, vr in enumerate(vrs):
                    self.slot[(inst.name, wire, vr)] = (b, j)
            self.get_blocks[inst.name] = blocks
        self.set_blocks = {}
        for inst in self.instances:
            by_wire = {}
            for (fi, fv), (ti, tv) in self.connections:
                if ti != inst.name:
                    continue
                wire = inst.api.wire(tv.type)
                source_wire = self.by_name[fi].api.wire(fv.type)
                by_wire.setdefault(wire, []).append((tv.valueReference, self.slot[(fi, source_wire, fv.valueReference)]))
            blocks = []
            for wire, items in by_wire.items():
                b = _Block(inst.api, wire, [vr for vr, _ in items])
                b.sources = [src for _, src in items]
                blocks.append(b)
            self.set_blocks[inst.name] = blocks
        self.calls = {}
        for inst in self.instances:
            f = inst.fmu
            self.calls[inst.name] = (
                f.component,
                [(inst.api.access(getattr(f, b.setter)), b) for b in self.set_blocks[inst.name]],
                inst.api.do_step(f),
                [(inst.api.access(getattr(f, b.getter)), b) for b in self.get_blocks[inst.name]],
            )

    def initialize(self, start, stop, tolerance=None):
        for inst in self.instances:
            inst.open(tolerance, start, stop)
        for inst in self.instances:
            inst.enter_initialization_mode(tolerance, start, stop)
        for inst in self.instances:
            inst.fmu.exitInitializationMode()
        self._prepare()
        for inst in self.instances:
            self._get(inst.name)

    def _set(self, name):
        c, sets, _, _ = self.calls[name]
        for f, b in sets:
            for j, (src, k) in enumerate(b.sources):
                b.values[j] = src.values[k]
            f(c, b.vr, b.n, b.values)

    def _get(self, name):
        c, _, _, gets = self.calls[name]
        for f, b in gets:
            f(c, b.vr, b.n, b.values)

    def step(self, t, h):
        names = [i.name for i in self.instances]
        if self.ordering == "gauss-seidel":
            for n in names:
                self._set(n)
                c, _, (do_step, tail), _ = self.calls[n]
                do_step(c, t, h, *tail)
                self._get(n)
        else:
            for n in names:
                self._set(n)
                c, _, (do_step, tail), _ = self.calls[n]
                do_step(c, t, h, *tail)
            for n in names:
                self._get(n)

    def value(self, qualified):
        inst, v = self._resolve(qualified)
        b, j = self.slot[(inst, self.by_name[inst].api.wire(v.type), v.valueReference)]
        x = b.values[j]
        return float(x)

    def close(self):
        for inst in self.instances:
            inst.close()


def run(system, start, stop, step, record, output_interval=None, tolerance=None):
    """Runs `system` like `harness run`; returns (rows, seconds spent stepping)."""
    n = round((stop - start) / step)
    if abs(n * step - (stop - start)) > 1e-9 * max(abs(stop - start), step):
        raise ValueError(f"[{start}, {stop}] is not a whole number of steps of {step}")
    system.initialize(start, stop, tolerance)
    try:
        rows = [[start] + [system.value(r) for r in record]]
        eps = 1e-9 * step
        next_output = 1
        began = clock.perf_counter()
        for k in range(n):
            t = start + k * step
            t1 = stop if k + 1 >= n else start + (k + 1) * step
            # the nominal step; only a shorter last step differs
            h = step if (k + 1 < n or abs(t1 - t - step) <= 1e-9 * step) else t1 - t
            system.step(t, h)
            if output_interval is None:
                rows.append([t1] + [system.value(r) for r in record])
            else:
                due = start + next_output * output_interval
                if t1 + eps >= due:
                    rows.append([t1] + [system.value(r) for r in record])
                    while start + next_output * output_interval <= t1 + eps:
                        next_output += 1
        spent = clock.perf_counter() - began
        # the stop time is always an output point
        if rows[-1][0] != t1:
            rows.append([t1] + [system.value(r) for r in record])
    finally:
        system.close()
    return np.array(rows, dtype=float), spent


def loop_system(plant_fmu, controller_fmu, plant_values, mode, ordering="gauss-seidel", probes=()):
    """The paper's two-instance loop (harness/src/paper.rs job_spec)."""
    plant = Instance("plant", plant_fmu, plant_values)
    controller = Instance("controller", controller_fmu, {"mode": mode})
    return System(
        [plant, controller],
        [("plant.ym", "controller.ym"), ("controller.u", "plant.u")],
        probes=probes,
        ordering=ordering,
    )
