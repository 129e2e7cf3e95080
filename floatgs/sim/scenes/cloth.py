"""The curtain's cloth: a PyBullet classic soft body on a regular grid, its hooks, and the wake's drag.

- The cloth is a grid (nodes_y × nodes_z) written to an OBJ and loaded with `loadSoftBody` in the
  classic soft-body world (the default world of a DIRECT client: per-node forces work there, not in
  the deformable world). Its top row is anchored to the world (the rail). The classic world ignores
  the spring parameters of `loadSoftBody` and keeps Bullet's default cloth material (near-inextensible
  links, bending constraints), so none are given.
- Hooks: `engage` puts a hook tip (a body of `HOOK_MASS_KG`, no collision shape) at each hook's
  place, holds it to the drone's body with a fixed constraint, and anchors every node within the
  engagement distance to it with `createSoftBodyAnchor`, the pivot in the tip's frame where the node
  is; `release` removes the fixed constraints. (The classic world cannot remove a soft-body anchor:
  `removeConstraint` drops its id but the node stays held, so anchoring the nodes to the drone itself
  would never let go. Released tips stay in the cloth, 2 g each, until `renew` loads a fresh cloth.)
- Wake: each node gets F_i = ½ρ Cd A_i (u_rel·n_i)|u_rel·n_i| n_i with u_rel = u_wake − v_node, n_i
  the local cloth normal and A_i the node's share of the cloth area. Forces below 10 µN (a 600th of a
  node's weight: under 0.1 mm/s in a cloth step) are not sent to PyBullet, whose call costs 1–2 µs a
  node: in the curtain's mission a median of 41 nodes a step get one instead of 177, and the pull
  moves by 0.04 mm.

A `Cloth` lives either in the drone's own world (the body its hooks hold to is the drone) or in a
world of its own with a proxy of the drone (`Cloth.own_world`, stepped by `step`), which
`ClothProcess` keeps in a process of its own (same calls, same numbers).
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from itertools import chain
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.params import AirframeParams
from floatgs.airframe.wake import Jet, jet_velocity, normal_drag
from floatgs.constants import GRAVITY_M_S2
from floatgs.sim.drone_body import create_drone_body
from floatgs.sim.process_host import ProcessHosted

Vec3 = tuple[float, float, float]

MIN_FORCE_N = 1e-5
CLOTH_MARGIN_M = 0.01  # the cloth's collision margin; a node this close to the hull touches it
HOOK_MASS_KG = 0.002  # a hook's tip, left in the cloth when released
CLOTH_SOLVER_ITERATIONS = 10  # rigid-body solver iterations in the cloth's world (the cloth has its own)
# A `ClothProcess` polls this long for its next step before it blocks: steps come every 4 ms while the
# drone flies, and a core idling between them is the host's to steal (`floatgs.sim.process_host`).
CLOTH_SPIN_S = 0.02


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


@dataclass(frozen=True)
class DroneMotion:
    """The drone's state a cloth step is coupled to: position, velocity, orientation (xyzw, and the
    rotation matrix row-major), angular velocity in the world."""

    position_m: Vec3
    velocity_m_s: Vec3
    quat_xyzw: tuple[float, float, float, float]
    R: tuple[float, ...]
    omega_world_rad_s: Vec3


@dataclass(frozen=True)
class ClothStep:
    """One step of the cloth's own world: the nodes after it, and the cloth's force (world) and
    torque (body) on the drone until the next step."""

    positions: np.ndarray
    force_n: Vec3
    torque_nm: Vec3


MOTION_FLOATS = 22  # DroneMotion: position 3, velocity 3, quaternion 4, R 9, angular velocity 3
JET_FLOATS = 8  # Jet: origin 3, axis 3, thrust, radius


def pack_step_request(drone: DroneMotion, jets: Sequence[Jet], dt: float) -> np.ndarray:
    """A cloth step's inputs as one float64 array (one buffer to pickle, not dataclasses of numpy
    scalars: ≈ 10 µs instead of ≈ 100 µs each way): dt, the motion, then the jets."""
    out = np.empty(1 + MOTION_FLOATS + JET_FLOATS * len(jets))
    out[0] = dt
    out[1:1 + MOTION_FLOATS] = (*drone.position_m, *drone.velocity_m_s, *drone.quat_xyzw, *drone.R,
                                *drone.omega_world_rad_s)
    for k, j in enumerate(jets):
        at = 1 + MOTION_FLOATS + JET_FLOATS * k
        out[at:at + JET_FLOATS] = (*j.origin_m, *j.axis, j.thrust_n, j.radius_m)
    return out


def unpack_step_request(a: np.ndarray) -> tuple[DroneMotion, list[Jet], float]:
    v = a.tolist()
    m = v[1:1 + MOTION_FLOATS]
    drone = DroneMotion(tuple(m[0:3]), tuple(m[3:6]), tuple(m[6:10]), tuple(m[10:19]), tuple(m[19:22]))
    jets = [Jet(tuple(j[0:3]), tuple(j[3:6]), j[6], j[7])
            for j in (v[k:k + JET_FLOATS] for k in range(1 + MOTION_FLOATS, len(v), JET_FLOATS))]
    return drone, jets, v[0]


def pack_step(out: ClothStep) -> np.ndarray:
    """A cloth step's result as one float64 array: force, torque, then the nodes."""
    return np.concatenate((out.force_n, out.torque_nm, out.positions.ravel()))


