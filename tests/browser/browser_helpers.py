"""Helpers for the browser tests: open a view, read and wait for plot revisions, read plotted traces."""

from __future__ import annotations

import math

HYST_PLOT = ".view-hysteresis .plot-hysteresis .plot"
TIME_PLOT = ".view-time .plot-time .plot"


def open_view(page, view: str, query: str = "", *, timeout: float = 30_000):
    page.goto(f"{page.base_url}/#/{view}{'?' + query if query else ''}")
    page.wait_for_function("() => window.__dmf && window.__dmf.marks && window.__dmf.marks.ready", timeout=timeout)
    page.wait_for_selector(f".view-{view}:not([hidden])", timeout=timeout)


def revision(page, selector: str) -> int:
    return page.evaluate("(s) => Number((document.querySelector(s) || {dataset: {}}).dataset.revision || 0)", selector)


def wait_revision(page, selector: str, above: int, *, timeout: float = 30_000) -> int:
    page.wait_for_function("([s, r]) => Number((document.querySelector(s) || {dataset: {}}).dataset.revision || 0) > r",
                           arg=[selector, above], timeout=timeout)
    return revision(page, selector)


def wait_traces(page, selector: str, n: int = 1, *, timeout: float = 30_000):
    page.wait_for_function("([s, n]) => { const el = document.querySelector(s); return el && el.data && el.data.length >= n; }",
                           arg=[selector, n], timeout=timeout)


def traces(page, selector: str) -> list[dict]:
    """Name, mode and the plotted y values of every trace of a plot."""
    return page.evaluate("""(s) => (document.querySelector(s).data || []).map(t => ({
        name: t.name, mode: t.mode, n: (t.y || []).length, y: Array.from(t.y || []), x: Array.from(t.x || []) }))""", selector)


def layout(page, selector: str) -> dict:
    return page.evaluate("(s) => JSON.parse(JSON.stringify(document.querySelector(s).layout))", selector)


def max_abs_diff(a: list, b: list) -> float:
    n = min(len(a), len(b))
    vals = [abs(a[i] - b[i]) for i in range(n) if a[i] is not None and b[i] is not None]
    return max(vals) if vals else math.inf


def js_errors(page) -> list[str]:
    """Script errors of the page; failed resource loads (404/405 of endpoints the server lacks) are expected."""
    return [e for e in page.errors if "Failed to load resource" not in e]


def set_field(page, view: str, field: str, value: str) -> None:
    """Type `value` into the view's form field `field` and commit it with Enter."""
    box = page.locator(f'.view-{view} .field[data-field="{field}"] input')
    box.fill(value)
    box.press("Enter")


def wait_job(page, selector: str, status: str = "succeeded", timeout: float = 180_000) -> None:
    """Wait until the job panel at `selector` reports `status` (its data-status attribute)."""
    page.wait_for_function("([s, st]) => (document.querySelector(s) || {dataset: {}}).dataset.status === st",
                           arg=[selector, status], timeout=timeout)
