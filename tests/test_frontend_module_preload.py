"""Every module of the dashboard's static import graph is named in index.html's modulepreload list.

A module the list misses is discovered only when its importer has been fetched and parsed, one level
of the graph per round trip: first load → ready grows with the graph's depth (benchmarks/bench_browser.py
reports what a first load waits for).
"""

from __future__ import annotations

import re
from pathlib import Path

FRONTEND = Path(__file__).resolve().parents[1] / "frontend"
STATIC_IMPORT = re.compile(r"""^\s*import\s(?:[^;]*?\sfrom\s+)?["'](\.[^"']+)["']""", re.M | re.S)
ENTRY = re.compile(r"""<script type="module" src="([^"]+)">""")
PRELOAD = re.compile(r"""<link rel="modulepreload" href="([^"]+)">""")


def _static_graph(entries: list[str]) -> set[str]:
    seen: set[str] = set()
    stack = list(entries)
    while stack:
        rel = stack.pop()
        if rel in seen:
            continue
        seen.add(rel)
        src = (FRONTEND / rel).read_text(encoding="utf-8")
        for target in STATIC_IMPORT.findall(src):
            stack.append((Path(rel).parent / target).as_posix().replace("/./", "/"))
    return {str(Path(p)) for p in seen}


def test_every_statically_imported_module_is_preloaded():
    index = (FRONTEND / "index.html").read_text(encoding="utf-8")
    entries = ENTRY.findall(index)
    assert "js/main.js" in entries
    graph = {
        str(Path(p).resolve().relative_to(FRONTEND.resolve())) for p in (FRONTEND / q for q in _static_graph(entries))
    }
    preloaded = set(PRELOAD.findall(index))
    missing = sorted(graph - preloaded - set(entries))
    assert missing == [], f"add <link rel='modulepreload'> for {missing} in frontend/index.html"
    stale = sorted(p for p in preloaded if not (FRONTEND / p).is_file())
    assert stale == [], f"modulepreload of missing files {stale}"