def unpack_step(a: np.ndarray) -> ClothStep:
    f, t = a[:6].tolist(), a[6:].reshape(-1, 3)
    return ClothStep(t, (f[0], f[1], f[2]), (f[3], f[4], f[5]))


class Cloth:
    """The cloth in PyBullet world `client`, its hooks held to body `holder` (the drone, or its proxy
    in the cloth's own world). `positions` are the nodes as last read, world metres."""

    def __init__(self, c: Any, client: int, holder: int, air_density_kg_m3: float,
                 ground_body: int | None = None, owns_client: bool = False) -> None:
        self.c, self.client, self.holder = c, client, holder
        self.rho = air_density_kg_m3
        self.ground_body = ground_body
        self.owns_client = owns_client
        self.mass_kg = 0.0  # the proxy's, in a world of its own (`own_world`)
        self.inertia_kg_m2: Vec3 = (0.0, 0.0, 0.0)
        self._rest_grid, self.faces = cloth_grid(c)
        self._neighbours = grid_neighbours(c.nodes_y, c.nodes_z)
        self.areas = node_areas(c)
        self.tips: list[int] = []  # the hook tips' bodies in the cloth (engaged or released)
        self.anchors: list[int] = []  # the tips' fixed constraints to the holder, while engaged
        self._load()

    @classmethod
    def own_world(cls, c: Any, plant: AirframeParams, drone: DroneMotion, dt: float) -> Cloth:
        """The cloth in a DIRECT world of its own stepping every `dt`, with a proxy of the drone (same
        hull, mass and inertia, maximal coordinates: the hooks' anchors act on it) at `drone`'s pose.
        No floor: the hem hangs above it, and Bullet's soft-rigid margin against a plane 10 cm away
        already crumples the hem's corners."""
        cc = p.connect(p.DIRECT)
        p.setGravity(0.0, 0.0, -GRAVITY_M_S2, physicsClientId=cc)
        p.setTimeStep(dt, physicsClientId=cc)
        p.setPhysicsEngineParameter(numSolverIterations=CLOTH_SOLVER_ITERATIONS, physicsClientId=cc)
        proxy = create_drone_body(cc, plant, drone.position_m, drone.quat_xyzw)
        cloth = cls(c, cc, proxy, plant.rotors.air_density_kg_m3, owns_client=True)
        cloth.mass_kg, cloth.inertia_kg_m2 = plant.body.mass_kg, plant.body.inertia_kg_m2
        return cloth

    def _load(self) -> None:
        """A fresh cloth at rest, its top row anchored to the rail."""
        c, cc = self.c, self.client
        rest = self._rest_grid
        fd, path = tempfile.mkstemp(suffix=".obj", prefix="floatgs_cloth_")
        with os.fdopen(fd, "w") as fh:  # vertices relative to the top-left node (the base position)
            for v in rest - rest[0]:
                fh.write(f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}\n")
            for f in self.faces + 1:
                fh.write(f"f {f[0]} {f[1]} {f[2]}\n")
        try:
            self.body = p.loadSoftBody(
                path, basePosition=tuple(rest[0]), mass=c.mass_kg, useNeoHookean=0, useBendingSprings=1,
                useMassSpring=1, useSelfCollision=0, frictionCoeff=0.5, useFaceContact=0,
                collisionMargin=CLOTH_MARGIN_M, physicsClientId=cc)
        finally:
            os.unlink(path)
        self.positions = self._mesh()
        if len(self.positions) != c.nodes_y * c.nodes_z:
            raise RuntimeError(f"cloth: PyBullet made {len(self.positions)} nodes, expected {c.nodes_y * c.nodes_z}")
        if self.ground_body is not None:
            # Bullet's soft-rigid margin against the floor 10 cm below the hem crumples its corners
            p.setCollisionFilterPair(self.body, self.ground_body, -1, -1, 0, physicsClientId=cc)
        for k in range(c.nodes_y):  # the top row hangs on the rail
            p.createSoftBodyAnchor(self.body, k, -1, -1, physicsClientId=cc)
        self._prev = self.positions

    def _mesh(self) -> np.ndarray:
        n, verts = p.getMeshData(self.body, -1, flags=p.MESH_DATA_SIMULATION_MESH, physicsClientId=self.client)
        # a flat iterator: half the cost of np.asarray on PyBullet's tuple of 3-tuples
        return np.fromiter(chain.from_iterable(verts), dtype=float, count=3 * n).reshape(n, 3)

    def node_positions(self) -> np.ndarray:
        return self.positions

    def apply_drag(self, jets: Sequence[Jet], dt: float) -> None:
        """Wake drag on every node from its relative velocity to the wake, the velocity from the last
        two reads `dt` apart (forces below `MIN_FORCE_N` skipped)."""
        if not jets:
            return
        P = self.positions
        u = jet_velocity(P, list(jets), self.rho) - (P - self._prev) / dt
        n = grid_normals(P, self._neighbours)
        F = normal_drag(u, n, self.areas, self.rho, self.c.drag_cd)
        big = np.flatnonzero(np.abs(F).max(axis=1) > MIN_FORCE_N)
        apply, body, frame, cc = p.applyExternalForce, self.body, p.WORLD_FRAME, self.client
        zero = (0.0, 0.0, 0.0)
        for k, f in zip(big.tolist(), F[big].tolist(), strict=True):
            apply(body, k, f, zero, frame, cc)  # the client positionally: a keyword costs 0.5 µs a call

    def read(self) -> None:
        """The nodes after a step of the world (the last read kept for the nodes' velocity)."""
        self._prev, self.positions = self.positions, self._mesh()

    def step(self, drone: DroneMotion, jets: Sequence[Jet], dt: float) -> ClothStep:
        """One step of the cloth's own world: the proxy put at the drone's pose and velocity with its
        weight cancelled, the drag applied, the world stepped. The proxy's change of momentum in the
        step is the cloth's pull (anchors) and push (contacts) on the drone: F = m Δv / dt,
        τ_B = J Rᵀ Δω / dt."""
        cc, proxy = self.client, self.holder
        v, w = drone.velocity_m_s, drone.omega_world_rad_s
        p.resetBasePositionAndOrientation(proxy, drone.position_m, drone.quat_xyzw, physicsClientId=cc)
        p.resetBaseVelocity(proxy, v, w, physicsClientId=cc)
        p.applyExternalForce(proxy, -1, (0.0, 0.0, self.mass_kg * GRAVITY_M_S2), drone.position_m, p.WORLD_FRAME,
                             physicsClientId=cc)
        self.apply_drag(jets, dt)
        p.stepSimulation(physicsClientId=cc)
        lin2, ang2 = p.getBaseVelocity(proxy, physicsClientId=cc)
        m = self.mass_kg
        force = (m * (lin2[0] - v[0]) / dt, m * (lin2[1] - v[1]) / dt, m * (lin2[2] - v[2]) / dt)
        R = drone.R
        dw = (ang2[0] - w[0], ang2[1] - w[1], ang2[2] - w[2])
        dwb = (R[0] * dw[0] + R[3] * dw[1] + R[6] * dw[2], R[1] * dw[0] + R[4] * dw[1] + R[7] * dw[2],
               R[2] * dw[0] + R[5] * dw[1] + R[8] * dw[2])
        J = self.inertia_kg_m2
        torque = (J[0] * dwb[0] / dt, J[1] * dwb[1] / dt, J[2] * dwb[2] / dt)
        self.read()
        return ClothStep(self.positions, force, torque)

    def start_step(self, drone: DroneMotion, jets: Sequence[Jet], dt: float) -> None:
        """`step`, its result kept for `finish_step` (the same calls as a `ClothProcess`)."""
        self._stepped = self.step(drone, jets, dt)

    def finish_step(self) -> ClothStep:
        return self._stepped

    def step_packed(self, request: np.ndarray) -> np.ndarray:
        """`step` from and to the packed arrays a `ClothProcess` sends and receives."""
        return pack_step(self.step(*unpack_step_request(request)))

    def engage(self, tips_m: Sequence[Vec3], hooks_body_m: Sequence[Vec3], quat_xyzw: tuple[float, ...],
               engage_m: float) -> tuple[list[int], int]:
        """Anchor the nodes within `engage_m` of each hook tip (world `tips_m`, body `hooks_body_m`, the
        holder's orientation `quat_xyzw`), the rail's row aside, to a tip body held to the holder;
        returns the nodes taken, sorted, and how many hooks hold the cloth now."""
        cid, ny = self.client, self.c.nodes_y
        taken: list[int] = []
        for tip_body_m, tip in zip(hooks_body_m, tips_m, strict=True):
            near = np.flatnonzero(np.linalg.norm(self.positions - np.asarray(tip), axis=1) < engage_m)
            nodes = [k for k in near.tolist() if k >= ny and k not in taken]
            if not nodes:
                continue
            hook = p.createMultiBody(HOOK_MASS_KG, -1, basePosition=list(tip), baseOrientation=quat_xyzw,
                                     useMaximalCoordinates=True, physicsClientId=cid)
            self.tips.append(hook)
            self.anchors.append(p.createConstraint(self.holder, -1, hook, -1, p.JOINT_FIXED, (0.0, 0.0, 0.0),
                                                   parentFramePosition=tip_body_m,
                                                   childFramePosition=(0.0, 0.0, 0.0), physicsClientId=cid))
            inv_p, inv_o = p.invertTransform(list(tip), quat_xyzw)
            for k in nodes:
                # the pivot in the tip's frame (PyBullet's default (0,0,0) would pull the node onto the tip)
                local, _ = p.multiplyTransforms(inv_p, inv_o, self.positions[k].tolist(), (0.0, 0.0, 0.0, 1.0))
                p.createSoftBodyAnchor(self.body, k, hook, -1, local, physicsClientId=cid)
            taken.extend(nodes)
        return sorted(taken), len(self.anchors)

    def release(self) -> None:
        """Let go: the hooks' tips are no longer held to the holder."""
        for a in self.anchors:
            p.removeConstraint(a, physicsClientId=self.client)
        self.anchors = []

    def renew(self) -> np.ndarray:
        """If the hooks ever took the cloth: remove it, then the tips anchored in it (in this order: a
        soft-body anchor cannot be removed, and a tip removed first would leave its nodes anchored to a
        deleted body), and load a fresh one (PyBullet cannot reset a soft body's nodes in place).
        Returns the nodes at rest."""
        self.release()
        if self.tips:
            p.removeBody(self.body, physicsClientId=self.client)
            for tip in self.tips:
                p.removeBody(tip, physicsClientId=self.client)
            self.tips = []
            self._load()
        return self.positions

    def body_count(self) -> int:
        """Bodies in the cloth's world (the cloth, the tips, the holder and what else the world has)."""
        return p.getNumBodies(physicsClientId=self.client)

    def close(self) -> None:
        if self.owns_client:
            try:
                p.disconnect(physicsClientId=self.client)
            except p.error:
                pass
            self.owns_client = False


