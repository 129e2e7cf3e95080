"""Scene missions flown headless against their pass criteria, the vehicle's scene API and the CLI."""

from __future__ import annotations

import json

import numpy as np
import pybullet as p
import pytest

from floatgs.cli import main
from floatgs.experiments.scene_curtain import CurtainConfig, compare_curtain, run_curtain
from floatgs.experiments.scene_gap import GapConfig, run_gap
from floatgs.experiments.scene_watering import WateringConfig, run_watering
from floatgs.scene import load_scene
from floatgs.sim.vehicle import SimulatedVehicle


def test_gap_fa_crosses_without_touching():
    r = run_gap(GapConfig(mode="fa"))
    assert r["traversed"] is True
    assert r["penetrations"] == 0
    # rolled 20°: the hull is 180 mm across the 250 mm slot, so ≈ 3.5 cm each side minus tracking error
    assert 0.02 < r["min_clearance_m"] < 0.036
    assert r["roll_at_wall_deg"] == pytest.approx(20.0, abs=1.0)
    assert r["passed"]
    assert 250.0 < r["mean_power_w"] < 400.0  # hover ≈ 283 W, a little more in the manoeuvres
    assert r["energy_wh"] == pytest.approx(r["mean_power_w"] * r["sim_s"] / 3600.0, rel=0.01)


def test_gap_ua_cannot_pass_level():
    r = run_gap(GapConfig(mode="ua"))
    assert r["penetrations"] > 0 or not r["traversed"]
    assert r["min_clearance_m"] < 0.005
    assert r["passed"]  # the expected outcome for UA


def test_watering_pours_into_the_pot_while_holding_position():
    spec = load_scene("watering")
    r = run_watering(WateringConfig())
    assert r["poured_kg"] > 0.05
    assert r["mass_end_kg"] == pytest.approx(r["mass_start_kg"] - r["poured_kg"], abs=1e-9)
    assert r["in_pot_fraction"] >= spec.criteria.min_in_pot_fraction
    assert r["pos_err_rmse_m"] <= spec.criteria.max_pos_err_rmse_m
    assert r["landed_kg"] == pytest.approx(r["poured_kg"], rel=1e-6)  # all landed by the end
    assert r["passed"]
    assert r["mean_power_w"] > 283.0 and 0.0 < r["battery_soc_end"] < 1.0  # the can's water is weight


def test_curtain_mission_hooks_and_pulls():
    spec = load_scene("curtain")
    r = run_curtain(CurtainConfig(station=False))
    assert r["hooked"] is True and r["hooked_nodes"] >= 2
    assert r["pull_m"] >= spec.criteria.min_pull_m
    assert r["in_workspace"]
    assert r["max_tilt_deg"] < 10.0
    assert r["passed"]
    assert 250.0 < r["mean_power_w"] < 400.0 and r["energy_wh"] > 0.0


def test_curtain_wake_ordering_float_quad_hex(tmp_path):
    r = compare_curtain(mission=False, station_settle_s=1.5, station_measure_s=0.5, out_dir=str(tmp_path))
    for other in ("quad", "hex"):
        assert r["float_pi_plus_n"] < r[f"{other}_pi_plus_n"]
        assert r["float_wake_deflection_m"] < r[f"{other}_wake_deflection_m"]
        assert 0.0 < r[f"pi_plus_ratio_float_{other}"] < 1.0
    assert r["float_lowest"] is True
    assert r["float_wake_deflection_m"] > 0.005  # the wake does move the cloth
    table = (tmp_path / "curtain_compare.md").read_text()
    assert table == r["table"] and table.count("\n") == 5 and "hexarotor" in table
    assert (tmp_path / "curtain_compare.png").stat().st_size > 10_000


def test_curtain_without_wake_stays_put():
    from floatgs.sim.scenes.curtain import CurtainWorld
    from floatgs.sim.simulation import Simulation

    spec = load_scene("curtain")
    with Simulation(start_position=(0.2, 0.0, 1.0)) as sim:
        world = CurtainWorld(sim, spec, wake=False)
        for _ in range(250):
            world.update(sim, None, None)
        assert world.deflection_m() < 1e-3
        world.close()


