"""The pilot's view in every scene, in a headless browser: a figure-8 stays inside the workspace
(sampled poses, as the vehicle reports them and as the browser draws them), and "Go to" through the
gap's wall is refused with the reason; touching the wall raises one alert; the scene mission ends with
the verdict `floatgs scene` prints."""

from __future__ import annotations

import shutil
import time

import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not __import__("os").path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from ui_support import airborne, browser_station_fixtures, wait_until  # noqa: E402

from floatgs.ui.browser import drone_pose  # noqa: E402
from floatgs.ui.missions import FIGURE8_UA  # noqa: E402

TRACKING_M = 0.1  # the drone may lag its reference by this much at the edge of the box


station, browser, page = browser_station_fixtures("gap")


def test_go_to_through_the_wall_is_refused(page, station):
    airborne(page, station)
    before = station.panels.setpoint.last_setpoint
    box = page.locator("input.mantine-TextInput-input").filter(visible=True).last
    box.fill("1.2, 0, 1")
    box.press("Enter")
    goto = station.panels.fields.of(station.ownership.holder).goto  # this browser's own box
    wait_until(lambda: goto.value == "1.2, 0, 1", 5.0, "the typed position")
    page.get_by_role("button", name="Go", exact=True).click()
    page.get_by_text("Setpoint refused").first.wait_for(timeout=10000)
    page.get_by_text("wall").first.wait_for(timeout=5000)
    assert station.panels.setpoint.last_setpoint == before  # nothing was sent
    time.sleep(1.0)
    assert station.vehicle.state().position_m[0] < -0.5  # still on its side of the wall


def test_touching_the_wall_raises_one_alert_in_the_state_bar(page, station):
    from floatgs.vehicle import Setpoint

    if not station.vehicle.state().armed:
        airborne(page, station)
    # Past the UI's refusal, as another ground station or a script could: into the left panel.
    station.vehicle.set_setpoint(Setpoint((0.3, -0.5, 0.9), (0.0, 0.0, 0.0)))
    page.locator(".fgs-banner", has_text="CONTACT with the wall").first.wait_for(timeout=30000)
    assert station.caps.contacts.scene_contacts()["the wall"] > 0
    time.sleep(2.0)  # more contact ticks: the same notification, updated in place
    titles = [t.split("\n")[0] for t in page.locator(".mantine-Notification-root").all_inner_texts()]
    assert titles.count("Contact: the wall") == 1, titles
    station.vehicle.set_setpoint(Setpoint((-1.2, 0.0, 1.1), (0.0, 0.0, 0.0)))  # back clear of the wall
    wait_until(lambda: station.vehicle.state().position_m[0] < -0.8, 30.0, "back on the start side")


def test_the_scene_mission_ends_with_the_headless_commands_verdict(page, station):
    from floatgs.ui.missions import SCENE_MISSION

    if not station.vehicle.state().armed:
        airborne(page, station)
    station.panels.mission_panel.mission.value = SCENE_MISSION
    page.get_by_role("button", name="Start", exact=True).click()
    page.get_by_text("Scene mission PASSED").first.wait_for(timeout=180000)  # flown at real time, then judged
    result = station.caps.results.scene_result()
    assert result["passed"] is True and result["traversed"] is True and result["penetrations"] == 0
    panel = page.get_by_text("Last scene mission: PASSED").first
    panel.wait_for(timeout=10000)
    page.get_by_role("cell", name="min_clearance_m").first.wait_for(timeout=5000)  # the command's keys


@pytest.mark.parametrize("scene", ["gap", "watering", "curtain"])
def test_a_figure8_stays_inside_the_workspace(page, station, scene):
    if station.scene_name != scene:
        station.switch_scene(scene)  # (the scene selector itself is tested elsewhere)
    airborne(page, station)
    station.panels.mission_panel.mission.value = FIGURE8_UA
    page.get_by_role("button", name="Start", exact=True).click()
    wait_until(lambda: station.missions.running(station.caps), 10.0, "the mission")
    lo, hi = station.workspace.min_m, station.workspace.max_m
    samples, drawn = [], []
    t_end = time.monotonic() + 90.0
    while station.missions.running(station.caps) and time.monotonic() < t_end:
        samples.append(station.vehicle.state().position_m)
        pose = drone_pose(page)
        if pose is not None:
            drawn.append(pose["position"])
        time.sleep(0.1)
    assert not station.missions.running(station.caps), "the mission did not end"
    assert len(samples) > 20 and len(drawn) > 10  # sampled through the flight (the curtain's fitted path is short)
    for p in samples + drawn:
        for i in range(3):
            assert lo[i] - TRACKING_M <= p[i] <= hi[i] + TRACKING_M, (scene, "xyz"[i], p)
