"""The inclined gap: the wall as one static compound body; contacts and clearance per control tick."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.params import AirframeParams
from floatgs.scene import Box, SceneSpec
from floatgs.sim.flight_log import TrackingLog, rmse, with_power
from floatgs.sim.scenes.base import SceneWorld, add_compound, add_static_geometry

NEAR_M = 0.3  # contacts and clearance are queried only while the CoM is this close to the wall plane
             # (the hull reaches 0.19 m from its CoM)


class GapWorld(SceneWorld):
    def __init__(self, sim: Any, spec: SceneSpec, concurrent: bool = False) -> None:
        super().__init__(sim, spec, concurrent)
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


def gap_traversed(spec: SceneSpec, log: TrackingLog) -> bool:
    """CoM beyond the wall's far face by the margin, near the slot's line, and not tumbled."""
    g, crit = spec.params, spec.criteria
    end = log.p[-1]
    beyond = end[0] > g.wall_x_m + 0.5 * g.wall_thickness_m + crit.traverse_margin_m
    on_line = math.hypot(end[1] - g.slot_center_m[1], end[2] - g.slot_center_m[2]) < 0.5 * g.slot_length_m
    upright = float(np.max(log.tilt_deg)) < 60.0
    return bool(beyond and on_line and upright)


def gap_metrics(spec: SceneSpec, log: TrackingLog, world: GapWorld, plant: AirframeParams, mode: str) -> dict[str, Any]:
    """The gap mission's figures and its pass / fail from the flight's log and the world's contact
    counts: `passed` in FA is traversed with at most the allowed penetrations; in UA (where the level
    drone is wider than the slot) a contact or no traversal is the expected outcome."""
    crossing = np.abs(log.p[:, 0] - spec.params.wall_x_m) < 0.2
    roll = np.degrees(np.arctan2(log.R[:, 7], log.R[:, 8]))
    out: dict[str, Any] = {
        "traversed": gap_traversed(spec, log),
        "penetrations": int(world.penetrations),
        "contact_ticks": int(world.contact_ticks),
        "max_penetration_depth_m": float(world.max_depth_m),
        "min_clearance_m": float(world.min_clearance_m),
        "roll_at_wall_deg": float(np.mean(roll[crossing])) if crossing.any() else math.nan,
        "slot_angle_deg": float(spec.params.slot_angle_deg),
        "pos_err_rmse_m": rmse(log.pos_error),
        "pos_err_max_m": float(np.max(np.linalg.norm(log.pos_error, axis=1))),
        **with_power(log, plant).power,
    }
    ok = out["traversed"] and out["penetrations"] <= spec.criteria.max_penetrations
    out["passed"] = bool(ok) if mode == "fa" else bool(out["penetrations"] > 0 or not out["traversed"])
    return out
