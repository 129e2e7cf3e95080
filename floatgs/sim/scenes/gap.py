"""The inclined gap: the wall as one static compound body; contacts and clearance per control tick."""

from __future__ import annotations

from typing import Any

import pybullet as p

from floatgs.scene import Box, SceneSpec
from floatgs.sim.scenes.base import SceneWorld, add_compound, add_static_geometry

NEAR_M = 0.3  # contacts and clearance are queried only while the CoM is this close to the wall plane
             # (the hull reaches 0.19 m from its CoM)


class GapWorld(SceneWorld):
    def __init__(self, sim: Any, spec: SceneSpec) -> None:
        super().__init__(sim, spec)
        wall = [g for g in spec.geometry if isinstance(g, Box) and g.name.startswith("wall_")]
        other = [g for g in spec.geometry if g not in wall]
        self.wall = add_compound(sim.client, wall)
        self.others = add_static_geometry(sim.client, other)
        self.reset()

    def reset(self) -> None:
        self.penetrations = 0
        self.contact_ticks = 0
        self.min_clearance_m = float("inf")
        self.max_depth_m = 0.0

    def contacts(self) -> dict[str, int]:
        return {"the wall": self.penetrations} if self.penetrations else {}

    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        """Count contact points with distance < 0 (penetrations) and track the closest approach."""
        cid = sim.client
        x = sim.last_state.position[0] if sim.last_state is not None else 0.0
        if abs(x - self.spec.params.wall_x_m) > NEAR_M:
            return
        pts = p.getClosestPoints(sim.body, self.wall, NEAR_M, physicsClientId=cid)
        if not pts:
            return
        dmin = min(pt[8] for pt in pts)
        self.min_clearance_m = min(self.min_clearance_m, dmin)
        neg = [pt for pt in p.getContactPoints(sim.body, self.wall, physicsClientId=cid) if pt[8] < 0.0]
        if neg:
            self.penetrations += len(neg)
            self.contact_ticks += 1
            self.max_depth_m = max(self.max_depth_m, -min(pt[8] for pt in neg))
