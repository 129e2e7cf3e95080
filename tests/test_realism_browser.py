"""The Realism selector in a headless browser: it rebuilds the simulated drone on the chosen profile,
through the vehicle factory, as a scene switch does (asking first while armed)."""

from __future__ import annotations

import math
import shutil
import time

import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not __import__("os").path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from ui_support import wait_until  # noqa: E402

from floatgs.ui.app import GroundStation  # noqa: E402
from floatgs.ui.browser import chromium, free_port, labelled, open_page  # noqa: E402
from floatgs.ui.commands import vehicle_sources  # noqa: E402


@pytest.fixture(scope="module")
def station():
    st = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="gap")
    st.start()
    yield st
    st.stop()


def _pick(page, name: str) -> None:
    labelled(page, "Realism").click()
    page.get_by_role("option", name=name, exact=True).click()


def test_realism_selector_rebuilds_the_simulated_drone(station, tmp_path):
    assert station.sources.realisms == ("ideal", "hardware") and station.realism == "ideal"
    assert station.vehicle.sim.hardware is None  # the ideal plant
    with chromium() as browser:
        page = open_page(browser, station.url, width=1280, height=800)
        wait_until(lambda: station.ownership.holder is not None, what="control")
        old = station.vehicle
        _pick(page, "hardware")  # disarmed: switches at once
        wait_until(lambda: station.vehicle is not old, 30.0, "a new simulated drone")
        v = station.vehicle
        assert station.realism == "hardware" and v.sim.hardware is not None  # the hardware plant
        assert v.scene is not None and v.scene.name == "gap" and not v.state().armed  # same scene, disarmed
        page.get_by_text("a new simulated drone is ready").first.wait_for(timeout=10000)
        # the setpoint note now gives the tilt this plant's stall-limited servos can hold
        hw_tilt = f"{math.degrees(station.tilt.max_tilt_rad(0.0)):.1f}° in roll or pitch"
        assert station.tilt.max_tilt_rad(0.0) < math.radians(22.0)
        page.get_by_text(hw_tilt).first.wait_for(timeout=10000)
        page.screenshot(path=str(tmp_path / "realism.png"))

        assert v.arm().accepted
        wait_until(lambda: v.state().armed, 10.0, "armed")
        _pick(page, "ideal")
        page.get_by_text("Switch realism while armed?").first.wait_for(timeout=5000)  # asks first
        time.sleep(0.3)
        assert station.vehicle is v and station.realism == "hardware"
        page.get_by_role("button", name="Cancel", exact=True).click()  # cancelled: nothing changes
        wait_until(lambda: labelled(page, "Realism").input_value() == "hardware", 5.0, "the selector reverted")
        assert station.vehicle is v and v.state().armed
        _pick(page, "ideal")
        page.get_by_role("button", name="Switch anyway").click()
        wait_until(lambda: station.realism == "ideal" and station.vehicle is not v, 30.0, "the ideal plant")
        assert station.vehicle.sim.hardware is None and not station.vehicle.state().armed
        page.close()
