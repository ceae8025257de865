"""The interface each FMU documents: variables (causality, variability, type, unit,
documented start value), capability flags and default experiment, and a checker that
lists every way an FMU's modelDescription.xml departs from it."""

import math

from fmpy import read_model_description, supported_platforms

# Displacements (tip, disturbance, threshold) are in mm throughout the loop, as the
# plant's gain k is in mm/V: a connected output and input must agree.
MM = "mm"

P, I, O, L = "parameter", "input", "output", "local"
FIX, CON, DIS = "fixed", "continuous", "discrete"
R, INT, B, E = "Real", "Integer", "Boolean", "Enumeration"

# name: (causality, variability, type, unit, start)
PLANT = {
    "k": (P, FIX, R, "mm/V", 0.5),
    "w1": (P, FIX, R, "rad/s", 33.0),
    "w2": (P, FIX, R, "rad/s", 122.15),
    "w3": (P, FIX, R, "rad/s", 75.75),
    "z1": (P, FIX, R, None, 0.037),
    "z2": (P, FIX, R, None, 0.1),
    "z3": (P, FIX, R, None, 0.0545),
    "disturbance_amplitude": (P, FIX, R, MM, 0.1),
    "disturbance_time": (P, FIX, R, "s", 0.5),
    "fault_mode": (P, FIX, E, None, 2),
    "fault_start": (P, FIX, R, "s", 5.0),
    "fault_end": (P, FIX, R, "s", 6.0),
    "ka_start": (P, FIX, R, None, 0.5),
    "ka_end": (P, FIX, R, None, 0.5),
    "ks_start": (P, FIX, R, None, 0.5),
    "ks_end": (P, FIX, R, None, 0.5),
    "noise_sigma": (P, FIX, R, MM, 0.0),
    "noise_seed": (P, FIX, INT, None, 0),
    "u": (I, CON, R, "V", 0.0),
    "d": (I, CON, R, MM, 0.0),
    "ka_ext": (I, CON, R, None, 1.0),
    "ks_ext": (I, CON, R, None, 1.0),
    "y": (O, CON, R, MM, None),
    "ym": (O, CON, R, MM, None),
    "ka": (O, CON, R, None, None),
    "ks": (O, CON, R, None, None),
    "u_applied": (O, CON, R, "V", None),
    # Model Exchange: the beam's continuous states and their derivatives
    **{f"x{i}": (L, CON, R, None, None) for i in range(1, 5)},
    **{f"der(x{i})": (L, CON, R, None, None) for i in range(1, 5)},
}
# state -> its derivative, each listed in ModelStructure/Derivatives
PLANT_STATES = {f"x{i}": f"der(x{i})" for i in range(1, 5)}
PLANT_ENUMS = {"fault_mode": {"none": 1, "fixed": 2, "ramp": 3}}

CONTROLLER = {
    "u": (O, CON, R, "V", None),
    "fault_detected": (O, DIS, B, None, None),
    "active_controller": (O, DIS, INT, None, None),
    "threshold": (O, CON, R, MM, None),
    "residual": (O, CON, R, MM, None),
    "detection_time": (O, DIS, R, "s", None),
    "ym": (I, CON, R, MM, 0.0),
    "r": (I, CON, R, MM, 0.0),
    "mode": (P, FIX, E, None, 3),
    "gain_nominal": (P, FIX, R, None, 13.5),
    "gain_faulty": (P, FIX, R, None, 83.0),
    "zero1_w": (P, FIX, R, "rad/s", 27.89),
    "zero1_zeta": (P, FIX, R, None, 0.1992),
    "zero2_w": (P, FIX, R, "rad/s", 233.5),
    "zero2_zeta": (P, FIX, R, None, 0.189),
    "pole1_w": (P, FIX, R, "rad/s", 188.0),
    "pole1_zeta": (P, FIX, R, None, 0.3126),
    "pole2_w": (P, FIX, R, "rad/s", 3490.0),
    "pole2_zeta": (P, FIX, R, None, 0.6715),
    "integrator": (P, FIX, B, None, True),
    "disturbance_amplitude": (P, FIX, R, MM, 0.1),
    "disturbance_time": (P, FIX, R, "s", 0.5),
}
CONTROLLER_ENUMS = {"mode": {"fault_free": 1, "passive": 2, "scheduling": 3}}

# The loop's connections: (output of the plant or controller, input it drives).
CONNECTIONS = [("plant.ym", "controller.ym"), ("controller.u", "plant.u")]