class ClothProcess:
    """`Cloth.own_world` in a process of its own (`floatgs.sim.process_host`), so the cloth's world
    steps on another core than the simulation's thread.

    A step is split in two: `start_step` sends the drone's motion and returns at once, `finish_step`
    waits for the step's result. The caller starts the step when the drone's state is known (after
    its physics) and finishes it only when the drone's next physics step needs the cloth's force, so
    the cloth steps while the caller senses, controls, draws and sleeps; the coupling is the same as
    stepping both in turn, and so are the numbers. (A thread waiting on a socket gives the GIL to the
    UI's threads and has to wait its turn to get it back: waiting at every step, as a plain call
    would, costs more than the cloth itself on a busy machine.) The other calls are plain round
    trips, made with no step started and not finished.
    """

    def __init__(self, c: Any, plant: AirframeParams, drone: DroneMotion, dt: float) -> None:
        self._host = ProcessHosted("cloth world", Cloth.own_world, c, plant, drone, dt, spin_s=CLOTH_SPIN_S)
        self.positions: np.ndarray = self._host.call("node_positions")

    def start_step(self, drone: DroneMotion, jets: Sequence[Jet], dt: float) -> None:
        self._host.submit("step_packed", pack_step_request(drone, jets, dt))

    def finish_step(self) -> ClothStep:
        out = unpack_step(self._host.result())
        self.positions = out.positions
        return out

    def engage(self, tips_m: Sequence[Vec3], hooks_body_m: Sequence[Vec3], quat_xyzw: tuple[float, ...],
               engage_m: float) -> tuple[list[int], int]:
        return self._host.call("engage", [tuple(t) for t in tips_m], list(hooks_body_m), quat_xyzw, engage_m)

    def release(self) -> None:
        self._host.call("release")

    def renew(self) -> np.ndarray:
        self.positions = self._host.call("renew")
        return self.positions

    def body_count(self) -> int:
        return self._host.call("body_count")

    @property
    def alive(self) -> bool:
        return self._host.alive

    @property
    def pid(self) -> int:
        return self._host.pid

    def close(self) -> None:
        self._host.close()
