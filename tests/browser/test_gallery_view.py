"""The gallery page in a real browser against the real server: the figures of a paper
drawn from the static gallery files with caption, source and parameters; the table of the papers'
numbers; the button that opens the same case in the main views."""

from __future__ import annotations

import json

import pytest

from browser_helpers import js_errors, open_view

pytestmark = [pytest.mark.browser, pytest.mark.timeout(240)]


def test_gallery_shows_figures_table_and_opens_the_case(dash, server, screenshots):
    index = json.loads(server.get("/gallery/table.json"))
    doc = json.loads(server.get("/gallery/paper_001.json"))
    open_view(dash, "gallery", "paper=001")
    cards = dash.locator(".view-gallery .gallery-card")
    cards.first.wait_for(state="visible", timeout=30_000)
    assert cards.count() == len(doc["figures"])
    n_panels = sum(len(f["panels"]) for f in doc["figures"])
    dash.wait_for_function("(n) => [...document.querySelectorAll('.view-gallery .plot')].filter(p => (p.data || []).length).length >= n",
                           arg=n_panels, timeout=30_000)
    first = doc["figures"][0]
    card = dash.locator(f'.view-gallery .gallery-card[data-figure="{first["id"]}"]')
    assert first["caption"][:40] in card.inner_text()
    assert first["source"] in card.inner_text()
    rows = dash.locator(".view-gallery .data-table tbody tr")
    assert rows.count() == sum(r["paper"] == "001" for r in index["rows"])
    buttons = dash.locator(".view-gallery .gallery-papers").inner_text()
    assert "003" in buttons and "(later)" not in buttons     # every paper is reproduced (no placeholder)
    dash.screenshot(path=str(screenshots / "view-gallery.png"), full_page=True)
    # open the standstill loop (001 Fig 5) in the hysteresis view
    card.locator("a.gallery-open").click()
    dash.wait_for_function("() => location.hash.startsWith('#/hysteresis')")
    dash.wait_for_selector(".view-hysteresis:not([hidden])", timeout=30_000)
    dash.wait_for_function("() => window.__dmf.app && window.__dmf.app.state().view === 'hysteresis'")
    state = dash.evaluate("() => window.__dmf.app.state()")
    assert state["preset"] == first["preset"]
    assert state["options"]["speeds"] == [0]
    assert js_errors(dash) == []