COMMON_FLAGS = {
    "canHandleVariableCommunicationStepSize": True,
    "canInterpolateInputs": False,
    "needsExecutionTool": False,
    # the Monte Carlo study runs many instances of each FMU in one process
    "canBeInstantiatedOnlyOncePerProcess": False,
    "canGetAndSetFMUstate": True,
}
DEFAULT_EXPERIMENT = {"startTime": 0.0, "stopTime": 10.0, "stepSize": 1e-4}


def _flag(x):
    if isinstance(x, str):
        return x.lower() in ("true", "1")
    return bool(x)


def _start(v):
    if v.start is None:
        return None
    if v.type == "Real":
        return float(v.start)
    if v.type in ("Integer", "Enumeration"):
        return int(v.start)
    if v.type == "Boolean":
        return _flag(v.start)
    return v.start


def check(path, model_identifier, expected, enums, states=None):
    """Every departure of the FMU at `path` from the documented interface; `states`
    (state -> derivative) for an FMU that also offers Model Exchange."""
    problems = []
    try:
        md = read_model_description(path, validate=True)
    except Exception as e:  # fmpy's own validation names the problem
        return [f"fmpy cannot read the model description: {e}"]
    if md.fmiVersion != "2.0":
        problems.append(f"fmiVersion is {md.fmiVersion}, expected 2.0")
    if md.coSimulation is None:
        return problems + ["no <CoSimulation> element"]
    if states is None and md.modelExchange is not None:
        problems.append("declares Model Exchange, which it does not implement")
    if states is not None:
        if md.modelExchange is None:
            problems.append("no <ModelExchange> element")
        elif md.modelExchange.modelIdentifier != model_identifier:
            problems.append(f"ModelExchange modelIdentifier is {md.modelExchange.modelIdentifier}")
        listed = {u.variable.name: u.variable.derivative for u in md.derivatives}
        for state, derivative in states.items():
            of = listed.get(derivative)
            if of is None or of.name != state:
                problems.append(f"'{derivative}' is not listed in ModelStructure/Derivatives as the derivative of '{state}'")
    cs = md.coSimulation
    if cs.modelIdentifier != model_identifier:
        problems.append(f"modelIdentifier is {cs.modelIdentifier}, expected {model_identifier}")
    for flag, want in COMMON_FLAGS.items():
        got = _flag(getattr(cs, flag))
        if got != want:
            problems.append(f"CoSimulation {flag} = {got}, expected {want}")
    if "linux64" not in supported_platforms(path):
        problems.append(f"no linux64 binary (platforms: {supported_platforms(path)})")
    de = md.defaultExperiment
    if de is None:
        problems.append("no DefaultExperiment")
    else:
        for key, want in DEFAULT_EXPERIMENT.items():
            got = getattr(de, key)
            if got is None or not math.isclose(float(got), want, rel_tol=1e-12):
                problems.append(f"DefaultExperiment {key} = {got}, expected {want}")
    variables = {v.name: v for v in md.modelVariables}
    outputs = {u.variable.name for u in md.outputs}
    for name, (causality, variability, typ, unit, start) in expected.items():
        v = variables.get(name)
        if v is None:
            problems.append(f"variable '{name}' is missing")
            continue
        where = f"variable '{name}'"
        if v.causality != causality:
            problems.append(f"{where}: causality {v.causality}, expected {causality}")
        if v.variability != variability:
            problems.append(f"{where}: variability {v.variability}, expected {variability}")
        if v.type != typ:
            problems.append(f"{where}: type {v.type}, expected {typ}")
        got_unit = v.unit if v.unit is not None else (v.declaredType.unit if v.declaredType is not None else None)
        if got_unit != unit:
            problems.append(f"{where}: unit {got_unit!r}, expected {unit!r}")
        if start is not None:
            got = _start(v)
            same = got == start if not isinstance(start, float) else (got is not None and math.isclose(got, start, rel_tol=1e-15))
            if not same:
                problems.append(f"{where}: start {got!r}, expected {start!r}")
        if causality == O and name not in outputs:
            problems.append(f"{where}: an output missing from ModelStructure/Outputs")
        if name in enums:
            items = {i.name: int(i.value) for i in v.declaredType.items} if v.declaredType is not None else {}
            if items != enums[name]:
                problems.append(f"{where}: enumeration items {items}, expected {enums[name]}")
    for name in outputs:
        if variables[name].causality != O:
            problems.append(f"ModelStructure/Outputs lists '{name}', whose causality is {variables[name].causality}")
    return problems
