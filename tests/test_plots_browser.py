"""The live plots in a real (headless) browser: after a chart's value range changes (the server sends new
scales), it still shows the last seconds of data, not an empty [0, 1] time axis."""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not __import__("os").path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from ui_support import wait_until  # noqa: E402

from floatgs.ui.app import GroundStation  # noqa: E402
from floatgs.ui.browser import chromium, free_port, open_page  # noqa: E402
from floatgs.ui.commands import vehicle_sources  # noqa: E402

CHARTS_JS = """() => Object.values(window.__viserTestpoints?.uplots ?? {}).map(tp => ({
    title: tp.chart.root.querySelector('.u-title')?.textContent ?? '', created: tp.createCount,
    x_min: tp.chart.scales.x.min, x_max: tp.chart.scales.x.max, n: tp.chart.data[0].length}))"""


def test_a_chart_given_a_new_range_still_shows_its_window():
    station = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="empty")
    station.start()
    try:
        with chromium() as browser:
            page = open_page(browser, station.url, width=1280, height=800)
            wait_until(lambda: station.ownership.holder is not None, what="control")
            station.panels.plot_panel.expand()
            wait_until(lambda: len(page.evaluate(CHARTS_JS)) >= 5, what="five charts")
            page.get_by_role("button", name="Take off", exact=True).click()
            page.get_by_role("button", name="Confirm take off").click()
            wait_until(lambda: station.vehicle.state().position_m[2] > 0.6, 30.0, "flying")

            # the climb moves the position chart's value range (the server's record of what it sent)
            wait_until(lambda: station.panels.plots.ranges.get("positionm", (0.0, 0.0))[1] >= 0.6, 30.0,
                       "a new position range")
            window_s = station.history.window_s

            def every_chart_shows_its_window() -> bool:
                charts = page.evaluate(CHARTS_JS)
                return len(charts) >= 5 and all(
                    c["x_min"] == pytest.approx(-window_s) and c["x_max"] == pytest.approx(0.0) and c["n"] > 20
                    for c in charts)

            wait_until(every_chart_shows_its_window, 20.0, f"every chart on [-{window_s:.0f}, 0] s with data")
            page.close()
    finally:
        station.stop()


def test_software_webgl_draws_the_3d_view_at_half_resolution_unless_the_address_says_otherwise():
    station = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="empty")
    station.start()
    try:
        with chromium() as browser:
            for suffix, dpr in (("", 0.5), ("?fixedDpr=1", 1.0)):
                page = open_page(browser, station.url + suffix, width=1280, height=800)
                renderer = page.evaluate("""() => { const gl = document.createElement('canvas').getContext('webgl');
                    const i = gl.getExtension('WEBGL_debug_renderer_info');
                    return i ? gl.getParameter(i.UNMASKED_RENDERER_WEBGL) : ''; }""")
                assert "swiftshader" in renderer.lower() or "llvmpipe" in renderer.lower(), renderer
                assert page.evaluate("() => parseFloat(new URLSearchParams(location.search).get('fixedDpr'))") == dpr

                def canvas_scale(page=page, dpr=dpr) -> float | None:  # the 3-D view: the largest canvas
                    s = page.evaluate("""() => { const cs = [...document.querySelectorAll('canvas')]
                        .filter(c => c.width > 0).sort((a, b) => b.clientWidth - a.clientWidth);
                        return cs.length ? cs[0].width / cs[0].clientWidth : null; }""")
                    return s if s is not None and s == pytest.approx(dpr, abs=0.02) else None

                wait_until(canvas_scale, 30.0, f"the 3-D view drawn at {dpr}× the window's resolution")
                page.close()
    finally:
        station.stop()
