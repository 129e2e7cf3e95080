"""The common part of the scene worlds: static geometry as PyBullet bodies, the world interface."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.wake import Jet, float_jet
from floatgs.control.so3 import rpy_to_quat
from floatgs.scene import Box, Cylinder, SceneSpec


def _shape(client: int, g: Box | Cylinder) -> tuple[int, tuple, tuple]:
    if isinstance(g, Box):
        half = tuple(0.5 * s for s in g.size_m)
        shape = p.createCollisionShape(p.GEOM_BOX, halfExtents=half, physicsClientId=client)
        w, x, y, z = rpy_to_quat(*g.rpy_rad)
        return shape, tuple(g.center_m), (x, y, z, w)
    shape = p.createCollisionShape(p.GEOM_CYLINDER, radius=g.radius_m, height=g.height_m, physicsClientId=client)
    return shape, tuple(g.center_m), (0.0, 0.0, 0.0, 1.0)


def add_static_geometry(client: int, geometry: Sequence[Box | Cylinder]) -> dict[str, int]:
    """One static (mass 0) body per geometry item; returns name → body id."""
    out = {}
    for g in geometry:
        shape, pos, orn = _shape(client, g)
        out[g.name] = p.createMultiBody(0.0, shape, basePosition=pos, baseOrientation=orn, physicsClientId=client)
    return out


def add_compound(client: int, geometry: Sequence[Box]) -> int:
    """Several boxes as ONE static body (one contact query for the whole wall)."""
    kinds, halves, positions, orns = [], [], [], []
    for g in geometry:
        w, x, y, z = rpy_to_quat(*g.rpy_rad)
        kinds.append(p.GEOM_BOX)
        halves.append([0.5 * s for s in g.size_m])
        positions.append(list(g.center_m))
        orns.append([x, y, z, w])
    shape = p.createCollisionShapeArray(kinds, halfExtents=halves, collisionFramePositions=positions,
                                        collisionFrameOrientations=orns, physicsClientId=client)
    return p.createMultiBody(0.0, shape, physicsClientId=client)


class SceneWorld:
    """A scene built into a simulation. Subclasses add their bodies, hooks and metrics.

    `concurrent`: the simulation runs in a thread beside others that need the GIL (the ground
    station's live vehicle), so a world with heavy work of its own (the curtain's cloth) does it in a
    process of its own. Headless runs leave it off: there a process costs its round trips and frees
    nothing. The figures are the same either way."""

    def __init__(self, sim: Any, spec: SceneSpec, concurrent: bool = False) -> None:
        self.sim = sim
        self.spec = spec
        self.concurrent = concurrent

    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        """Once per control tick, after the physics (mission events: hooks, pouring)."""

    def log_value(self) -> float:
        """The one figure of the scene's state a flight logs each control tick (the flight log's
        `extra` column, which the kind's metrics read: the watering can's flow); 0 by default."""
        return 0.0

    def snapshot(self) -> dict[str, np.ndarray]:
        """Copies of the moving things, world metres (keys cloth_vertices, cloth_faces, water_drops)."""
        return {}

    def contacts(self) -> dict[str, int]:
        """The drone's contacts with the scene so far, per thing touched ("the wall", "the pot"...):
        contact points summed over the control ticks (penetration points, contact distance < 0, for
        rigid things; the cloth's nodes touching the hull for the curtain). Empty: none, or a scene
        that does not count them."""
        return {}

    def reset(self) -> None:
        """Back to the scene's initial state (the drone is reset by the vehicle)."""

    def close(self) -> None:
        """Release what the scene holds outside the simulation's world (the cloth's own world)."""


def float_jets(sim: Any) -> list[Jet]:
    """FLOAT's jet from the actuator state: thrust f1 + f2, deflected by the surfaces' lateral force.

    The lateral force is the body-frame (Tx, Ty) of the actual actuator positions, in the world.
    """
    u = sim.actuators.state
    (fx, fy, _fz), _ = sim.actuator_wrench()
    st = sim.last_state or sim.true_state()
    R = st.R
    z = (R[2], R[5], R[8])
    lat = (R[0] * fx + R[1] * fy, R[3] * fx + R[4] * fy, R[6] * fx + R[7] * fy)
    r = sim.plant.rotors
    return [float_jet(st.position, z, u[0] + u[1], lat, r.jet_exit_z_m, r.radius_m)]
