"""Go to past an obstacle: planned round it by the free side or over it (`detour`), flown, and
arriving without touching anything; refused with the reason where there is no way round."""

from __future__ import annotations

import math

import numpy as np
from ui_support import wait_until

from floatgs.scene import obstacle_near_path
from floatgs.ui.app import GroundStation, scene_spec, scene_workspace
from floatgs.ui.browser import free_port
from floatgs.ui.commands import vehicle_sources
from floatgs.ui.workspace_fit import CLEARANCE_M, detour, detour_path, sampled_path, straight_path_problem


def test_detour_goes_round_the_pillar_over_the_hurdle_and_not_through_the_gap_wall():
    spec = scene_spec("obstacles")
    ws = scene_workspace(spec, 0.15)
    for start, goal in (((0.2, -0.1, 0.9), (0.8, -0.1, 0.9)), ((-0.8, 0.0, 0.5), (0.2, 0.0, 0.5))):
        assert straight_path_problem(spec, start, goal) is not None
        via = detour(spec, ws, start, goal)
        assert via is not None and ws.clamp(via)[1] == []  # inside the workspace
        path = sampled_path(detour_path(start, via, goal, (0.0, 0.0, 0.0), "fa"))
        assert obstacle_near_path(spec, path, CLEARANCE_M) is None  # the flown reference is clear
        assert np.allclose(path[-1], goal)
    gap = scene_spec("gap")  # the wall spans the workspace: no way round but the slot
    assert detour(gap, scene_workspace(gap, 0.15), (-1.2, 0.0, 1.1), (1.2, 0.0, 1.0)) is None


def test_go_to_past_the_pillar_flies_round_it_without_contact():
    station = GroundStation(vehicle_sources(tlog_dir=None), port=free_port(), scene="obstacles")
    station.start()
    try:
        vehicle = station.vehicle
        vehicle.arm()
        wait_until(lambda: vehicle.state().armed, 10.0, "armed")
        start, goal = (0.2, -0.1, 0.9), (0.8, -0.1, 0.9)
        station.panels.setpoint.command_setpoint(None, start, (0.0, 0.0, 0.0), None)
        wait_until(lambda: math.dist(vehicle.state().position_m, start) < 0.03, 60.0, "at the start")
        station.panels.setpoint.command_setpoint(None, goal, (0.0, 0.0, 0.0), None)  # straight: through the pillar
        assert station.missions.running(station.caps) == "go around"
        closest = [math.inf]

        def arrived() -> bool:
            p = vehicle.state().position_m
            closest[0] = min(closest[0], math.hypot(p[0] - 0.5, p[1] + 0.1))
            return math.dist(p, goal) < 0.03 and station.missions.running(station.caps) is None

        wait_until(arrived, 90.0, "round the pillar at the goal")
        assert station.caps.contacts.scene_contacts() == {}  # never touched anything
        assert closest[0] > 0.08 + 0.1  # kept clear of the pillar (radius 8 cm)
    finally:
        station.stop()
