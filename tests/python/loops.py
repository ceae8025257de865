"""The paper's loop run two ways, each run computed once per test run: by `harness run`
on a scenario file, and by the Python master of cosim.py on the same binaries."""

import cosim
import refs
from util import read_csv, scenario_toml

RECORD = [
    "plant.y",
    "plant.ym",
    "plant.ka",
    "controller.u",
    "controller.fault_detected",
    "controller.active_controller",
    "controller.threshold",
    "controller.residual",
    "controller.detection_time",
]
CONNECTIONS = [("plant.ym", "controller.ym"), ("controller.u", "plant.u")]
PLANTS = {"nominal": refs.NOMINAL, "low_corner": refs.LOW_CORNER, "high_corner": refs.HIGH_CORNER}
OUTPUT_INTERVAL = 1e-3
# The harness reads the tolerance of the first FMU's default experiment into
# fmi2SetupExperiment (cosim/src/scenario/).
TOLERANCE = 1e-6


def plant_values(plant, case):
    """The plant's start values of one study job (harness/src/paper.rs plant_values)."""
    return {
        **PLANTS[plant],
        "disturbance_amplitude": refs.DISTURBANCE,
        "disturbance_time": refs.DISTURBANCE_TIME,
        **refs.FAULT_CASES[case],
    }


class Loops:
    def __init__(self, harness, plant_fmu, controller_fmu, workdir):
        self.harness = harness
        self.plant_fmu = plant_fmu
        self.controller_fmu = controller_fmu
        self.workdir = workdir
        self._harness = {}
        self._python = {}

    def scenario(self, plant, case, mode, stop, step, ordering):
        return scenario_toml(
            [
                ("plant", self.plant_fmu, plant_values(plant, case)),
                ("controller", self.controller_fmu, {"mode": refs.MODES[mode]}),
            ],
            CONNECTIONS,
            RECORD,
            0.0,
            stop,
            step,
            ordering=ordering,
            output_interval=OUTPUT_INTERVAL,
        )

    def harness_run(self, plant, case, mode, stop=10.0, step=1e-4, ordering="gauss-seidel"):
        key = (plant, case, mode, stop, step, ordering)
        if key not in self._harness:
            name = "-".join(str(k) for k in key).replace(".", "_")
            toml = self.workdir / f"{name}.toml"
            csv = self.workdir / f"{name}.csv"
            toml.write_text(self.scenario(plant, case, mode, stop, step, ordering))
            self.harness.run("run", toml, "--output-file", csv)
            self._harness[key] = read_csv(csv)
        return self._harness[key]

    def python_run(self, plant, case, mode, stop=10.0, step=1e-4, ordering="gauss-seidel"):
        key = (plant, case, mode, stop, step, ordering)
        if key not in self._python:
            system = cosim.loop_system(
                self.plant_fmu, self.controller_fmu, plant_values(plant, case), refs.MODES[mode],
                ordering=ordering, probes=RECORD,
            )
            rows, seconds = cosim.run(
                system, 0.0, stop, step, RECORD, output_interval=OUTPUT_INTERVAL, tolerance=TOLERANCE
            )
            table = {"time": rows[:, 0]}
            for j, name in enumerate(RECORD):
                table[name] = rows[:, j + 1]
            table["_seconds"] = seconds
            self._python[key] = table
        return self._python[key]
