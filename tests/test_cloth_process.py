"""The curtain's cloth in a process of its own: the same numbers as in this one, and a process that
dies mid-mission is a fault the vehicle survives."""

import dataclasses
import os
import signal
import time

import numpy as np

from floatgs.scene import load_scene
from floatgs.sim.scenes.base import float_jets
from floatgs.sim.scenes.cloth import Cloth, ClothProcess, pack_step, pack_step_request, unpack_step, unpack_step_request
from floatgs.sim.scenes.curtain import drone_motion
from floatgs.sim.simulation import Simulation
from floatgs.sim.vehicle import SimulatedVehicle


def test_packed_step_request_and_result_cross_unchanged():
    spec = load_scene("curtain")
    with Simulation(start_position=(0.3, 0.0, 1.0)) as sim:
        sim.armed = True
        sim.last_state = sim.true_state()
        drone, jets = drone_motion(sim), float_jets(sim) * 2
    back_drone, back_jets, dt = unpack_step_request(pack_step_request(drone, jets, 0.004))
    assert back_drone == drone and back_jets == jets and dt == 0.004
    cloth = Cloth.own_world(spec.params, sim.plant, drone, 0.004)
    try:
        out = cloth.step(drone, jets, 0.004)
    finally:
        cloth.close()
    back = unpack_step(pack_step(out))
    assert back.force_n == out.force_n and back.torque_nm == out.torque_nm
    assert np.array_equal(back.positions, out.positions)


def test_the_cloth_in_its_own_process_steps_exactly_as_in_this_one():
    """The drone hovering near the curtain, its jet on: 200 steps, then a hook taking the cloth and
    100 more; nodes, force and torque equal to the last bit, step by step."""
    spec = load_scene("curtain")
    with Simulation(start_position=(0.345, 0.0, 1.0)) as sim:
        sim.armed = True
        sim.last_state = sim.true_state()
        drone, jets = drone_motion(sim), float_jets(sim)
        here = Cloth.own_world(spec.params, sim.plant, drone, 0.004)
        there = ClothProcess(spec.params, sim.plant, drone, 0.004)
        try:
            assert there.pid != os.getpid() and np.array_equal(here.positions, there.positions)
            for k in range(300):
                if k == 200:
                    tips = [(0.505, 0.0, 1.17), (0.505, 0.0, 0.83)]
                    args = (tips, spec.params.hooks_body_m, (0.0, 0.0, 0.0, 1.0), spec.params.hook_engage_m)
                    taken = here.engage(*args)
                    assert taken == there.engage(*args) and taken[0] and taken[1] == 2
                moved = drone if k < 200 else dataclasses.replace(
                    drone, position_m=(0.345 - 0.0005 * (k - 200), 0.0, 1.0), velocity_m_s=(-0.125, 0.0, 0.0))
                here.start_step(moved, jets, 0.004)
                there.start_step(moved, jets, 0.004)
                a, b = here.finish_step(), there.finish_step()
                assert a.force_n == b.force_n and a.torque_nm == b.torque_nm, k
                assert np.array_equal(a.positions, b.positions), k
            assert here.body_count() == there.body_count() == 4  # the cloth, the proxy, two tips
            assert np.max(np.abs(a.positions[:, 0] - here.renew()[:, 0])) > 0.01  # the hooks pulled it
        finally:
            here.close()
            there.close()
    assert not there.alive


def test_a_cloth_process_killed_mid_mission_is_a_fault_the_vehicle_survives():
    v = SimulatedVehicle(scene="curtain", armed=True)
    try:
        v.start_mission(v.scene_mission(), "curtain")
        v.run_for(0.2)
        world = v.scene_world
        first = world.cloth.pid
        os.kill(first, signal.SIGKILL)
        time.sleep(0.2)
        v.run_for(0.1)
        status = v.state().status_text
        assert v.faults == 1 and "cloth world" in status and "process is gone" in status, status
        assert not v.state().armed
        assert world.cloth.alive and world.cloth.pid != first  # started again, at rest
        assert world.deflection_m() == 0.0
        v.arm()
        v.run_for(0.3)
        assert v.state().armed and v.faults == 1
        assert v.scene_snapshot()["cloth_vertices"].shape == (400, 3)
    finally:
        v.close()


def test_a_cloth_step_has_a_whole_control_tick_and_its_force_drives_the_next():
    """The cloth's step starts after a tick's physics and is finished only before the drone's physics
    step `FORCE_LAG_PHYSICS_STEPS` later, the next tick's first: its process steps while the loop flies a
    whole tick. From there on, every drone step gets that step's force, until the next one's is due."""
    from floatgs.control.trajectories import Hold
    from floatgs.sim.scenes.curtain import FORCE_LAG_PHYSICS_STEPS, CurtainWorld

    spec = load_scene("curtain")
    with Simulation(start_position=(0.345, 0.0, 1.0)) as sim:
        world = CurtainWorld(sim, spec)
        try:
            assert world.force_lag == FORCE_LAG_PHYSICS_STEPS == sim.substeps == 2 and world.every == 2
            steps_done, events, applied = [0], [], []
            cloth = world.cloth

            def start_step(*args):
                events.append(("start", steps_done[0]))
                Cloth.start_step(cloth, *args)

            def finish_step():
                events.append(("finish", steps_done[0]))
                out = Cloth.finish_step(cloth)
                events.append(("force", out.force_n))
                return out

            cloth.start_step, cloth.finish_step = start_step, finish_step

            def drone_step(s: Simulation) -> None:  # after the coupling hook: what this drone step gets
                applied.append(world.force_n)
                steps_done[0] += 1

            sim.physics_hooks.append(drone_step)
            sim.armed = True
            ref = Hold((0.345, 0.0, 1.0)).sample(0.0)
            world.engage(sim)
            for _ in range(40):
                sim.step(ref)
                world.update(sim, None, None)
        finally:
            world.close()
    starts = [n for kind, n in events if kind == "start"]
    finishes = [n for kind, n in events if kind == "finish"]
    forces = [f for kind, f in events if kind == "force"]
    assert len(starts) == 20 and len(finishes) == 19
    assert all(f - s == FORCE_LAG_PHYSICS_STEPS for s, f in zip(starts, finishes, strict=False))  # a tick between
    assert any(f != (0.0, 0.0, 0.0) for f in forces)  # hooked: the cloth pulls
    for f, nxt, force in zip(finishes, finishes[1:], forces, strict=False):  # from one finish to the next
        assert applied[f:nxt] == [force] * (nxt - f), f
