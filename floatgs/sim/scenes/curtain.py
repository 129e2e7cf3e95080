"""The curtain: a cloth hanging from a rail (`floatgs.sim.scenes.cloth`), the drone's hooks, and the
rotor wake as drag on every cloth node, coupled to the drone's flight.

- The cloth lives in a world of its own (in the ground station, in a process of its own: see
  `CurtainWorld`), coupled to the drone through a proxy: pose and velocity in, force and torque out,
  `cloth_rate_hz` times a second. With `shared_world` it lives in the drone's own world instead,
  stepped with it.
- Hooks: when the mission asks for them ("engage"), each hook takes the cloth nodes within
  `hook_engage_m` of its tip; "release" lets them go (the cloth's tips stay in it until the world is
  reset: a reset, with which every scene mission starts as a headless run starts from a fresh world,
  loads a fresh cloth, so missions flown again do not pile tips up). Engagement is by distance on the
  nodes (soft bodies report no contact points).
- Contact: soft bodies report no contact points either, so a touch of the cloth by the hull is
  found by distance too: `CONTACT_CHECK_HZ` times a second, right after a cloth step, the nodes (not
  hooked: the hooks' grasp is meant) within `CLOTH_MARGIN_M` (the cloth's collision margin) of the
  hull (`near_hull`) are counted (at every cloth step the check would cost ≈ 7 % of the curtain's
  simulation time; a touch lasts longer than 20 ms).
- Wake: before every cloth step (in the shared world, every control tick) the jets are computed from
  the drone (FLOAT's deflected jet, or a replacement `jets_override`: the tilted quadrotor / hexarotor
  of the comparison) and the cloth applies their drag to its nodes.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.geometry import near_hull
from floatgs.airframe.params import AirframeParams
from floatgs.airframe.wake import Jet
from floatgs.control.waypoints import WaypointPath
from floatgs.scene import SceneSpec
from floatgs.sim.flight_log import TrackingLog, with_power
from floatgs.sim.process_host import HostedCallError
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry, float_jets
from floatgs.sim.scenes.cloth import (
    CLOTH_MARGIN_M,
    CLOTH_SOLVER_ITERATIONS,
    Cloth,
    ClothProcess,
    DroneMotion,
    cloth_grid,
)

CONTACT_CHECK_HZ = 50.0  # the hull's touches of the cloth are counted this often (right after a cloth step)
# A cloth step's force acts on the drone from the physics step this many drone steps after the cloth
# step started (at most one fewer than a cloth step spans): 2 of the 4 at 250 Hz, the next control
# tick's first, so the cloth's process steps through a whole tick of the loop, its sleep included, and
# not through one physics step. A lag of 1 and of 2 fly the mission alike (pull within 0.1 mm, on the
# hardware profile too); 3 already loses 4 cm of pull on the hardware profile, and at 4 the cloth and
# the drone step side by side, one cloth step apart, which diverges.
FORCE_LAG_PHYSICS_STEPS = 2


def drone_motion(sim: Any) -> DroneMotion:
    """The drone's true pose and velocity as the cloth's proxy takes them."""
    st = sim.true_state()
    q = st.quat_wxyz
    ang = p.getBaseVelocity(sim.body, physicsClientId=sim.client)[1]
    return DroneMotion(st.position, st.velocity, (q[1], q[2], q[3], q[0]), st.R, ang)


class CurtainWorld(SceneWorld):
    """The cloth in its own PyBullet world, stepped every `every` control ticks and coupled to the drone.

    The cloth's world holds the cloth and a proxy of the drone. At `cloth_rate_hz` the proxy is put at
    the drone's true pose and velocity, the wake drag applied and the cloth's world stepped
    (`Cloth.step`); the cloth's force and torque on the drone are applied to the real drone until the
    next cloth step's are, through `sim.physics_hooks`. The step is started after the drone's physics
    and finished before the drone's physics step `force_lag` steps later, which its force is applied
    to (or when anything needs the cloth first). With `concurrent` (the ground station's live
    vehicle) the cloth's world is in a process of its own (`ClothProcess`) and steps meanwhile on the
    other core: PyBullet holds the GIL while it steps, which took the core the UI's threads share with
    the simulation. The figures are the same either way; headless, where nothing else needs the GIL,
    the round trips would only cost.
    With `shared_world` (scene file or argument) the cloth lives in the drone's own world instead:
    stepped with every physics step, hooks anchored on the drone body itself, drag applied through
    `sim.physics_hooks` before every step. That is the plainer model, but the classic soft-body solver
    (20 iterations, not settable from Python) then costs ≈ 0.45 ms per 1 ms physics step and the
    curtain runs at ≈ 1× real time on this machine, below the 1.5× the UI needs.
    """

    def __init__(self, sim: Any, spec: SceneSpec, wake: bool = True, shared_world: bool | None = None,
                 concurrent: bool = False) -> None:
        super().__init__(sim, spec, concurrent)
        c = self.c = spec.params
        self.shared = c.shared_world if shared_world is None else shared_world
        self.bodies = add_static_geometry(sim.client, [g for g in spec.geometry if g.name != "rail"])
        self._tick = 0
        self.cloth: Cloth | ClothProcess
        if self.shared:  # the cloth in the drone's world: stepped with it, hooks on the drone itself
            self.every, self.dt = 1, sim.physics_dt
            self._in_sim = Cloth(c, sim.client, sim.body, sim.plant.rotors.air_density_kg_m3, sim.ground_body)
            p.setPhysicsEngineParameter(numSolverIterations=CLOTH_SOLVER_ITERATIONS, physicsClientId=sim.client)
            self.cloth = self._in_sim
        else:
            self.every = max(1, int(round(1.0 / (c.cloth_rate_hz * sim.control_dt))))
            self.dt = self.every * sim.control_dt
            self.cloth = self._new_cloth_world()
        self.force_lag = max(1, min(FORCE_LAG_PHYSICS_STEPS, self.every * sim.substeps - 1))
        self._since_start = 0  # the drone's physics steps since the cloth step in progress started
        self._positions = self.rest = self.cloth.positions
        self.n_nodes = len(self.rest)
        self.faces = cloth_grid(c)[1]
        self.color_rgb = np.asarray(c.cloth_color_rgb, dtype=float)
        self.wake_on = wake
        self.jets: list[Jet] = []
        self.jets_override: Callable[[Any], list[Jet]] | None = None
        self.hooks_held = 0  # hooks holding the cloth to the drone now
        self.hooked_nodes: np.ndarray = np.zeros(0, dtype=np.int64)
        self.hooked = False
        self.pull_m = 0.0
        self.cloth_contacts = 0  # free cloth nodes within CLOTH_MARGIN_M of the hull, summed over the checks
        self.contact_every = self.every * max(1, int(round(1.0 / (CONTACT_CHECK_HZ * self.every * sim.control_dt))))
        b = sim.plant.body  # the hull's circumscribed sphere, grown by the margin
        self._reach2_m2 = (float(np.hypot(0.5 * b.hull_diameter_m, 0.5 * b.hull_height_m)) + CLOTH_MARGIN_M) ** 2
        self._hook_rest = np.zeros((0, 3))
        self.force_n: tuple[float, float, float] = (0.0, 0.0, 0.0)  # cloth on the drone, world
        self.torque_nm: tuple[float, float, float] = (0.0, 0.0, 0.0)  # body frame
        self._stepping = False  # a cloth step started and not finished
        self._touch_check: Any = None  # the drone's state to count the hull's touches against after the step
        sim.physics_hooks.append(self._shared_step if self.shared else self._apply_coupling)

    def _new_cloth_world(self) -> Cloth | ClothProcess:
        """The cloth in a world of its own: in a process of its own when `concurrent`, else here."""
        if self.concurrent:
            return ClothProcess(self.c, self.sim.plant, drone_motion(self.sim), self.dt)
        return Cloth.own_world(self.c, self.sim.plant, drone_motion(self.sim), self.dt)

    @property
    def positions(self) -> np.ndarray:
        """The cloth's nodes now (world metres), once a cloth step in progress is done."""
        self._finish_step()
        return self._positions

    def close(self) -> None:
        self.cloth.close()

    def _apply_coupling(self, sim: Any) -> None:
        """Before each physics step of the drone's world: the cloth's force and torque on it (the cloth
        step in progress finished first once `force_lag` of the drone's steps have passed since it started)."""
        if self._stepping:
            if self._since_start >= self.force_lag:
                self._finish_step()
            self._since_start += 1
        if self.force_n[0] or self.force_n[1] or self.force_n[2]:
            pos = sim.last_state.position if sim.last_state is not None else (0.0, 0.0, 0.0)
            p.applyExternalForce(sim.body, -1, self.force_n, pos, p.WORLD_FRAME, physicsClientId=sim.client)
            p.applyExternalTorque(sim.body, -1, self.torque_nm, p.LINK_FRAME, physicsClientId=sim.client)

    def _shared_step(self, sim: Any) -> None:
        """Shared world, before every physics step: read the cloth as the last step left it, its drag
        for this one."""
        cloth = self._in_sim
        cloth.read()
        self._positions = cloth.positions
        cloth.apply_drag(self.jets if self.wake_on else [], self.dt)

    def _start_step(self, sim: Any) -> None:
        """The cloth's world steps from the drone's motion now (`Cloth.step`); it is finished before the
        drone's physics step `force_lag` steps on (`_apply_coupling`), or when anything needs the cloth."""
        self._finish_step()
        self.cloth.start_step(drone_motion(sim), self.jets if self.wake_on else [], self.dt)
        self._stepping, self._since_start = True, 0
        self._touch_check = (sim.last_state or sim.true_state()) if self._tick % self.contact_every == 0 else None

    def _finish_step(self) -> None:
        if not self._stepping:
            return
        self._stepping = False
        out = self.cloth.finish_step()
        self._positions, self.force_n, self.torque_nm = out.positions, out.force_n, out.torque_nm
        if self._touch_check is not None:
            self.cloth_contacts += self.hull_touches(self._touch_check)
        self._note_pull()

    def _note_pull(self) -> None:
        if self.hooks_held:
            d = self._hook_rest[:, 0] - self._positions[self.hooked_nodes, 0]  # away from the plane (−x)
            self.pull_m = max(self.pull_m, float(np.mean(d)))

    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        """Once per control tick: mission hooks, then, when the cloth steps, the wake's jets and the
        step's start (in the shared world, the touches and the pull)."""
        if isinstance(mission, WaypointPath) and t_mission is not None:  # a scene mission: its hook events
            want = mission.active(t_mission, "engage", "release")
            if want and not self.hooks_held:
                self.engage(sim)
            elif not want and self.hooks_held:
                self.release(sim)
        self._tick += 1
        step_cloth = not self.shared and self._tick % self.every == 0
        if self.wake_on and (self.shared or step_cloth):  # the jets are read by the drag only
            self.jets = self.jets_override(sim) if self.jets_override is not None else (
                float_jets(sim) if sim.armed else [])
        if step_cloth:
            self._start_step(sim)
        if self.shared:
            if self._tick % self.contact_every == 0:
                self.cloth_contacts += self.hull_touches(sim.last_state or sim.true_state())
            self._note_pull()

    def hull_touches(self, st: Any) -> int:
        """How many cloth nodes, the hooked ones aside, are within `CLOTH_MARGIN_M` of the hull at the
        drone's state `st`: those inside the hull's circumscribed sphere (grown by the margin) first,
        then in the body frame, q = Rᵀ(p − c), tested by `near_hull`."""
        d = self._positions - np.asarray(st.position)
        inside = np.einsum("ij,ij->i", d, d) < self._reach2_m2  # within the hull's sphere first
        if self.hooks_held:
            inside[self.hooked_nodes] = False
        close = np.flatnonzero(inside)
        if not len(close):
            return 0
        R = np.asarray(st.R).reshape(3, 3)
        return int(np.count_nonzero(near_hull(d[close] @ R, self.sim.plant, CLOTH_MARGIN_M)))

    def log_value(self) -> float:
        """How many cloth nodes the hooks hold now (0: not hooked)."""
        return float(len(self.hooked_nodes)) if self.hooks_held else 0.0

    def contacts(self) -> dict[str, int]:
        return {"the curtain": self.cloth_contacts} if self.cloth_contacts else {}

    def hook_tips(self, sim: Any) -> np.ndarray:
        st = sim.true_state()
        R = np.asarray(st.R).reshape(3, 3)
        return np.asarray(st.position) + np.asarray(self.c.hooks_body_m) @ R.T

    def engage(self, sim: Any) -> int:
        """Hold the nodes near each hook tip to the drone (through the tip's body); returns how many
        were taken."""
        self._finish_step()
        q = sim.true_state().quat_wxyz
        tips = [tuple(t) for t in self.hook_tips(sim).tolist()]
        taken, self.hooks_held = self.cloth.engage(tips, self.c.hooks_body_m, (q[1], q[2], q[3], q[0]),
                                                   self.c.hook_engage_m)
        if taken:
            self.hooked = True
            self.hooked_nodes = np.array(taken, dtype=np.int64)
            self._hook_rest = self.positions[self.hooked_nodes].copy()
        return len(taken)

    def release(self, sim: Any) -> None:
        """Let go: the hooks' tips are no longer held to the drone."""
        self._finish_step()
        self.cloth.release()
        self.hooks_held = 0

    def snapshot(self) -> dict[str, np.ndarray]:
        # the nodes of the last step done: a step in progress is left to finish when the drone needs it
        return {"cloth_vertices": self._positions.copy(), "cloth_faces": self.faces, "cloth_color_rgb": self.color_rgb}

    def reset(self) -> None:
        """A fresh start (a mission leaving its start point, the vehicle's Reset, a fault): the hooks
        let go and, if they ever took the cloth, the cloth is loaded anew, its tips removed with it. A
        cloth world whose process has died (or fails) is started again, at rest."""
        try:
            self._finish_step()
            rest = self.cloth.renew()
        except HostedCallError:
            self._stepping = False
            self.cloth.close()
            self.cloth = self._new_cloth_world()
            rest = self.cloth.positions
        self.hooks_held = 0
        self.hooked, self.pull_m, self.cloth_contacts = False, 0.0, 0
        self.hooked_nodes = np.zeros(0, dtype=np.int64)
        self._hook_rest = np.zeros((0, 3))
        self._positions = self.rest = rest
        self.force_n, self.torque_nm = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)

    def cloth_world_bodies(self) -> int:
        """Bodies in the cloth's world (the cloth, the proxy, the hooks' tips; in the shared world, all
        of the drone's world), once a step in progress is done."""
        self._finish_step()
        return self.cloth.body_count()

    def deflection_m(self) -> float:
        """Largest node displacement along the curtain normal from the rest grid."""
        return float(np.max(np.abs(self.positions[:, 0] - self.rest[:, 0])))


