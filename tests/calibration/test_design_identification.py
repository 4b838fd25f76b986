"""Factorial designs (003 Table 2), main effects, identification with uncertainty."""

from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

from dmflab.calibration import fractional_factorial, grid, identify, main_effects, one_at_a_time
from dmflab.calibration.driveline import TABLE_2
from dmflab.errors import Cancelled, ParameterError

# 003 Table 2, runs 1-8: arc spring, input shaft, driveshaft, rig inertia (- / +)
TABLE_2_SIGNS = ["----", "+--+", "-+-+", "++--", "--++", "+-+-", "-++-", "++++"]


def test_fractional_factorial_reproduces_003_table_2():
    levels = {k: (lo, hi) for k, (_, lo, hi) in TABLE_2.items()}
    d = fractional_factorial(levels, {"rig_inertia": "ABC"})
    assert d.kind == "2^(4-1)"
    signs = ["".join("+" if c > 0 else "-" for c in row) for row in d.coded]
    assert signs == TABLE_2_SIGNS
    assert d.runs[1]["arc_spring_stiffness"] == 26.0 and d.runs[1]["rig_inertia"] == 10.0
    assert d.runs[0]["rig_inertia"] == 1.5
    # resolution IV: every column balanced and orthogonal to the others
    assert np.allclose(d.coded.T @ d.coded, 8 * np.eye(4))


def test_main_effects_recover_a_linear_response():
    d = fractional_factorial({"a": (0, 1), "b": (0, 1), "c": (0, 1), "d": (0, 1)}, {"d": "ABC"})
    x = np.array([[r[k] for k in "abcd"] for r in d.runs])
    y = 3 * x[:, 0] - 2 * x[:, 1] + 0.5 * x[:, 3] + 7
    eff = main_effects(d, y)
    assert eff["a"] == pytest.approx(3) and eff["b"] == pytest.approx(-2)
    assert eff["c"] == pytest.approx(0, abs=1e-12) and eff["d"] == pytest.approx(0.5)


def test_other_designs_and_errors():
    o = one_at_a_time({"a": 1.0, "b": 2.0}, {"a": (0.5, 1.5), "b": (3.0,)})
    assert len(o.runs) == 4 and o.runs[3] == {"a": 1.0, "b": 3.0}
    g = grid({"a": (1, 2, 3), "b": (0, 1)})
    assert len(g.runs) == 6
    with pytest.raises(ParameterError, match="generators.x"):
        fractional_factorial({"a": (0, 1), "b": (0, 1)}, {"x": "A"})
    with pytest.raises(ParameterError, match="levels.a"):
        fractional_factorial({"a": (1, 1)})
    with pytest.raises(ParameterError, match="10 000"):
        grid({k: tuple(range(10)) for k in "abcde"})


def _exp_residuals(v, x, y):
    return v["a"] * np.exp(-v["k"] * x) - y


class ExpResiduals:
    def __init__(self, x, y):
        self.x, self.y = x, y

    def __call__(self, v):
        return _exp_residuals(v, self.x, self.y)


def test_identification_recovers_parameters_with_honest_intervals():
    rng = np.random.default_rng(3)
    x = np.linspace(0, 2, 80)
    sigma = 0.01
    y = 2.0 * np.exp(-1.5 * x) + sigma * rng.standard_normal(x.size)
    seen = []
    ident = identify(ExpResiduals(x, y), bounds={"a": (0.1, 5), "k": (0.1, 5)}, maxiter=15,
                     progress=lambda f, m: seen.append(f))
    assert ident.values["a"] == pytest.approx(2.0, rel=0.02)
    assert ident.values["k"] == pytest.approx(1.5, rel=0.02)
    for n, true in (("a", 2.0), ("k", 1.5)):
        lo, hi = ident.ci95[n]
        assert lo < true < hi                                   # the truth inside the 95 % interval
        assert 0 < ident.stderr[n] < 0.05
    # σ from the residuals matches the noise that was added
    assert np.sqrt(ident.cost / (x.size - 2)) == pytest.approx(sigma, rel=0.25)
    assert 0 < ident.correlation[0, 1] < 1                      # a and k trade off positively here
    assert seen and seen[-1] == 1.0 and all(0 <= s <= 1 for s in seen)
    with ThreadPoolExecutor(2) as ex:                           # same answer through an executor
        par = identify(ExpResiduals(x, y), bounds={"a": (0.1, 5), "k": (0.1, 5)}, maxiter=15, executor=ex)
    assert par.values["k"] == pytest.approx(ident.values["k"], rel=1e-3)


def test_unidentifiable_parameter_gets_no_false_precision():
    x = np.linspace(0, 1, 20)
    res = lambda v: v["a"] * x - 2 * x + 0 * v["unused"]  # noqa: E731
    ident = identify(res, bounds={"a": (0, 5), "unused": (0, 1)}, global_search=None)
    assert ident.values["a"] == pytest.approx(2.0, rel=1e-6)
    assert not np.isfinite(ident.stderr["unused"])
    assert ident.as_dict()["parameters"][1]["stderr"] is None


def test_identification_errors_and_cancel():
    with pytest.raises(ParameterError, match="bounds.a"):
        identify(lambda v: np.zeros(3), bounds={"a": (1, 1)})
    with pytest.raises(ParameterError, match="x0.a"):
        identify(lambda v: np.zeros(3), bounds={"a": (0, 1)}, x0={"a": 2})
    with pytest.raises(Cancelled):
        identify(lambda v: np.array([v["a"] - 0.3, 0.0]), bounds={"a": (0, 1)}, cancel=lambda: True)


def test_parameter_study_cli_on_any_preset():
    import json
    import subprocess
    import sys

    cmd = [sys.executable, "-m", "dmflab", "parameter-study", "--design", "factorial", "--model", "arc-spring-5-mass",
           "--factor", "c_spring=400:600", "--factor", "J_pri=0.1:0.2", "--json"]
    out = json.loads(subprocess.run(cmd, capture_output=True, text=True, timeout=300, check=True).stdout)
    assert out["design"]["kind"] == "2^2" and len(out["frequencies_Hz"]) == 4
    eff = out["main_effects_Hz"]
    # a stiffer spring raises every mode, a heavier primary lowers them
    assert all(e >= -1e-9 for e in eff["c_spring"]) and max(eff["c_spring"]) > 1
    assert all(e <= 1e-9 for e in eff["J_pri"])
    bad = subprocess.run([sys.executable, "-m", "dmflab", "parameter-study", "--design", "grid", "--factor", "bogus=1:2",
                          "--json"], capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and json.loads(bad.stdout)["error"]["parameter"] == "bogus"
