"""The curtain: a cloth (PyBullet classic soft body) hanging from a rail, the drone's hooks, and the
rotor wake as drag on every cloth node.

- The cloth is a regular grid (nodes_y × nodes_z) written to an OBJ and loaded with `loadSoftBody` in
  the classic soft-body world (the default world of a DIRECT client: per-node forces work there, not
  in the deformable world), in a world of its own coupled to the drone (see `CurtainWorld`). Its top
  row is anchored to the world (the rail). The classic world ignores the spring parameters of
  `loadSoftBody` and keeps Bullet's default cloth material (near-inextensible links, bending
  constraints), so none are given.
- Hooks: when the mission asks for them ("engage"), a hook tip (a body of `HOOK_MASS_KG`, no
  collision shape) is put at each hook's place and held to the drone's maximal-coordinates proxy by
  a fixed constraint, and every node within `hook_engage_m` of it is anchored to it with
  `createSoftBodyAnchor`, the pivot given in the tip's frame where the node is; "release" removes the
  fixed constraints. (The classic world cannot remove a soft-body anchor: `removeConstraint` drops
  its id but the node stays held, so anchoring the nodes to the proxy itself would never let go. The
  released tips stay in the cloth, 2 g each, until the world is reset: a reset (every scene mission
  starts with one, as a headless run starts from a fresh world) removes the cloth and its tips and
  loads a fresh cloth, so missions flown again do not pile tips up.) Engagement is by distance on `getMeshData` (soft
  bodies report no contact points).
- Contact: soft bodies report no contact points either, so a touch of the cloth by the hull is
  found by distance too: `CONTACT_CHECK_HZ` times a second, right after a cloth step, the nodes (not
  hooked: the hooks' grasp is meant) within `CLOTH_MARGIN_M` (the cloth's collision margin) of the
  hull (`near_hull`) are counted (at every cloth step the check would cost ≈ 7 % of the curtain's
  simulation time; a touch lasts longer than 20 ms).
- Wake: before every cloth step (in the shared world, every control tick) the jets are computed from
  the drone (FLOAT's deflected jet, or a replacement `jets_override`: the tilted quadrotor / hexarotor
  of the comparison), and each node gets F_i = ½ρ Cd A_i (u_rel·n_i)|u_rel·n_i| n_i with u_rel = u_wake − v_node, n_i
  the local cloth normal and A_i the node's share of the cloth area. Forces below 1 µN (a 5000th of
  a node's weight) are not sent to PyBullet; each call costs ≈ 0.8 µs.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from itertools import chain
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.geometry import near_hull
from floatgs.airframe.params import AirframeParams
from floatgs.airframe.wake import Jet, jet_velocity, normal_drag
from floatgs.constants import GRAVITY_M_S2
from floatgs.control.waypoints import WaypointPath
from floatgs.scene import SceneSpec
from floatgs.sim.drone_body import create_drone_body
from floatgs.sim.flight_log import TrackingLog, with_power
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry, float_jets

MIN_FORCE_N = 1e-6
CLOTH_MARGIN_M = 0.01  # the cloth's collision margin; a node this close to the hull touches it
HOOK_MASS_KG = 0.002  # a hook's tip, left in the cloth when released
CONTACT_CHECK_HZ = 50.0  # the hull's touches of the cloth are counted this often (right after a cloth step)
CLOTH_SOLVER_ITERATIONS = 10  # rigid-body solver iterations in this world (the cloth has its own)


def cloth_grid(c: Any) -> tuple[np.ndarray, np.ndarray]:
    """Rest vertices (ny·nz, 3), row-major from the top row (z = rail) down, and triangles (M, 3)."""
    ny, nz = c.nodes_y, c.nodes_z
    ys = c.center_y_m + np.linspace(-0.5 * c.width_m, 0.5 * c.width_m, ny)
    zs = c.rail_z_m - np.linspace(0.0, c.height_m, nz)
    Y, Z = np.meshgrid(ys, zs)  # (nz, ny)
    verts = np.column_stack([np.full(Y.size, c.plane_x_m), Y.ravel(), Z.ravel()])
    faces = []
    for j in range(nz - 1):
        for i in range(ny - 1):
            a = j * ny + i
            faces.append((a, a + ny, a + 1))
            faces.append((a + 1, a + ny, a + ny + 1))
    return verts, np.array(faces, dtype=np.int64)


def node_areas(c: Any) -> np.ndarray:
    """Each node's share of the cloth area (halves on the edges, quarters at the corners)."""
    dy, dz = c.width_m / (c.nodes_y - 1), c.height_m / (c.nodes_z - 1)
    wy = np.full(c.nodes_y, dy)
    wy[[0, -1]] *= 0.5
    wz = np.full(c.nodes_z, dz)
    wz[[0, -1]] *= 0.5
    return np.outer(wz, wy).ravel()


