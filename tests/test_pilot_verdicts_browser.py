"""The watering and curtain scene missions in the pilot's view, in a headless browser: each ends with
the verdict and the figures `floatgs scene NAME --json` prints (the kind's own metrics function);
touching the curtain's cloth with the hull raises the contact alert."""

from __future__ import annotations

import shutil

import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not __import__("os").path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from ui_support import airborne, browser_station_fixtures  # noqa: E402

station, browser, page = browser_station_fixtures("watering")

FIGURES = {"watering": ("in_pot_fraction", "poured_kg", "pot_contacts"),
           "curtain": ("hooked", "pull_m", "cloth_contacts")}


@pytest.mark.parametrize("scene", ["watering", "curtain"])
def test_the_scene_mission_ends_with_its_verdict(page, station, scene):
    from floatgs.ui.missions import SCENE_MISSION

    if station.scene_name != scene:
        station.switch_scene(scene)  # (the scene selector itself is tested elsewhere)
    airborne(page, station)
    station.panels.mission_panel.mission.value = SCENE_MISSION
    page.get_by_role("button", name="Start", exact=True).click()
    page.get_by_text("Scene mission PASSED").first.wait_for(timeout=240000)  # flown at real time, then judged
    result = station.caps.results.scene_result()
    assert result["scene"] == scene and result["passed"] is True
    page.get_by_text("Last scene mission: PASSED").first.wait_for(timeout=10000)
    for key in FIGURES[scene]:  # the headless command's keys, in the Missions panel's table
        page.get_by_role("cell", name=key, exact=True).first.wait_for(timeout=5000)
    assert station.caps.contacts.scene_contacts() == {}  # the hooks' grasp, the pour: no contact alert
    assert page.locator(".fgs-banner", has_text="CONTACT").count() == 0


def test_touching_the_curtain_raises_the_contact_alert(page, station):
    from floatgs.vehicle import Setpoint

    station.switch_scene("curtain")  # a fresh drone and cloth, at rest
    airborne(page, station)
    plane_x = station.scene_spec.params.plane_x_m
    # Past the UI's workspace, as another ground station or a script could: the hull into the cloth.
    station.vehicle.set_setpoint(Setpoint((plane_x, 0.0, 1.0), (0.0, 0.0, 0.0)))
    page.locator(".fgs-banner", has_text="CONTACT with the curtain").first.wait_for(timeout=30000)
    assert station.caps.contacts.scene_contacts()["the curtain"] > 0
    page.get_by_text("Contact: the curtain").first.wait_for(timeout=5000)
