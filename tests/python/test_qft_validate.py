"""The frequency-domain figures of `harness qft validate --json` against python-control
evaluations of the same loops.

The JSON carries, per case, the controller as data (`controller_factors`: gain, power
of s, real and quadratic factors) and its validation (qft/src/validate.rs): each
specification's worst case on the design frequencies and on a dense grid, with the
plant's parameters, the fault loop gain and the frequency. Each worst case is
recomputed here from Eq. (5) and Eq. (8)/(9) with 1/s; and the worst |T| is checked
against an independent dense search over the 128 vertex plants (docs/reading.md#gains:
1.21 dB for G, 1.96 dB for Gf at ka ks = 0.36).
"""

import json
import math

import numpy as np
import pytest
import control

import refs

pytestmark = pytest.mark.needs_qft_validate


def factors(entry):
    """The validated controller of one case as (gain, quadratic zeros, quadratic poles,
    power of s, real zeros, real poles), each quadratic a (w, zeta) pair."""
    f = entry["controller_factors"]
    assert f is not None, f"case {entry['case']}: no controller_factors"

    def quads(qs):
        return [(q["w"], q["zeta"]) for q in qs]

    return f["gain"], quads(f["complex_zeros"]), quads(f["complex_poles"]), f["s_power"], f["real_zeros"], f["real_poles"]


def closed_loop_value(kind, params, kappa, gain, w):
    """The bounded closed-loop magnitude at w: python-control closed loops of the
    state-space realizations of Eq. (5) and Eq. (8)/(9), evaluated through
    (jw I - A)^-1 (measured agreement with the harness: 2e-12)."""
    p = refs.plant_ss(params) * kappa
    g = refs.controller_ss(gain)
    loop = p * g
    if kind == "|L/(1+L)|":
        h = control.feedback(loop, 1)
    elif kind == "|1/(1+L)|":
        h = control.feedback(control.ss([], [], [], [[1.0]]), loop)
    elif kind == "|P/(1+L)|":
        h = control.feedback(p, g)
    elif kind == "|G/(1+L)|":
        h = control.feedback(g, p)
    else:
        raise AssertionError(f"unknown specification kind {kind}")
    return float(abs(h(1j * w)))


def direct_value(kind, params, kappa, gain, w):
    """The same from the factors evaluated at s = jw (agreement: 1e-15)."""
    p = refs.plant_freq(params, w) * kappa
    g = refs.controller_freq(gain, w)
    l = p * g
    return float(abs({"|L/(1+L)|": l, "|1/(1+L)|": 1, "|P/(1+L)|": p, "|G/(1+L)|": g}[kind] / (1 + l)))


@pytest.fixture(scope="module")
def qft_json(harness, tmp_path_factory):
    harness.require("qft", "validate")
    out = harness.run("qft", "validate", "--out", tmp_path_factory.mktemp("qft"), "--no-figures", "--json", timeout=900, expect_ok=False)
    # status 2: a check failed, as Gf does on the dense grid (docs/reading.md#gains)
    if out.returncode not in (0, 2):
        pytest.fail(f"`harness qft validate --json` exited with {out.returncode}: {out.stderr.strip()}", pytrace=False)
    try:
        doc = json.loads(out.stdout)
    except json.JSONDecodeError as e:
        pytest.fail(f"`harness qft validate --json` printed no JSON ({e}): {out.stdout[:500]}", pytrace=False)
    found = doc.get("validation") or []
    if not found:
        pytest.fail("`harness qft validate --json` holds no \"validation\" entries", pytrace=False)
    return found


def _by_gain(found):
    out = {}
    for v in found:
        out.setdefault(factors(v)[0], []).append(v)
    return out


