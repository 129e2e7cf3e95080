"""The plan editor in a headless browser: clicks on the floor place waypoints, Upload puts the mission
(take-off, the waypoints, land) on a MAVLink vehicle and Start flies it there, by itself."""

from __future__ import annotations

import os
import shutil

import pytest

pytest.importorskip("playwright.sync_api", reason="the browser tests need the Python playwright package")
if shutil.which("chromium") is None and not os.path.exists("/usr/bin/chromium"):
    pytest.skip("the browser tests need Debian's chromium (.ci/run installs it)", allow_module_level=True)

from link_support import free_udp_port, running_sitl, wait_until  # noqa: E402
from test_pilot_link_browser import _connect, station  # noqa: E402, F401 - the fixture: a station on the empty scene

from floatgs.link import mission_items as mi  # noqa: E402
from floatgs.link.mission_plans import waypoint_mission  # noqa: E402
from floatgs.ui.browser import chromium, open_page  # noqa: E402
from floatgs.ui.plan_panel import floor_point  # noqa: E402


def test_a_click_ray_meets_the_floor_and_the_plan_takes_off_first():
    assert floor_point((0.0, 0.0, 2.0), (0.5, 0.0, -1.0)) == (1.0, 0.0)
    assert floor_point((0.0, 0.0, 2.0), (0.0, 0.0, 1.0)) is None  # looking up
    items = waypoint_mission([(1.0, 0.0, 1.146), (1.0, 1.0, 1.146)], 0.146)
    assert [i.command for i in items] == [mi.MAV_CMD_NAV_TAKEOFF, mi.MAV_CMD_NAV_WAYPOINT, mi.MAV_CMD_NAV_WAYPOINT,
                                          mi.MAV_CMD_NAV_LAND]
    assert abs(items[0].z - 1.0) < 1e-6 and waypoint_mission([], 0.146) == []


def test_click_to_place_upload_and_start(station):  # noqa: F811 - the imported fixture
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot="float") as (sim, server), chromium() as browser:
        page = open_page(browser, station.url, width=1280, height=800)
        assert wait_until(lambda: station.ownership.holder is not None, 10)
        _connect(page, station, f"udpin:127.0.0.1:{port}")
        assert wait_until(lambda: station.source == "MAVLink" and station.vehicle.link_status()["connected"], 15)
        page.get_by_text("Plan (on the vehicle)").click()
        page.get_by_text("Click the floor to add").click()
        plan = station.panels.plan_panel
        for x in (700, 860):  # the 3-D view's lower part (right of the panel): the floor before the camera
            page.mouse.click(x, 650)
        assert wait_until(lambda: len(plan.waypoints) == 2, 10), plan.waypoints
        assert all(abs(z - 1.0) < 1e-9 for _, _, z in plan.waypoints)
        page.get_by_role("button", name="Upload").click()
        assert wait_until(lambda: len(server.missions.plans[mi.MAV_MISSION_TYPE_MISSION]) == 4, 15)
        page.get_by_role("button", name="Start", exact=True).last.click()  # the plan's (the Missions folder has one)
        assert wait_until(lambda: server.runner.active, 15)
        assert wait_until(lambda: server.missions.current >= 2, 60)  # flying to the clicked waypoints