def test_simulated_vehicle_scene_api():
    v = SimulatedVehicle(scene="curtain", armed=True)
    try:
        assert v.scene is not None and v.scene.name == "curtain"
        assert v.state().position_m == pytest.approx(v.scene.start_position_m, abs=1e-6)
        mission = v.scene_mission()
        assert mission.duration_s > 0 and hasattr(mission, "sample")
        v.start_mission(mission, "curtain")
        v.run_for(0.2)
        snap = v.scene_snapshot()
        verts, faces = snap["cloth_vertices"], snap["cloth_faces"]
        assert verts.shape == (400, 3) and faces.shape[1] == 3 and faces.max() < 400
        verts[:] = 0.0  # a copy: the world is untouched
        assert v.scene_snapshot()["cloth_vertices"].max() > 1.0
    finally:
        v.close()
    w = SimulatedVehicle(scene=load_scene("watering"))  # disarmed: on the floor below the start
    try:
        assert w.state().position_m[2] == pytest.approx(w.standing_height_m, abs=1e-3)
        assert w.scene_snapshot()["water_drops"].shape == (0, 3)
    finally:
        w.close()
    plain = SimulatedVehicle()
    try:
        assert plain.scene is None and plain.scene_mission() is None and plain.scene_snapshot() == {}
    finally:
        plain.close()


def test_vehicle_pours_water_drops_in_the_loop():
    v = SimulatedVehicle(scene="watering", armed=True)
    try:
        v.start_mission(v.scene_mission(), "watering")
        v.run_for(9.0)
        drops = v.scene_snapshot()["water_drops"]
        assert len(drops) > 10 and np.all(np.isfinite(drops))
    finally:
        v.close()