def test_controllers_are_eq8_and_eq9_with_integrator(qft_json):
    gains = set()
    for v in qft_json:
        gain, zq, pq, power, zr, pr = factors(v)
        gains.add(gain)
        assert power == -1, f"{v['controller']}: s power {power}, expected -1 (the 1/s of docs/reading.md#integrator)"
        assert not zr and not pr, f"{v['controller']}: real factors, expected none"
        for got, want in ((sorted(zq), sorted(refs.CONTROLLER_ZEROS)), (sorted(pq), sorted(refs.CONTROLLER_POLES))):
            assert len(got) == len(want) and all(
                math.isclose(a, c, rel_tol=1e-6) and math.isclose(b, d, rel_tol=1e-6) for (a, b), (c, d) in zip(got, want)
            ), f"{v['controller']}: factors {got}, expected {want}"
    assert {refs.GAIN_G, refs.GAIN_GF} <= gains, f"controllers validated: gains {sorted(gains)}"


def test_worst_cases_match_python_control(qft_json):
    checked = 0
    for v in qft_json:
        gain = factors(v)[0]
        for spec in v["validation"]["specs"]:
            kind = spec["label"].split(" <=")[0].strip()
            for where in ("design", "dense"):
                worst = spec.get(where)
                if worst is None:
                    continue
                params = dict(worst["params"])
                assert set(refs.NOMINAL) <= set(params), f"plant parameters {sorted(params)}"
                args = (kind, params, worst["loop_gain"], gain, worst["w"])
                where_text = (
                    f"{v['controller'][:8]}... {spec['label']} ({where}) at w = {worst['w']}, "
                    f"loop gain {worst['loop_gain']}, plant {params}"
                )
                value = closed_loop_value(*args)
                assert worst["value"] == pytest.approx(value, rel=1e-10), f"{where_text}: harness {worst['value']}, python-control {value}"
                value = direct_value(*args)
                assert worst["value"] == pytest.approx(value, rel=1e-12), f"{where_text}: harness {worst['value']}, factors {value}"
                assert worst["value_db"] == pytest.approx(20 * math.log10(worst["value"]), abs=1e-12)
                assert worst["ratio_db"] == pytest.approx(20 * math.log10(worst["ratio"]), abs=1e-12)
                checked += 1
            if spec.get("design") is not None:
                assert spec["passes_design"] == (spec["design"]["ratio"] <= 1.0)
            if spec.get("dense") is not None:
                assert spec["passes_dense"] == (spec["dense"]["ratio"] <= 1.0)
    assert checked >= 4, f"only {checked} worst cases found"


def _vertices():
    names = list(refs.BOX)
    for i in range(2 ** len(names)):
        yield {n: refs.BOX[n][(i >> j) & 1] for j, n in enumerate(names)}


@pytest.mark.parametrize("gain, kappas, reading_db", [(refs.GAIN_G, [1.0], 1.21), (refs.GAIN_GF, [0.16, 0.25, 0.36], 1.96)])
def test_dense_robust_stability_against_an_independent_search(qft_json, gain, kappas, reading_db):
    """|T| on a dense grid over the 128 vertices: no vertex exceeds the harness's
    worst, and its worst plant reproduces its value; both near the figure of docs/reading.md#gains."""
    candidates = [v for v in _by_gain(qft_json).get(gain, [])]
    assert candidates, f"no validation of the controller with gain {gain}"
    spec = next(
        (s for v in candidates for s in v["validation"]["specs"] if s["label"].startswith("|L/(1+L)|") and s.get("dense")),
        None,
    )
    assert spec is not None, "no robust-stability (|L/(1+L)|) dense result"
    worst = spec["dense"]
    w = np.logspace(-2, 4, 2000)
    g = refs.controller_freq(gain, w)
    best = 0.0
    for p in _vertices():
        pv = refs.plant_freq(p, w)
        for k in kappas:
            l = k * pv * g
            best = max(best, float(np.max(np.abs(l / (1 + l)))))
    # grids differ slightly: 1e-3 leaves room for a peak between the harness's points
    assert best <= worst["value"] * (1 + 1e-3), f"a vertex reaches |T| = {best}, the harness's worst is {worst['value']}"
    assert 20 * math.log10(best) == pytest.approx(reading_db, abs=0.05)
    assert worst["value_db"] == pytest.approx(reading_db, abs=0.05)
