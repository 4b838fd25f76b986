"""Shared plumbing of the validation gallery: command line, figure records, PNGs, JSON.

A gallery script builds `Figure` records — panels of named series, in engineering units, with the
caption, the paper's figure, the preset and parameters used and the dashboard view that opens the same
case — and the `numbers` it reproduced (keys of dmflab.gallery's reference table). `Gallery.write()`
renders each figure to a PNG with matplotlib and writes one JSON with everything (the dashboard's
gallery page draws the same series with plotly.js).
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from urllib.parse import urlencode

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "backend") not in sys.path:  # run from a checkout without installing
    sys.path.insert(0, str(ROOT / "backend"))

import dmflab  # noqa: E402
from dmflab.gallery import evaluate  # noqa: E402

DEG = math.pi / 180
RPM = math.pi / 30
DEFAULT_OUT = ROOT / "artifacts" / "gallery"


def parse_args(description: str, argv=None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=description)
    p.add_argument("--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})")
    p.add_argument("--fast", action="store_true", help="coarse grids and fewer cases (well under a minute)")
    p.add_argument("--no-png", action="store_true", help="write the JSON only")
    return p.parse_args(argv)


def _clean(x):
    """JSON-safe: arrays to lists, non-finite floats to None, numpy scalars to Python."""
    if isinstance(x, dict):
        return {str(k): _clean(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_clean(v) for v in x]
    if isinstance(x, np.ndarray):
        return _clean(x.tolist())
    if isinstance(x, (np.floating, float)):
        v = float(x)
        return v if math.isfinite(v) else None
    if isinstance(x, (np.integer,)):
        return int(x)
    if isinstance(x, np.bool_):
        return bool(x)
    return x


@dataclass
class Series:
    label: str
    x: np.ndarray
    y: np.ndarray
    style: str = "line"  # line | dashed | dotted | markers | line+markers

    def as_dict(self):
        return dict(
            label=self.label,
            x=np.round(np.asarray(self.x, float), 6),
            y=np.round(np.asarray(self.y, float), 6),
            style=self.style,
        )


@dataclass
class Panel:
    title: str
    x_label: str
    y_label: str
    series: list = field(default_factory=list)

    def add(self, label, x, y, style="line"):
        self.series.append(Series(label, np.asarray(x, float), np.asarray(y, float), style))
        return self

    def as_dict(self):
        return dict(
            title=self.title, x_label=self.x_label, y_label=self.y_label, series=[s.as_dict() for s in self.series]
        )


@dataclass
class Figure:
    """One reproduced figure. `open_view`/`open_options` name the dashboard view and its URL options
    (frontend/js/state.js) that show the same case interactively."""

    id: str
    paper: str
    paper_figure: str
    title: str
    caption: str
    source: str
    preset: str
    parameters: dict
    analysis: str
    panels: list
    open_view: str
    open_options: dict = field(default_factory=dict)
    notes: str = ""

    def href(self) -> str:
        q = {"preset": self.preset}
        q.update({f"p.{k}": _num(v) for k, v in sorted(self.parameters.items())})
        for k, v in self.open_options.items():
            q[k] = ",".join(_num(x) for x in v) if isinstance(v, (list, tuple)) else _num(v)
        return f"#/{self.open_view}?" + urlencode(q, safe=",.")

    def as_dict(self, png: str | None):
        return dict(
            id=self.id,
            paper=self.paper,
            paper_figure=self.paper_figure,
            title=self.title,
            caption=self.caption,
            source=self.source,
            preset=self.preset,
            parameters=self.parameters,
            analysis=self.analysis,
            notes=self.notes,
            png=png,
            panels=[p.as_dict() for p in self.panels],
            open=dict(
                view=self.open_view,
                preset=self.preset,
                params=self.parameters,
                options=self.open_options,
                href=self.href(),
            ),
        )


def _num(v):
    if isinstance(v, str):
        return v
    v = float(v)
    return str(int(v)) if v.is_integer() else f"{v:.6g}"


_STYLES = {
    "line": dict(ls="-"),
    "dashed": dict(ls="--"),
    "dotted": dict(ls=":"),
    "markers": dict(ls="none", marker="o", ms=3),
    "line+markers": dict(ls="-", marker="o", ms=3),
}


def render_png(fig: Figure, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    n = len(fig.panels)
    cols = min(n, 3)
    rows = math.ceil(n / cols)
    f, axes = plt.subplots(rows, cols, figsize=(4.6 * cols, 3.6 * rows), squeeze=False)
    for ax, panel in zip(axes.flat, fig.panels):
        for s in panel.series:
            ax.plot(s.x, s.y, label=s.label, lw=1.3, **_STYLES.get(s.style, {}))
        ax.set_title(panel.title, fontsize=9)
        ax.set_xlabel(panel.x_label)
        ax.set_ylabel(panel.y_label)
        ax.grid(alpha=0.3)
        if len(panel.series) > 1:
            ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.set_visible(False)
    f.suptitle(f"{fig.paper} {fig.paper_figure}: {fig.title}", fontsize=10)
    f.tight_layout()
    f.savefig(path, dpi=110)
    plt.close(f)


class Gallery:
    """Collects the figures and numbers of one paper's script and writes them."""

    def __init__(self, paper: str, title: str, args: argparse.Namespace):
        self.paper = paper
        self.title = title
        self.args = args
        self.figures: list[Figure] = []
        self.numbers: dict[str, float | bool | None] = {}
        self.details: dict[str, object] = {}
        self.t0 = time.perf_counter()

    @property
    def fast(self) -> bool:
        return bool(self.args.fast)

    def add(self, fig: Figure) -> Figure:
        self.figures.append(fig)
        return fig

    def number(self, key: str, value, **detail):
        self.numbers[key] = _clean(value)
        if detail:
            self.details[key] = _clean(detail)

    def write(self) -> Path:
        out = Path(self.args.out)
        out.mkdir(parents=True, exist_ok=True)
        figs = []
        for fig in self.figures:
            png = None
            if not self.args.no_png:
                png = f"paper_{self.paper}_{fig.id.split('-', 1)[1]}.png"
                render_png(fig, out / png)
            figs.append(fig.as_dict(png))
        doc = dict(
            paper=self.paper,
            title=self.title,
            mode="fast" if self.fast else "full",
            dmflab_version=dmflab.__version__,
            python=platform.python_version(),
            elapsed_s=round(time.perf_counter() - self.t0, 2),
            numbers=self.numbers,
            details=self.details,
            checks=evaluate(self.numbers, paper=self.paper),
            figures=figs,
        )
        path = out / f"paper_{self.paper}.json"
        path.write_text(json.dumps(_clean(doc), indent=1, ensure_ascii=False) + "\n", encoding="utf-8")
        bad = [c for c in doc["checks"] if c["status"] in ("fail", "missing")]
        print(
            f"{path}: {len(figs)} figures, {len(self.numbers)} numbers, "
            f"{sum(c['status'] == 'pass' for c in doc['checks'])} checks passed, {len(bad)} not "
            f"({doc['elapsed_s']} s)"
        )
        for c in bad:
            known = " [known non-reproduction, see docs/gallery.md]" if c["expected"] == "fail" else ""
            print(
                f"  {c['status'].upper()} {c['id']}: {c['quantity']} = {c['value']} "
                f"(paper: {c['paper_value'] if c['paper_value'] is not None else c['paper_text'][:60]}; "
                f"{c['tolerance_text']}){known}"
            )
        return path