def test_cli_scene_json_and_unknown(capsys, tmp_path):
    assert main(["scene", "gap", "--json", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out.strip().splitlines()
    result = json.loads(out[-1])
    assert result["penetrations"] == 0 and result["traversed"] is True
    assert (tmp_path / "gap_fa.png").stat().st_size > 10_000
    assert main(["scene", "moon"]) == 2
    err = capsys.readouterr().err
    assert "moon" in err and "gap" in err and "curtain" in err and "watering" in err
    assert main(["scene", "gap", "--vehicle", "quad"]) == 2
    assert "--vehicle" in capsys.readouterr().err


def test_set_plant_mass_keeps_inertia():
    import pybullet as p

    from floatgs.sim.simulation import Simulation

    with Simulation() as sim:
        sim.set_plant_mass(1.1)
        mass, _, inertia = p.getDynamicsInfo(sim.body, -1, physicsClientId=sim.client)[:3]
        assert mass == pytest.approx(1.1)
        assert inertia == pytest.approx(sim.plant.body.inertia_kg_m2)


def test_watering_level_can_does_not_pour():
    # UA flies the same waypoints level (roll and pitch from flatness): the outlet stays above the water
    r = run_watering(WateringConfig(mode="ua"))
    assert r["poured_kg"] == 0.0
    assert not r["passed"]


def test_curtain_shared_world_hooks_the_drone_itself():
    """The plainer variant: cloth in the drone's world, hooks anchored on the drone body, drag per physics step."""
    import dataclasses

    from floatgs.control.waypoints import WaypointPath
    from floatgs.experiments.tracking import fly
    from floatgs.sim.scenes.curtain import CurtainWorld
    from floatgs.sim.simulation import Simulation

    spec = load_scene("curtain")
    spec = dataclasses.replace(spec, params=dataclasses.replace(spec.params, shared_world=True))
    path = WaypointPath(spec.waypoints[:3])  # approach, engage, start pulling
    with Simulation(start_position=spec.start_position_m) as sim:
        world = CurtainWorld(sim, spec)
        assert world.cloth.client == sim.client and world.cloth.holder == sim.body
        hooks = len(sim.physics_hooks)
        fly(sim, path, world=world, duration_s=path.event_time("engage") + 1.5)
        assert len(sim.physics_hooks) == hooks
        assert world.hooked and world.hooks_held >= 2
        assert world.pull_m > 0.02  # the hooked nodes follow the drone back
        assert world.deflection_m() < 0.5
        bodies, tips = p.getNumBodies(physicsClientId=sim.client), world.hooks_held
        sim.reset(spec.start_position_m)
        world.reset()  # a fresh cloth in the drone's world, the tips gone with the old one
        assert p.getNumBodies(physicsClientId=sim.client) == bodies - tips
        assert not world.hooks_held and world.deflection_m() == 0.0 and len(sim.physics_hooks) == hooks
        rest = world.positions.copy()
        fly(sim, WaypointPath(spec.waypoints[:1]), world=world, duration_s=0.2)
        moved = float(np.max(np.linalg.norm(world.positions - rest, axis=1)))
        assert 0.0 < moved < 0.05  # the new cloth is stepped with the drone's world, and hangs


def test_the_curtain_lets_go_when_the_hooks_release():
    """Pull, push back, release, back off 14.5 cm: the hooked nodes stay at the curtain's plane (a
    soft-body anchor the classic world cannot remove would drag them along with the drone)."""
    from floatgs.control.waypoints import WaypointPath
    from floatgs.experiments.tracking import fly
    from floatgs.sim.scenes.curtain import CurtainWorld
    from floatgs.sim.simulation import Simulation

    spec = load_scene("curtain")
    path = WaypointPath(spec.waypoints)
    with Simulation(start_position=spec.start_position_m) as sim:
        world = CurtainWorld(sim, spec)
        try:
            fly(sim, path, world=world)
            assert world.hooked and not world.hooks_held and world.pull_m >= spec.criteria.min_pull_m
            drone_x = sim.true_state().position[0]
            tips_x = world.hook_tips(sim)[:, 0]
            nodes_x = world.positions[world.hooked_nodes, 0]
        finally:
            world.close()
    assert drone_x < spec.params.plane_x_m - 0.25 and tips_x.max() < spec.params.plane_x_m - 0.1  # backed off
    assert nodes_x.min() > spec.params.plane_x_m - 0.03, nodes_x  # the cloth hangs back in its plane


def test_curtain_missions_flown_again_in_one_world_do_not_pile_up_hook_tips():
    """Three missions in one world, each from a reset (as the live mission starts): the cloth's world
    holds the same bodies after each (the cloth, the proxy and this mission's tips; the old tips go
    with the old cloth) and every mission pulls the fresh cloth as far as its criterion asks."""
    from floatgs.control.waypoints import WaypointPath
    from floatgs.experiments.tracking import fly
    from floatgs.sim.scenes.curtain import CurtainWorld
    from floatgs.sim.simulation import Simulation

    spec = load_scene("curtain")
    path = WaypointPath(spec.waypoints)
    with Simulation(start_position=spec.start_position_m) as sim:
        world = CurtainWorld(sim, spec)
        try:
            at_rest = world.cloth_world_bodies()
            after, pulls = [], []
            for _ in range(3):
                sim.reset(spec.start_position_m)
                world.reset()
                assert world.cloth_world_bodies() == at_rest
                assert world.deflection_m() == 0.0 and not world.hooked and world.pull_m == 0.0
                fly(sim, path, world=world)
                assert world.hooked and not world.hooks_held
                after.append(world.cloth_world_bodies())
                pulls.append(world.pull_m)
        finally:
            world.close()
    assert after == [at_rest + len(spec.params.hooks_body_m)] * 3
    assert min(pulls) >= spec.criteria.min_pull_m, pulls
    assert max(pulls) - min(pulls) < 0.01, pulls  # each mission meets the same cloth
