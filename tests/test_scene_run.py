"""A scene's mission flown live by the simulated vehicle (as the ground station flies it) is judged by
the scene kind's own metrics: the same figures and pass / fail as `floatgs scene NAME --json`; the
vehicle counts its contacts with the scene (the pot) for the pilot's alerts."""

from __future__ import annotations

import pytest

from floatgs.experiments.scene_gap import GapConfig, run_gap
from floatgs.sim.vehicle import SimulatedVehicle
from floatgs.vehicle import Capabilities

JUDGED = ("passed", "traversed", "penetrations", "contact_ticks", "min_clearance_m", "roll_at_wall_deg",
          "pos_err_max_m", "energy_wh")


def test_the_gap_mission_flown_live_ends_with_the_headless_commands_figures():
    vehicle = SimulatedVehicle(scene="gap", armed=True)
    try:
        assert Capabilities.of(vehicle).results is vehicle
        mission = vehicle.scene_mission()
        vehicle.start_mission(mission, "Scene mission")
        vehicle.run_for(0.5 * mission.duration_s)
        assert vehicle.scene_result() is None  # judged at its end only
        vehicle.run_for(0.5 * mission.duration_s + 2.0)
        live = vehicle.scene_result()
    finally:
        vehicle.close()
    headless = run_gap(GapConfig())
    assert live is not None and live["scene"] == "gap" and live["mode"] == "fa"
    for key in JUDGED:
        assert live[key] == pytest.approx(headless[key], rel=1e-3, abs=1e-5), key
    assert live["passed"] is True


def test_a_stopped_scene_mission_and_other_missions_are_not_judged():
    vehicle = SimulatedVehicle(scene="gap", armed=True)
    try:
        mission = vehicle.scene_mission()
        vehicle.start_mission(mission, "Scene mission")
        vehicle.run_for(2.0)
        vehicle.stop_mission()
        vehicle.run_for(0.2)
        assert vehicle.scene_run is None and vehicle.scene_result() is None
        from floatgs.control.trajectories import Hold

        vehicle.start_mission(Hold((-1.2, 0.0, 1.0), (0.0, 0.0, 0.0)), "hold")
        vehicle.run_for(0.2)
        assert vehicle.scene_run is None
    finally:
        vehicle.close()


def test_flying_into_the_pot_counts_contacts_with_the_pot():
    from floatgs.scene import load_scene
    from floatgs.vehicle import Setpoint

    pot = load_scene("watering").params.pot_center_m
    vehicle = SimulatedVehicle(scene="watering", armed=True)
    try:
        vehicle.run_for(1.0)
        assert vehicle.scene_contacts() == {}  # hovering at the start touches nothing
        vehicle.set_setpoint(Setpoint((pot[0], pot[1], pot[2] + 0.05), (0.0, 0.0, 0.0)))  # into the flowers
        vehicle.run_for(12.0)
        assert vehicle.scene_contacts().get("the pot", 0) > 0
        assert Capabilities.of(vehicle).contacts is vehicle
    finally:
        vehicle.close()