def grid_neighbours(ny: int, nz: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Flat indices of each node's neighbours along the row (+y: right, left) and down the column
    (down, up), the node itself standing in for a missing one at an edge."""
    idx = np.arange(ny * nz).reshape(nz, ny)
    cols, rows = np.arange(ny), np.arange(nz)
    right, left = idx[:, np.minimum(cols + 1, ny - 1)], idx[:, np.maximum(cols - 1, 0)]
    down, up = idx[np.minimum(rows + 1, nz - 1), :], idx[np.maximum(rows - 1, 0), :]
    return right.ravel(), left.ravel(), down.ravel(), up.ravel()


def grid_normals(P: np.ndarray, neighbours: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """Unit normals of the deformed grid, n ∝ t_z × t_y with t_y = P_right − P_left and t_z = P_down − P_up
    (central differences, one-sided at the edges: the ½ of a central difference only scales a node's
    normal, which is normalised). Worked on components (3, N): numpy's per-call cost, not the arithmetic,
    is what 400 nodes pay, 250 times a second."""
    right, left, down, up = neighbours
    ty, tz = (P[right] - P[left]).T, (P[down] - P[up]).T
    n = np.array((tz[1] * ty[2] - tz[2] * ty[1], tz[2] * ty[0] - tz[0] * ty[2], tz[0] * ty[1] - tz[1] * ty[0]))
    n /= np.maximum(np.sqrt((n * n).sum(axis=0)), 1e-12)
    return n.T  # +x for the rest grid (rows go down, columns +y)


class CurtainWorld(SceneWorld):
    """The cloth in its own PyBullet world, stepped once per control tick and coupled to the drone.

    The cloth world holds the cloth and a proxy of the drone (same hull, mass and inertia, maximal
    coordinates: the hooks' anchors act on it). At `cloth_rate_hz` the proxy is put at the drone's
    true pose and velocity with its weight cancelled, the wake drag is applied to every node and the
    cloth world steps once. The proxy's change of momentum in that step is
    the cloth's pull (anchors) and push (contacts) on the drone: F = m Δv / dt, τ_B = J Δω_B / dt,
    applied to the real drone until the next cloth step through `sim.physics_hooks`.
    With `shared_world` (scene file or argument) the cloth lives in the drone's own world instead:
    stepped with every physics step, hooks anchored on the drone body itself, drag applied through
    `sim.physics_hooks` after every step. That is the plainer model, but the classic soft-body solver
    (20 iterations, not settable from Python) then costs ≈ 0.45 ms per 1 ms physics step and the
    curtain runs at ≈ 1× real time on this machine, below the 1.5× the UI needs.
    """

    def __init__(self, sim: Any, spec: SceneSpec, wake: bool = True, shared_world: bool | None = None) -> None:
        super().__init__(sim, spec)
        c = self.c = spec.params
        self.shared = c.shared_world if shared_world is None else shared_world
        self.bodies = add_static_geometry(sim.client, [g for g in spec.geometry if g.name != "rail"])
        self._tick = 0
        if self.shared:  # the cloth in the drone's world: stepped with it, hooks on the drone itself
            cc = self.cc = sim.client
            self.every, self.dt = 1, sim.physics_dt
            self.proxy = sim.body
        else:
            cc = self.cc = p.connect(p.DIRECT)
            self.every = max(1, int(round(1.0 / (c.cloth_rate_hz * sim.control_dt))))
            self.dt = self.every * sim.control_dt
            p.setGravity(0.0, 0.0, -GRAVITY_M_S2, physicsClientId=cc)
            p.setTimeStep(self.dt, physicsClientId=cc)
            # no floor in the cloth's world: the hem hangs above it, and Bullet's soft-rigid margin
            # against a plane 10 cm away already crumples the hem's corners
            st = sim.true_state()
            q = st.quat_wxyz
            self.proxy = create_drone_body(cc, sim.plant, st.position, (q[1], q[2], q[3], q[0]))
        p.setPhysicsEngineParameter(numSolverIterations=CLOTH_SOLVER_ITERATIONS, physicsClientId=cc)
        self.mass = sim.plant.body.mass_kg
        self.inertia = sim.plant.body.inertia_kg_m2
        self._rest_grid, self.faces = cloth_grid(c)
        self._neighbours = grid_neighbours(c.nodes_y, c.nodes_z)
        self.tips: list[int] = []  # the hook tips' bodies in the cloth (engaged or released)
        self._load_cloth()
        self.areas = node_areas(c)
        self.color_rgb = np.asarray(c.cloth_color_rgb, dtype=float)
        self.rho = sim.plant.rotors.air_density_kg_m3
        self.wake_on = wake
        self.jets: list[Jet] = []
        self.jets_override: Callable[[Any], list[Jet]] | None = None
        self.anchors: list[int] = []  # the hooks' fixed constraints to the drone, while engaged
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
        sim.physics_hooks.append(self._shared_step if self.shared else self._apply_coupling)

    def _load_cloth(self) -> None:
        """A fresh cloth at rest, its top row anchored to the rail."""
        c, cc = self.c, self.cc
        rest = self._rest_grid
        fd, path = tempfile.mkstemp(suffix=".obj", prefix="floatgs_cloth_")
        with os.fdopen(fd, "w") as fh:  # vertices relative to the top-left node (the base position)
            for v in rest - rest[0]:
                fh.write(f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}\n")
            for f in self.faces + 1:
                fh.write(f"f {f[0]} {f[1]} {f[2]}\n")
        try:
            self.cloth = p.loadSoftBody(
                path, basePosition=tuple(rest[0]), mass=c.mass_kg, useNeoHookean=0, useBendingSprings=1,
                useMassSpring=1, useSelfCollision=0, frictionCoeff=0.5, useFaceContact=0,
                collisionMargin=CLOTH_MARGIN_M, physicsClientId=cc)
        finally:
            os.unlink(path)
        self.rest = self._mesh()
        self.n_nodes = len(self.rest)
        if self.n_nodes != c.nodes_y * c.nodes_z:
            raise RuntimeError(f"cloth: PyBullet made {self.n_nodes} nodes, expected {c.nodes_y * c.nodes_z}")
        if self.shared and getattr(self.sim, "ground_body", None) is not None:
            # Bullet's soft-rigid margin against the floor 10 cm below the hem crumples its corners
            p.setCollisionFilterPair(self.cloth, self.sim.ground_body, -1, -1, 0, physicsClientId=cc)
        for k in range(c.nodes_y):  # the top row hangs on the rail
            p.createSoftBodyAnchor(self.cloth, k, -1, -1, physicsClientId=cc)
        self.positions = self.rest.copy()
        self._prev = self.rest.copy()

    def close(self) -> None:
        if self.cc is not None and not self.shared:
            try:
                p.disconnect(physicsClientId=self.cc)
            except p.error:
                pass
            self.cc = None

    def _mesh(self) -> np.ndarray:
        n, verts = p.getMeshData(self.cloth, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=self.cc)
        # a flat iterator: half the cost of np.asarray on PyBullet's tuple of 3-tuples
        return np.fromiter(chain.from_iterable(verts), dtype=float, count=3 * n).reshape(n, 3)

    def _apply_coupling(self, sim: Any) -> None:
        """After each physics step of the drone's world: the cloth's force and torque for the next one."""
        if self.force_n[0] or self.force_n[1] or self.force_n[2]:
            pos = sim.last_state.position if sim.last_state is not None else (0.0, 0.0, 0.0)
            p.applyExternalForce(sim.body, -1, self.force_n, pos, p.WORLD_FRAME, physicsClientId=sim.client)
            p.applyExternalTorque(sim.body, -1, self.torque_nm, p.LINK_FRAME, physicsClientId=sim.client)

    def _apply_drag(self, P: np.ndarray, dt: float) -> None:
        """Wake drag on every node from its relative velocity to the wake (forces below 1 µN skipped)."""
        if not (self.wake_on and self.jets):
            return
        u = jet_velocity(P, self.jets, self.rho) - (P - self._prev) / dt
        n = grid_normals(P, self._neighbours)
        F = normal_drag(u, n, self.areas, self.rho, self.c.drag_cd)
        big = np.flatnonzero(np.abs(F).max(axis=1) > MIN_FORCE_N)
        apply, cloth, frame, cc = p.applyExternalForce, self.cloth, p.WORLD_FRAME, self.cc
        zero = (0.0, 0.0, 0.0)
        for k, f in zip(big.tolist(), F[big].tolist(), strict=True):
            apply(cloth, k, f, zero, frame, cc)  # the client positionally: a keyword costs 0.5 µs a call

    def _shared_step(self, sim: Any) -> None:
        """Shared world, after every physics step: read the cloth, drag for the next step."""
        self._prev, self.positions = self.positions, self._mesh()
        self._apply_drag(self.positions, self.dt)

    def _step_cloth(self, sim: Any) -> None:
        cc, proxy, dt = self.cc, self.proxy, self.dt
        st = sim.true_state()
        q = st.quat_wxyz
        ang = p.getBaseVelocity(sim.body, physicsClientId=sim.client)[1]
        p.resetBasePositionAndOrientation(proxy, st.position, (q[1], q[2], q[3], q[0]), physicsClientId=cc)
        p.resetBaseVelocity(proxy, st.velocity, ang, physicsClientId=cc)
        p.applyExternalForce(proxy, -1, (0.0, 0.0, self.mass * GRAVITY_M_S2), st.position, p.WORLD_FRAME,
                             physicsClientId=cc)
        P = self.positions
        self._apply_drag(P, dt)
        p.stepSimulation(physicsClientId=cc)
        lin2, ang2 = p.getBaseVelocity(proxy, physicsClientId=cc)
        m = self.mass
        self.force_n = (m * (lin2[0] - st.velocity[0]) / dt, m * (lin2[1] - st.velocity[1]) / dt,
                        m * (lin2[2] - st.velocity[2]) / dt)
        R = st.R
        dw = (ang2[0] - ang[0], ang2[1] - ang[1], ang2[2] - ang[2])
        dwb = (R[0] * dw[0] + R[3] * dw[1] + R[6] * dw[2], R[1] * dw[0] + R[4] * dw[1] + R[7] * dw[2],
               R[2] * dw[0] + R[5] * dw[1] + R[8] * dw[2])
        J = self.inertia
        self.torque_nm = (J[0] * dwb[0] / dt, J[1] * dwb[1] / dt, J[2] * dwb[2] / dt)
        self._prev = P
        self.positions = self._mesh()

    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        """Once per control tick: mission hooks, then, when the cloth steps, the wake's jets and the step."""
        if isinstance(mission, WaypointPath) and t_mission is not None:  # a scene mission: its hook events
            want = mission.active(t_mission, "engage", "release")
            if want and not self.anchors:
                self.engage(sim)
            elif not want and self.anchors:
                self.release(sim)
        self._tick += 1
        step_cloth = not self.shared and self._tick % self.every == 0
        if self.wake_on and (self.shared or step_cloth):  # the jets are read by the drag only
            self.jets = self.jets_override(sim) if self.jets_override is not None else (
                float_jets(sim) if sim.armed else [])
        if step_cloth:
            self._step_cloth(sim)
        if self._tick % self.contact_every == 0:
            self.cloth_contacts += self.hull_touches(sim)
        if self.anchors:
            d = self._hook_rest[:, 0] - self.positions[self.hooked_nodes, 0]  # away from the plane (−x)
            self.pull_m = max(self.pull_m, float(np.mean(d)))

    def hull_touches(self, sim: Any) -> int:
        """How many cloth nodes, the hooked ones aside, are within `CLOTH_MARGIN_M` of the hull now: those
        inside the hull's circumscribed sphere (grown by the margin) first, then in the body frame,
        q = Rᵀ(p − c), tested by `near_hull`."""
        st = sim.last_state or sim.true_state()
        d = self.positions - np.asarray(st.position)
        inside = np.einsum("ij,ij->i", d, d) < self._reach2_m2  # within the hull's sphere first
        if self.anchors:
            inside[self.hooked_nodes] = False
        close = np.flatnonzero(inside)
        if not len(close):
            return 0
        R = np.asarray(st.R).reshape(3, 3)
        return int(np.count_nonzero(near_hull(d[close] @ R, sim.plant, CLOTH_MARGIN_M)))

    def log_value(self) -> float:
        """How many cloth nodes the hooks hold now (0: not hooked)."""
        return float(len(self.hooked_nodes)) if self.anchors else 0.0

    def contacts(self) -> dict[str, int]:
        return {"the curtain": self.cloth_contacts} if self.cloth_contacts else {}

    def hook_tips(self, sim: Any) -> np.ndarray:
        st = sim.true_state()
        R = np.asarray(st.R).reshape(3, 3)
        return np.asarray(st.position) + np.asarray(self.c.hooks_body_m) @ R.T

    def engage(self, sim: Any) -> int:
        """Hold the nodes near each hook tip to the drone (through the tip's body); returns how many
        were taken."""
        cid = self.cc
        st = sim.true_state()
        orn = (st.quat_wxyz[1], st.quat_wxyz[2], st.quat_wxyz[3], st.quat_wxyz[0])
        taken: list[int] = []
        for tip_body_m, tip in zip(self.c.hooks_body_m, self.hook_tips(sim), strict=True):
            near = np.flatnonzero(np.linalg.norm(self.positions - tip, axis=1) < self.c.hook_engage_m)
            nodes = [k for k in near.tolist() if k >= self.c.nodes_y and k not in taken]  # not the rail row
            if not nodes:
                continue
            hook = p.createMultiBody(HOOK_MASS_KG, -1, basePosition=tip.tolist(), baseOrientation=orn,
                                     useMaximalCoordinates=True, physicsClientId=cid)
            self.tips.append(hook)
            self.anchors.append(p.createConstraint(self.proxy, -1, hook, -1, p.JOINT_FIXED, (0.0, 0.0, 0.0),
                                                   parentFramePosition=tip_body_m,
                                                   childFramePosition=(0.0, 0.0, 0.0), physicsClientId=cid))
            inv_p, inv_o = p.invertTransform(tip.tolist(), orn)
            for k in nodes:
                # the pivot in the tip's frame (PyBullet's default (0,0,0) would pull the node onto the tip)
                local, _ = p.multiplyTransforms(inv_p, inv_o, self.positions[k].tolist(), (0.0, 0.0, 0.0, 1.0))
                p.createSoftBodyAnchor(self.cloth, k, hook, -1, local, physicsClientId=cid)
            taken.extend(nodes)
        if taken:
            self.hooked = True
            self.hooked_nodes = np.array(sorted(taken), dtype=np.int64)
            self._hook_rest = self.positions[self.hooked_nodes].copy()
        return len(taken)

    def release(self, sim: Any) -> None:
        """Let go: the hooks' tips are no longer held to the drone."""
        for a in self.anchors:
            p.removeConstraint(a, physicsClientId=self.cc)
        self.anchors = []

    def snapshot(self) -> dict[str, np.ndarray]:
        return {"cloth_vertices": self.positions.copy(), "cloth_faces": self.faces, "cloth_color_rgb": self.color_rgb}

    def reset(self) -> None:
        """A fresh start (a mission leaving its start point, the vehicle's Reset): the hooks let go
        and, if they ever took the cloth, the cloth is loaded anew, its tips removed with it."""
        self.release(self.sim)
        self.hooked, self.pull_m, self.cloth_contacts = False, 0.0, 0
        self.hooked_nodes = np.zeros(0, dtype=np.int64)
        self._hook_rest = np.zeros((0, 3))
        if self.tips:
            self._renew_cloth()

    def _renew_cloth(self) -> None:
        """Remove the cloth, then the hook tips anchored in it (in this order: a soft-body anchor cannot
        be removed, and a tip removed first would leave its nodes anchored to a deleted body), and load
        a fresh cloth. (PyBullet cannot reset a soft body's nodes in place.)"""
        p.removeBody(self.cloth, physicsClientId=self.cc)
        for tip in self.tips:
            p.removeBody(tip, physicsClientId=self.cc)
        self.tips = []
        self._load_cloth()
        self.force_n, self.torque_nm = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)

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
