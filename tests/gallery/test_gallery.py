"""The validation gallery: every example runs in fast mode and reproduces the papers' numbers
within the tolerances of dmflab.gallery's reference table (the papers' values, typed in from the
papers — never from a run). Rows marked expected 'fail' are known, explained non-reproductions
(docs/gallery.md): they xfail strictly, so a change that makes them pass is noticed too."""

from __future__ import annotations

import importlib
import importlib.util
import json
import sys
from pathlib import Path

import pytest

from dmflab.gallery import evaluate, reference

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "examples"
PAPERS = ("000", "001", "002", "003")
# 000 ≈ 15 s in fast mode on one core; 003 ≈ 75 s on two (calibration on a 2-process pool); 001, 002 ≈ 5 s
SLOW = {"000", "003"}
#: the fast-mode budget of each script [s]: "well under a minute", 003 (driveline calibration) under two
BUDGET = {"003": 120}
# PNGs need matplotlib (the `plot` extra, which `make test` installs); without it the numbers are still checked
HAVE_MPL = importlib.util.find_spec("matplotlib") is not None


@pytest.fixture(scope="module")
def outputs(tmp_path_factory):
    cache = {}

    def run(paper):
        if paper not in cache:
            if str(EXAMPLES) not in sys.path:
                sys.path.insert(0, str(EXAMPLES))
            out = tmp_path_factory.mktemp(f"gallery_{paper}")
            mod = importlib.import_module(f"paper_{paper}")
            path = mod.main(["--fast", "--out", str(out)] + ([] if HAVE_MPL else ["--no-png"]))
            cache[paper] = (json.loads(Path(path).read_text(encoding="utf-8")), out)
        return cache[paper]

    return run


def _marks(paper, row=None):
    marks = [pytest.mark.slow] if paper in SLOW else []
    if row is not None and row.get("expected") == "fail":
        marks.append(pytest.mark.xfail(strict=True, reason=row["note"][:200]))
    return marks


def _checked_rows():
    for paper in PAPERS:
        for row in reference(paper):
            if row["key"] and row["check"]["kind"] != "none":
                yield pytest.param(paper, row, id=row["id"], marks=_marks(paper, row))


@pytest.mark.parametrize(("paper", "row"), list(_checked_rows()))
def test_reproduces_paper_value(outputs, paper, row):
    doc, _ = outputs(paper)
    [check] = [c for c in evaluate(doc["numbers"], paper=paper) if c["id"] == row["id"]]
    assert check["status"] == "pass", (f"{row['quantity']}: DMF Lab {check['value']!r}, paper {row['paper_text']!r}, "
                                       f"tolerance {check['tolerance_text']}")


@pytest.mark.parametrize("paper", [pytest.param(p, marks=_marks(p)) for p in PAPERS])
def test_example_outputs(outputs, paper):
    doc, out = outputs(paper)
    assert doc["paper"] == paper and doc["mode"] == "fast"
    assert doc["elapsed_s"] < BUDGET.get(paper, 60), f"fast mode must stay under {BUDGET.get(paper, 60)} s"
    # every number the table asks for is reported (None only where the table does not check it)
    for row in reference(paper):
        if row["key"]:
            assert row["key"] in doc["numbers"], row["key"]
    ids = {f["id"] for f in doc["figures"]}
    assert len(ids) == len(doc["figures"])
    for fig in doc["figures"]:
        assert fig["panels"] and all(p["series"] for p in fig["panels"]), fig["id"]
        for p in fig["panels"]:
            for s in p["series"]:
                assert len(s["x"]) == len(s["y"]) > 1
        if HAVE_MPL:
            assert (out / fig["png"]).stat().st_size > 5000
        assert fig["open"]["href"].startswith(f"#/{fig['open']['view']}?preset={fig['preset']}")
        assert fig["caption"] and fig["source"]
    # the JSON carries the evaluation the dashboard shows
    assert {c["id"] for c in doc["checks"]} == {r["id"] for r in reference(paper)}


def test_reference_table_is_well_formed():
    rows = reference()
    assert len({r["id"] for r in rows}) == len(rows)
    for r in rows:
        for k in ("id", "paper", "figure", "quantity", "paper_text", "unit", "key", "check", "note"):
            assert k in r, (r.get("id"), k)
        c = r["check"]
        assert c["kind"] in ("range", "rel", "true", "none"), r["id"]
        if c["kind"] == "range":
            assert c["low"] < c["high"]
        if c["kind"] == "rel":
            assert r["paper_value"] and 0 < c["tol"] < 1
        if r.get("expected") == "fail":
            assert r["note"], "a known non-reproduction needs its explanation"
    assert not any("PLACEHOLDER" in r["note"] for r in rows)
    assert {r["paper"] for r in rows} == set(PAPERS)


def test_evaluate_can_fail():
    checks = {c["id"]: c for c in evaluate({"000.fig5.peak_rpm_14deg": 700.0, "000.s31.dmf_resonance_Hz": 15.2,
                                            "000.fig8.stiffness_rises_with_speed": False,
                                            "002.fig12.kd_min_Nm_per_deg": 2.0})}
    assert checks["000-fig5-peak-14"]["status"] == "fail"
    assert checks["000-dmf-resonance"]["status"] == "pass"
    assert checks["000-fig8-stiffness"]["status"] == "fail"
    assert checks["002-fig12-kdmin"]["status"] == "pass"
    assert checks["000-fig5-peak-15"]["status"] == "missing"
    assert checks["002-fig15-errors"]["status"] == "info"


def test_dashboard_files_match_the_reference_table():
    """frontend/gallery/ (written by examples/gallery_table.py --dashboard) must follow reference.json:
    same rows, same paper values and tolerances — regenerate the files when the table changes."""
    index = json.loads((ROOT / "frontend" / "gallery" / "table.json").read_text(encoding="utf-8"))
    shipped = {r["id"]: r for r in index["rows"]}
    current = {c["id"]: c for c in evaluate({})}
    assert list(shipped) == list(current)
    for rid, c in current.items():
        s = shipped[rid]
        for k in ("paper_value", "paper_text", "unit", "key", "tolerance_text", "expected", "note"):
            assert s[k] == c[k], (rid, k)
        # the shipped status is the status of the shipped value under today's tolerances
        if s["key"]:
            assert s["status"] == evaluate({s["key"]: s["value"]}, paper=s["paper"])[
                [r["id"] for r in reference(s["paper"])].index(rid)]["status"], rid
    for p in index["papers"]:
        assert (ROOT / "frontend" / "gallery" / p["file"]).exists()
