"""The parameter bindings of an SSP package as fmpy's `simulate_ssp` applies them.

fmpy's SSP simulator reads the SSD's structure but not its `<ssd:ParameterBindings>`;
it sets start values only from a `parameter_set`. `parameter_set(path)` builds that set
from the package itself:

    import sys; sys.path.insert(0, "python")   # this folder, from the repository root
    from fmpy.ssp.simulation import simulate_ssp
    from ssp_bindings import parameter_set
    result = simulate_ssp("loop.ssp", stop_time=10, step_size=1e-4, parameter_set=parameter_set("loop.ssp"))
"""

import io
import zipfile

from fmpy import read_model_description
from fmpy.ssp.ssd import Parameter, ParameterSet, find_components, read_ssd


def parameter_set(ssp_path):
    """The SSD's bindings of every component as one fmpy `ParameterSet`: names prefixed
    with the component (`plant.k`), enumeration items as their integer values (fmpy
    sets an enumeration through fmi2SetInteger), Booleans as 1.0/0.0."""
    ssp_path = str(ssp_path)
    ssd = read_ssd(ssp_path)
    ps = ParameterSet(name="bindings")
    with zipfile.ZipFile(ssp_path) as z:
        for c in find_components(ssd.system):
            md = read_model_description(io.BytesIO(z.read(c.source)), validate=False)
            variables = {v.name: v for v in md.modelVariables}
            for b in c.parameterBindings:
                for s in b.parameterValues:
                    for p in s.parameters:
                        ps.parameters.append(
                            Parameter(name=f"{c.name}.{p.name}", type=p.type, value=_value(p, variables[p.name]))
                        )
    return ps


def _value(p, variable):
    if p.type == "Enumeration":
        items = {i.name: int(i.value) for i in variable.declaredType.items}
        return items[p.value]
    if p.type == "Boolean":
        return 1.0 if p.value in ("true", "1") else 0.0
    return p.value
