"""A scene's mission flown live by the simulated vehicle (as the ground station flies it) is judged by
the scene kind's own metrics: the same figures and pass / fail as `floatgs scene NAME --json`; the
vehicle counts its contacts with the scene (the pot, the curtain's cloth) for the pilot's alerts."""

from __future__ import annotations

import pytest

from floatgs.experiments.scene_curtain import CurtainConfig, run_curtain
from floatgs.experiments.scene_gap import GapConfig, run_gap
from floatgs.experiments.scene_watering import WateringConfig, run_watering
from floatgs.sim.vehicle import SimulatedVehicle
from floatgs.vehicle import Capabilities

JUDGED = ("passed", "traversed", "penetrations", "contact_ticks", "min_clearance_m", "roll_at_wall_deg",
          "pos_err_max_m", "energy_wh")


def test_the_gap_mission_flown_live_ends_with_the_headless_commands_figures():
    vehicle = SimulatedVehicle(scene="gap", armed=True, battery_charge=0.9)  # a pack flown before
    try:
        assert Capabilities.of(vehicle).results is vehicle
        mission = vehicle.scene_mission()
        vehicle.start_mission(mission, "Scene mission")
        vehicle.run_for(0.5 * mission.duration_s)
        assert vehicle.scene_result() is None  # judged at its end only
        vehicle.run_for(0.5 * mission.duration_s + 2.0)
        live = vehicle.scene_result()
        after = vehicle.state().battery_soc
    finally:
        vehicle.close()
    headless = run_gap(GapConfig())
    assert live is not None and live["scene"] == "gap" and live["mode"] == "fa"
    # the charge left is the vehicle's pack's, as the state bar shows it (the state read later shows no
    # more, up to its snapshot's few ticks of lag), not a full pack's as the headless command's: 0.1 less
    assert after <= live["battery_soc_end"] + 1e-5
    assert live["battery_soc_end"] == pytest.approx(headless["battery_soc_end"] - 0.1, abs=3e-3)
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


def _fly_scene_mission_live(scene: str) -> tuple[dict, dict[str, int]]:
    vehicle = SimulatedVehicle(scene=scene, armed=True)
    try:
        mission = vehicle.scene_mission()
        vehicle.start_mission(mission, "Scene mission")
        vehicle.run_for(mission.duration_s + 2.0)
        return vehicle.scene_result(), vehicle.scene_contacts()
    finally:
        vehicle.close()


def test_the_watering_mission_flown_live_ends_with_the_headless_commands_verdict():
    live, contacts = _fly_scene_mission_live("watering")
    headless = run_watering(WateringConfig())
    assert live is not None and live["scene"] == "watering"
    assert live["passed"] is True and headless["passed"] is True
    for key in ("poured_kg", "landed_kg", "in_pot_fraction", "pos_err_rmse_m", "pour_s", "mass_end_kg",
                "pot_contacts", "energy_wh"):
        assert live[key] == pytest.approx(headless[key], rel=2e-2, abs=1e-3), key
    assert live["pot_contacts"] == 0 and contacts == {}


def test_the_curtain_mission_flown_live_ends_with_the_headless_commands_verdict():
    live, contacts = _fly_scene_mission_live("curtain")
    headless = run_curtain(CurtainConfig(station=False))
    assert live is not None and live["scene"] == "curtain"
    assert live["passed"] is True and headless["passed"] is True
    assert live["hooked"] is True and live["hooked_nodes"] == headless["hooked_nodes"]
    for key in ("pull_m", "max_tilt_deg", "energy_wh"):
        assert live[key] == pytest.approx(headless[key], rel=2e-2, abs=2e-3), key
    # the hooks' grasp is the mission's own: no touch of the cloth by the hull, no alert
    assert live["cloth_contacts"] == headless["cloth_contacts"] == 0 and contacts == {}


def test_flying_into_the_curtain_counts_contacts_with_the_cloth():
    from floatgs.vehicle import Setpoint

    vehicle = SimulatedVehicle(scene="curtain", armed=True)
    try:
        plane_x = vehicle.scene.params.plane_x_m
        vehicle.run_for(1.0)
        assert vehicle.scene_contacts() == {}  # hovering at the start, 35 cm from the cloth
        vehicle.set_setpoint(Setpoint((plane_x, 0.0, 1.0), (0.0, 0.0, 0.0)))  # the hull into the cloth
        vehicle.run_for(4.0)
        assert vehicle.scene_contacts().get("the curtain", 0) > 0
    finally:
        vehicle.close()
