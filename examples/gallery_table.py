"""Gallery table: each number the papers report next to DMF Lab's value.

Reads the examples' JSON from --out (run examples/paper_NNN.py first), writes <out>/table.json (the
reference rows of dmflab.gallery with DMF Lab's values and statuses, for the dashboard) and prints
the Markdown table; --docs rewrites the table between the markers in docs/gallery.md; --dashboard DIR
writes the static files of the dashboard's gallery page (table.json and the papers' JSON with each
series thinned to ≤ 400 points; frontend/gallery/ is what the server serves).

    .venv/bin/python examples/gallery_table.py [--out artifacts/gallery] [--docs] [--dashboard frontend/gallery]
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from _gallery import DEFAULT_OUT, ROOT, _clean

from dmflab.gallery import evaluate, reference

BEGIN, END = "<!-- gallery-table:begin -->", "<!-- gallery-table:end -->"
MARK = {"pass": "✅ pass", "fail": "❌ fail", "missing": "— not run", "info": "ℹ︎ not checked"}


def _fmt(v):
    if v is None:
        return "—"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, (int, float)):
        if not math.isfinite(v):
            return "—"
        a = abs(v)
        # 3 significant digits without an exponent below 1e5 (1250, not 1.25e+03), as the dashboard
        return f"{float(f'{v:.3g}'):g}" if (a >= 1e-2 or a == 0) and a < 1e5 else f"{v:.2e}"
    return str(v)


def build(out: Path) -> dict:
    rows, runs = [], {}
    papers = sorted({r["paper"] for r in reference()})
    for paper in papers:
        path = out / f"paper_{paper}.json"
        doc = json.loads(path.read_text(encoding="utf-8")) if path.exists() else None
        if doc:
            runs[paper] = dict(mode=doc["mode"], elapsed_s=doc["elapsed_s"], file=path.name)
        rows += evaluate(doc["numbers"] if doc else {}, paper=paper)
    return dict(runs=runs, rows=rows)


def markdown(table: dict) -> str:
    lines = [
        "| paper | figure | quantity | paper reports | DMF Lab | tolerance | status | note |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for r in table["rows"]:
        pv = r["paper_text"]
        if r["paper_value"] is not None:
            pv = f"**{_fmt(r['paper_value'])} {r['unit']}** — {pv}"
        status = MARK[r["status"]]
        if r["status"] == "fail" and r["expected"] == "fail":
            status += " (known)"
        cells = [
            r["paper"],
            r["figure"],
            r["quantity"],
            pv,
            _fmt(r["value"]) + (f" {r['unit']}" if r["value"] is not None and r["unit"] not in ("", "-") else ""),
            r["tolerance_text"],
            status,
            r["note"],
        ]
        lines.append("| " + " | ".join(str(c).replace("|", "\\|").replace("\n", " ") for c in cells) + " |")
    runs = ", ".join(f"{p}: {v['mode']} mode, {v['elapsed_s']} s" for p, v in sorted(table["runs"].items()))
    return "\n".join(lines) + f"\n\nMeasured with {runs} (`examples/gallery_table.py --docs`).\n"


def _thin(series, n_max=400):
    x, y = series["x"], series["y"]
    if len(x) <= n_max:
        return series
    step = math.ceil(len(x) / n_max)
    idx = list(range(0, len(x), step))
    if idx[-1] != len(x) - 1:
        idx.append(len(x) - 1)
    return {**series, "x": [x[i] for i in idx], "y": [y[i] for i in idx]}


def dashboard(out: Path, dest: Path, table: dict) -> None:
    dest.mkdir(parents=True, exist_ok=True)
    papers = []
    for paper, run in sorted(table["runs"].items()):
        doc = json.loads((out / run["file"]).read_text(encoding="utf-8"))
        for fig in doc["figures"]:
            for panel in fig["panels"]:
                panel["series"] = [_thin(s) for s in panel["series"]]
        doc.pop("details", None)
        (dest / run["file"]).write_text(
            json.dumps(doc, ensure_ascii=False, separators=(",", ":")) + "\n", encoding="utf-8"
        )
        papers.append(
            dict(
                paper=paper,
                title=doc["title"],
                file=run["file"],
                mode=run["mode"],
                figures=[dict(id=f["id"], paper_figure=f["paper_figure"], title=f["title"]) for f in doc["figures"]],
            )
        )
    index = dict(
        table, papers=papers, placeholder=[r["paper"] for r in table["rows"] if r["paper"] not in table["runs"]]
    )
    (dest / "table.json").write_text(json.dumps(_clean(index), ensure_ascii=False, indent=1) + "\n", encoding="utf-8")


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--out", type=Path, default=DEFAULT_OUT)
    p.add_argument("--docs", action="store_true", help="rewrite the table in docs/gallery.md")
    p.add_argument("--dashboard", type=Path, default=None, help="write the dashboard's static gallery files here")
    args = p.parse_args(argv)
    table = build(args.out)
    (args.out / "table.json").write_text(
        json.dumps(_clean(table), indent=1, ensure_ascii=False) + "\n", encoding="utf-8"
    )
    md = markdown(table)
    if args.dashboard:
        dashboard(args.out, args.dashboard, table)
    if args.docs:
        doc = ROOT / "docs" / "gallery.md"
        text = doc.read_text(encoding="utf-8")
        a, b = text.index(BEGIN) + len(BEGIN), text.index(END)
        doc.write_text(text[:a] + "\n" + md + text[b:], encoding="utf-8")
    print(md)


if __name__ == "__main__":
    main()
