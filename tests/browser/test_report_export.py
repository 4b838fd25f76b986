"""The report export in real chromium: one click writes one self-contained HTML file of the current case
(parameters with their sources, the view's plots with the same traces, DMF Lab's version) that draws its
plots offline, from a file, with every network request refused."""

from __future__ import annotations

import json
import pathlib
import re

from browser_helpers import HYST_PLOT, open_view, wait_traces

ROOT = pathlib.Path(__file__).resolve().parents[2]
SHOTS = ROOT / "docs" / "screenshots"


def test_report_is_self_contained(dash, server, browser, tmp_path):
    page = dash
    open_view(page, "hysteresis", "preset=arc-spring-5-mass&p.c_spring=640")
    wait_traces(page, HYST_PLOT, 1, timeout=60_000)
    page.wait_for_timeout(300)
    on_page = page.evaluate("(s) => document.querySelector(s).data.map(t => (t.y || []).length)", HYST_PLOT)
    version = json.loads(server.get("/api/health"))["version"]
    with page.expect_download() as dl:
        page.click(".js-report")
    path = tmp_path / dl.value.suggested_filename
    dl.value.save_as(path)
    assert path.name.startswith("dmflab-arc-spring-5-mass-hysteresis") and path.suffix == ".html"
    html = path.read_text()
    assert f"DMF Lab {version}" in html
    # the vendored library is inside; outside it, no src/href to anything (a URL inside plotly.js's own code
    # is a string it may build links from, not a resource the file loads)
    lib = (ROOT / "frontend" / "vendor" / "plotly-cartesian-4.1.1.min.js").read_text()
    start = html.index("<script>") + len("<script>")
    inlined = html[start : html.index("</script>", start)]
    # the library as vendored, but for "</script" written "<\/script" (the same code, and the element ends once)
    assert inlined == re.sub(r"</(script)", r"<\\/\1", lib, flags=re.I)
    rest = html[:start] + html[start + len(inlined) :]
    assert not re.search(r"(src|href)\s*=", rest)
    # the changed parameter is marked, with its value, unit and source
    row = re.search(r'<tr class="changed"><td>c_spring</td><td class="num">640</td><td>([^<]*)</td>.*?</tr>', html)
    assert row, "c_spring row"
    assert "Table" in row.group(0) or "assumed" in row.group(0) or "00" in row.group(0)

    # open the file with the network closed: the plots are drawn with the page's traces
    ctx = browser.new_context()
    ctx.route("**/*", lambda route: route.abort() if not route.request.url.startswith("file:") else route.continue_())
    offline = ctx.new_page()
    offline.goto(path.as_uri())
    offline.wait_for_function("() => document.querySelectorAll('.js-plotly-plot').length > 0", timeout=30_000)
    drawn = offline.evaluate("() => document.querySelector('.js-plotly-plot').data.map(t => (t.y || []).length)")
    assert drawn == on_page
    SHOTS.mkdir(parents=True, exist_ok=True)
    offline.set_viewport_size({"width": 1366, "height": 900})
    offline.screenshot(path=str(SHOTS / "report-export.png"))
    offline.locator("figure").first.screenshot(path=str(SHOTS / "report-export-plot.png"))
    ctx.close()


def test_report_of_all_views_follows_the_units_switch(dash, tmp_path):
    page = dash
    open_view(page, "hysteresis", "preset=arc-spring-5-mass&speeds=0")
    wait_traces(page, HYST_PLOT, 1, timeout=60_000)
    page.evaluate("() => window.__dmf.app.show('modes', true)")
    page.wait_for_function(
        "() => (document.querySelector('.view-modes .plot-panel .plot').data || []).length > 0", timeout=60_000
    )
    page.select_option(".js-units-angle", "rad")
    page.wait_for_function(f"() => document.querySelector('{HYST_PLOT}').layout.xaxis.title.text.endsWith('[rad]')")
    with page.expect_download() as dl:
        page.click(".js-report-all")
    path = tmp_path / dl.value.suggested_filename
    dl.value.save_as(path)
    assert "-all-views-" in path.name
    html = path.read_text()
    # the open view first, then every other view with a result: here Hysteresis (drawn before); views
    # never opened have none and are left out
    views = re.findall(r'<section class="report-view" data-view="([^"]+)"', html)
    assert views[0] == "modes" and "hysteresis" in views and "orders" not in views, views
    figures = json.loads(html[html.index("var FIGURES = ") + 14 : html.index(";\nFIGURES.forEach")])
    x_titles = [((f["layout"].get("xaxis") or {}).get("title") or {}).get("text", "") for f in figures]
    assert any(t.endswith("[rad]") for t in x_titles), x_titles  # the loop's twist axis as drawn
    # a parameter in degrees is given in radians beside its source's unit: Phi_nom 155° = 2.705 rad
    row = re.search(r"<tr><td>Phi_nom</td><td class=\"num\">155</td><td>°</td><td class=\"num\">([^<]*)</td>", html)
    assert row and row.group(1) == "2.705 rad", row
    assert "angles in rad" in html
    # the open view only, as before
    with page.expect_download() as dl:
        page.click(".js-report")
    one = pathlib.Path(dl.value.path()).read_text()
    assert re.findall(r'<section class="report-view" data-view="([^"]+)"', one) == ["modes"]
    page.select_option(".js-units-angle", "°")
