"""The curtain: a mass-spring cloth (PyBullet classic soft body) hanging from a rail, the drone's hooks,
and the rotor wake as drag on every cloth node.

- The cloth is a regular grid (nodes_y × nodes_z) written to an OBJ and loaded with `loadSoftBody` in
  the classic soft-body world (the default world of a DIRECT client: per-node forces work there, not in
  the deformable world). Its top row is anchored to the world (the rail).
- Hooks: when the mission asks for them ("engage"), every node within `hook_engage_m` of a hook tip
  is anchored to the drone (a maximal-coordinates body) with `createSoftBodyAnchor`; "release"
  removes those anchors. Engagement is by distance on `getMeshData` (soft bodies report no contacts).
- Wake: once per control tick the jets are computed from the drone (FLOAT's deflected jet, or a
  replacement `jets_override` — the tilted quadrotor / hexarotor of the comparison); after every
  physics step each node gets F_i = ½ρ Cd A_i (u_rel·n_i)|u_rel·n_i| n_i with u_rel = u_wake − v_node,
  n_i the local cloth normal and A_i the node's share of the cloth area. Forces below 1 µN (a
  3000th of a node's weight) are not sent to PyBullet; each call costs ≈ 1 µs.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Callable
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.wake import Jet, jet_velocity, normal_drag
from floatgs.scene import SceneSpec
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry, float_jets

MIN_FORCE_N = 1e-6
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


def grid_normals(P: np.ndarray, ny: int, nz: int) -> np.ndarray:
    """Unit normals of the deformed grid: ∂P/∂(column) × ∂P/∂(row), central differences."""
    G = P.reshape(nz, ny, 3)
    ty = np.gradient(G, axis=1)
    tz = np.gradient(G, axis=0)
    n = np.cross(tz, ty).reshape(-1, 3)  # +x for the rest grid (rows go down, columns +y)
    return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-12)


class CurtainWorld(SceneWorld):
    def __init__(self, sim: Any, spec: SceneSpec, wake: bool = True) -> None:
        super().__init__(sim, spec)
        c = self.c = spec.params
        cid = sim.client
        p.setPhysicsEngineParameter(numSolverIterations=CLOTH_SOLVER_ITERATIONS, physicsClientId=cid)
        self.bodies = add_static_geometry(cid, spec.geometry)
        rest, self.faces = cloth_grid(c)
        fd, path = tempfile.mkstemp(suffix=".obj", prefix="floatgs_cloth_")
        with os.fdopen(fd, "w") as fh:  # vertices relative to the top-left node (the base position)
            for v in rest - rest[0]:
                fh.write(f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}\n")
            for f in self.faces + 1:
                fh.write(f"f {f[0]} {f[1]} {f[2]}\n")
        try:
            self.cloth = p.loadSoftBody(
                path, basePosition=tuple(rest[0]), mass=c.mass_kg, useNeoHookean=0, useBendingSprings=1,
                useMassSpring=1, springElasticStiffness=c.spring_stiffness,
                springDampingStiffness=c.spring_damping, springBendingStiffness=c.bending_stiffness,
                useSelfCollision=0, frictionCoeff=0.5, useFaceContact=0, collisionMargin=0.01,
                physicsClientId=cid)
        finally:
            os.unlink(path)
        self.rest = self._mesh()
        self.n_nodes = len(self.rest)
        if self.n_nodes != c.nodes_y * c.nodes_z:
            raise RuntimeError(f"cloth: PyBullet made {self.n_nodes} nodes, expected {c.nodes_y * c.nodes_z}")
        for k in range(c.nodes_y):  # the top row hangs on the rail
            p.createSoftBodyAnchor(self.cloth, k, -1, -1, physicsClientId=cid)
        self.areas = node_areas(c)
        self.rho = sim.plant.rotors.air_density_kg_m3
        self.wake_on = wake
        self.jets: list[Jet] = []
        self.jets_override: Callable[[Any], list[Jet]] | None = None
        self.positions = self.rest.copy()
        self._prev = self.rest.copy()
        self.anchors: list[int] = []
        self.hooked_nodes: np.ndarray = np.zeros(0, dtype=np.int64)
        self.hooked = False
        self.pull_m = 0.0
        self._hook_rest = np.zeros((0, 3))
        sim.physics_hooks.append(self._physics_step)

    # -- per physics step -------------------------------------------------------------------------
    def _mesh(self) -> np.ndarray:
        _, verts = p.getMeshData(self.cloth, -1, flags=p.MESH_DATA_SIMULATION_MESH,
                                 physicsClientId=self.sim.client)
        return np.asarray(verts, dtype=float)

    def _physics_step(self, sim: Any) -> None:
        P = self._mesh()
        vel = (P - self.positions) / sim.physics_dt
        self.positions = P
        if not (self.wake_on and self.jets):
            return
        u = jet_velocity(P, self.jets, self.rho) - vel
        n = grid_normals(P, self.c.nodes_y, self.c.nodes_z)
        F = normal_drag(u, n, self.areas, self.rho, self.c.drag_cd)
        big = np.flatnonzero(np.abs(F).max(axis=1) > MIN_FORCE_N)
        apply, cloth, cid, frame = p.applyExternalForce, self.cloth, sim.client, p.WORLD_FRAME
        zero = (0.0, 0.0, 0.0)
        for k, f in zip(big.tolist(), F[big].tolist(), strict=True):
            apply(cloth, k, f, zero, frame, physicsClientId=cid)

    # -- per control tick -------------------------------------------------------------------------
    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        if self.wake_on:
            self.jets = self.jets_override(sim) if self.jets_override is not None else (
                float_jets(sim) if sim.armed else [])
        if mission is not None and t_mission is not None and hasattr(mission, "active"):
            want = mission.active(t_mission, "engage", "release")
            if want and not self.anchors:
                self.engage(sim)
            elif not want and self.anchors:
                self.release(sim)
        if self.anchors:
            d = self._hook_rest[:, 0] - self.positions[self.hooked_nodes, 0]  # away from the plane (−x)
            self.pull_m = max(self.pull_m, float(np.mean(d)))

    def hook_tips(self, sim: Any) -> np.ndarray:
        st = sim.true_state()
        R = np.asarray(st.R).reshape(3, 3)
        return np.asarray(st.position) + np.asarray(self.c.hooks_body_m) @ R.T

    def engage(self, sim: Any) -> int:
        """Anchor the nodes near each hook tip to the drone; returns how many were taken."""
        tips = self.hook_tips(sim)
        d = np.linalg.norm(self.positions[:, None, :] - tips[None, :, :], axis=2)
        nodes = np.flatnonzero((d < self.c.hook_engage_m).any(axis=1))
        nodes = nodes[nodes >= self.c.nodes_y]  # not the rail row
        for k in nodes.tolist():
            self.anchors.append(p.createSoftBodyAnchor(self.cloth, k, sim.body, -1, physicsClientId=sim.client))
        if len(nodes):
            self.hooked = True
            self.hooked_nodes = nodes
            self._hook_rest = self.positions[nodes].copy()
        return len(nodes)

    def release(self, sim: Any) -> None:
        for a in self.anchors:
            p.removeConstraint(a, physicsClientId=sim.client)
        self.anchors = []

    def snapshot(self) -> dict[str, np.ndarray]:
        return {"cloth_vertices": self.positions.copy(), "cloth_faces": self.faces}

    def reset(self) -> None:
        self.release(self.sim)
        self.hooked, self.pull_m = False, 0.0
        # the cloth itself keeps its state (PyBullet cannot reset soft-body nodes in place)

    def deflection_m(self) -> float:
        """Largest node displacement along the curtain normal from the rest grid."""
        return float(np.max(np.abs(self.positions[:, 0] - self.rest[:, 0])))
