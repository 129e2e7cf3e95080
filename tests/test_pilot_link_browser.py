"""The pilot's view over MAVLink, in a headless browser: "Connected" only after a heartbeat, and a
vehicle that dies mid-mission raises the red banner within 3 s and stops the mission; over the FLOAT
and the PX4 personas of `floatgs sitl`."""

from __future__ import annotations

import contextlib
import os
import re
import shutil
import time

import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not os.path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from link_support import free_udp_port, running_sitl, wait_until  # noqa: E402

from floatgs.ui.app import STATUS_HZ, GroundStation  # noqa: E402
from floatgs.ui.browser import chromium, free_port, open_page  # noqa: E402
from floatgs.ui.commands import vehicle_sources  # noqa: E402
from floatgs.ui.missions import ATTITUDE_SINE  # noqa: E402


def _toast_titles(page) -> list[str]:
    return [t.split("\n")[0] for t in page.locator(".mantine-Notification-root").all_inner_texts()]


def _connect(page, station, url: str) -> None:
    page.get_by_role("combobox").first.click()
    page.get_by_role("option", name="MAVLink").click()
    mine = station.panels.fields.of(station.ownership.holder)
    assert wait_until(lambda: any(b.input_value() == mine.connection.value for b in
                                  page.locator("input.mantine-TextInput-input").filter(visible=True).all()), 5)
    box = next(b for b in page.locator("input.mantine-TextInput-input").filter(visible=True).all()
               if b.input_value() == mine.connection.value)
    box.fill(url)
    box.press("Enter")
    assert wait_until(lambda: mine.connection.value == url, 5)
    page.get_by_role("button", name="Connect", exact=True).click()


@pytest.fixture
def station(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # MAVLink sessions are recorded to ./tlogs
    st = GroundStation(vehicle_sources(), port=free_port(), scene="empty")
    st.start()
    yield st
    st.stop()


def test_a_dead_port_never_shows_connected(station):
    with chromium() as browser:
        page = open_page(browser, station.url, width=1280, height=800)
        assert wait_until(lambda: station.ownership.holder is not None, 10)
        _connect(page, station, f"udpin:127.0.0.1:{free_udp_port()}")  # nobody sends there
        assert wait_until(lambda: station.source == "MAVLink", 10)
        seen: set[str] = set()
        t_end = time.monotonic() + 8.0
        while time.monotonic() < t_end:
            seen.update(_toast_titles(page))
            time.sleep(0.2)
        assert "Connected" not in seen and "No heartbeat" in seen, seen
        bar = page.locator(".fgs-state-bar").first.inner_text()
        assert "no heartbeat yet" in bar and "NOT CONNECTED" in bar
        page.close()


@pytest.mark.parametrize("autopilot", ["float", "px4"])
def test_a_vehicle_dying_mid_mission_raises_the_banner_and_stops_the_mission(station, autopilot):
    port = free_udp_port()
    with contextlib.ExitStack() as stack, chromium() as browser:
        sim, server = stack.enter_context(running_sitl(f"udpout:127.0.0.1:{port}", autopilot=autopilot))
        page = open_page(browser, station.url, width=1280, height=800)
        assert wait_until(lambda: station.ownership.holder is not None, 10)
        _connect(page, station, f"udpin:127.0.0.1:{port}")
        assert wait_until(lambda: station.source == "MAVLink" and station.vehicle.link_status()["connected"], 15)
        assert "Connected" in _toast_titles(page) or wait_until(lambda: "Connected" in _toast_titles(page), 5)
        page.get_by_role("button", name="Arm", exact=True).click()
        page.get_by_role("button", name="Confirm arm").click()
        assert wait_until(lambda: station.vehicle.state().armed, 15)
        station.panels.mission_panel.mission.value = ATTITUDE_SINE
        page.get_by_role("button", name="Start", exact=True).click()
        assert wait_until(lambda: station.missions.running(station.caps), 10)
        time.sleep(1.0)
        stack.close()  # the vehicle dies: its process and radio are gone
        # Waited for generously (the host may be loaded); the delay is the server's own measure: the
        # heartbeat age when it declared the link lost, which its "Link lost" toast states.
        page.locator(".fgs-banner", has_text="LINK LOST").first.wait_for(timeout=30000)
        assert wait_until(lambda: not station.missions.running(station.caps), 10.0)
        def lost_toast() -> str | None:
            return next((t for t in page.locator(".mantine-Notification-root").all_inner_texts()
                         if t.startswith("Link lost")), None)

        assert wait_until(lambda: lost_toast() is not None, 10.0)
        body = lost_toast()
        assert len([t for t in _toast_titles(page) if t == "Link lost"]) == 1  # one toast per cause
        age_s = float(re.search(r"No heartbeat for ([0-9.]+) s", body).group(1))
        assert age_s <= 3.0 - 1.0 / STATUS_HZ, body  # the banner follows in the same refresh
        assert station.pilot.markers.stale.visible  # the 3-D drone is tagged "LINK LOST"
        station.panels.plot_panel.expand()  # open the plot drawer: every chart says its data is stale
        page.get_by_text("STALE (link lost)").first.wait_for(timeout=10000)
        page.close()


@contextlib.contextmanager
def _taken_off_over(station, autopilot: str, height_m: float):
    """A persona SITL connected from the UI and taken off from its Take off button: (the simulated FLOAT, page)."""
    port = free_udp_port()
    with contextlib.ExitStack() as stack, chromium() as browser:
        sim, _server = stack.enter_context(running_sitl(f"udpout:127.0.0.1:{port}", autopilot=autopilot))
        page = open_page(browser, station.url, width=1280, height=800)
        assert wait_until(lambda: station.ownership.holder is not None, 10)
        _connect(page, station, f"udpin:127.0.0.1:{port}")
        assert wait_until(lambda: station.source == "MAVLink" and station.vehicle.link_status()["connected"], 15)
        page.get_by_role("button", name="Take off", exact=True).click()
        page.get_by_role("button", name="Confirm take off").click()
        assert wait_until(lambda: sim.state().armed and sim.state().position_m[2] > height_m, 30), sim.state()
        yield sim, page
        page.close()


def test_emergency_stop_over_the_px4_persona_disarms_after_its_confirmation(station):
    with _taken_off_over(station, "px4", 0.5) as (sim, page):
        page.get_by_role("button", name="Emergency stop").click()
        page.get_by_text("the drone falls").first.wait_for(timeout=10000)  # what it does, before it does it
        time.sleep(0.5)
        assert sim.state().armed  # nothing happens until confirmed
        page.get_by_role("button", name="STOP THE MOTORS").click()
        assert wait_until(lambda: not sim.state().armed, 10)
        assert wait_until(lambda: not station.vehicle.state().armed, 10)


def test_take_off_and_land_from_the_ui_over_the_ardupilot_persona(station, tmp_path):
    """The persona keeps a landed ArduCopter on the ground under a position target (as ArduCopter does): the
    UI's take-off climbs only because its setpoints wait until the vehicle reports it has left the ground."""
    with _taken_off_over(station, "ardupilot", 0.8) as (sim, page):
        assert station.vehicle.state().autopilot_mode == "GUIDED"
        page.screenshot(path=str(tmp_path / "ardupilot_takeoff.png"))
        page.get_by_role("button", name="Land", exact=True).click()
        assert wait_until(lambda: not sim.state().armed, 60), sim.state()
        assert station.vehicle.state().autopilot_mode == "LAND"