def curtain_metrics(spec: SceneSpec, log: TrackingLog, world: CurtainWorld, plant: AirframeParams,
                    mode: str) -> dict[str, Any]:
    """The curtain mission's figures and its pass / fail from the flight's log and the cloth's world:
    `passed` when the cloth was pulled at least `min_pull_m` out of its plane (mean of the hooked
    nodes) and, if the criteria require it, hooked. `cloth_contacts` counts the hull's touches of the
    cloth (free nodes within its margin, summed over cloth steps), `in_workspace` whether the drone
    stayed in the scene's workspace (2 cm slack). (`mode` does not change the verdict.)"""
    ws_lo, ws_hi = np.asarray(spec.workspace_min_m), np.asarray(spec.workspace_max_m)
    crit = spec.criteria
    out: dict[str, Any] = {
        "hooked": bool(world.hooked), "hooked_nodes": int(len(world.hooked_nodes)), "pull_m": float(world.pull_m),
        "cloth_contacts": int(world.cloth_contacts),
        "in_workspace": bool(np.all((log.p >= ws_lo - 0.02) & (log.p <= ws_hi + 0.02))),
        "max_tilt_deg": float(np.max(log.tilt_deg)),
        **with_power(log, plant).power,
    }
    out["passed"] = bool(out["pull_m"] >= crit.min_pull_m and (out["hooked"] or not crit.require_hooked))
    return out
