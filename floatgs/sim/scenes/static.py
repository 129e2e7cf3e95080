"""A static obstacle course: every box and cylinder of the scene a static body; contacts and the
closest approach to each obstacle per control tick."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.params import AirframeParams
from floatgs.scene import SceneSpec
from floatgs.sim.flight_log import TrackingLog, rmse, with_power
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry

NEAR_M = 0.3  # the clearance is tracked while the hull is this close to an obstacle
MAX_TILT_DEG = 60.0  # beyond this at the end the drone has tumbled


class StaticWorld(SceneWorld):
    def __init__(self, sim: Any, spec: SceneSpec, concurrent: bool = False) -> None:
        super().__init__(sim, spec, concurrent)
        self.bodies = add_static_geometry(sim.client, spec.geometry)
        self.names = {body: name for name, body in self.bodies.items()}
        self.reset()

    def reset(self) -> None:
        self.penetrations = 0
        self.contact_ticks = 0
        self.max_depth_m = 0.0
        self.min_clearance_m = float("inf")
        self.closest = ""  # the obstacle of the closest approach
        self.touched: set[str] = set()
        self.points_by_name: dict[str, int] = {}

    def contacts(self) -> dict[str, int]:
        return {f"the {name.replace('_', ' ')}": n for name, n in self.points_by_name.items()}

    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        """Count contact points with an obstacle at distance < 0 (penetrations); track the closest approach."""
        cid = sim.client
        neg = [pt for pt in p.getContactPoints(bodyA=sim.body, physicsClientId=cid)
               if pt[2] in self.names and pt[8] < 0.0]
        if neg:
            self.penetrations += len(neg)
            self.contact_ticks += 1
            self.max_depth_m = max(self.max_depth_m, -min(pt[8] for pt in neg))
            self.touched.update(self.names[pt[2]] for pt in neg)
            for pt in neg:
                name = self.names[pt[2]]
                self.points_by_name[name] = self.points_by_name.get(name, 0) + 1
        for body, name in self.names.items():
            pts = p.getClosestPoints(sim.body, body, NEAR_M, physicsClientId=cid)
            if pts:
                d = min(pt[8] for pt in pts)
                if d < self.min_clearance_m:
                    self.min_clearance_m, self.closest = d, name


def static_metrics(spec: SceneSpec, log: TrackingLog, world: StaticWorld, plant: AirframeParams,
                   mode: str) -> dict[str, Any]:
    """The course's figures and its pass / fail from the flight's log and the world's contact counts:
    `passed` when the last waypoint is reached (within the tolerance, upright) with at most the
    allowed penetrations. (`mode` does not change the verdict here.)"""
    final_error = math.dist(log.p[-1], spec.waypoints[-1].position_m)
    crit = spec.criteria
    out: dict[str, Any] = {
        "penetrations": int(world.penetrations),
        "contact_ticks": int(world.contact_ticks),
        "max_penetration_depth_m": float(world.max_depth_m),
        "touched": ", ".join(sorted(world.touched)),
        "min_clearance_m": float(world.min_clearance_m),
        "closest_obstacle": world.closest,
        "final_error_m": final_error,
        "max_tilt_deg": float(np.max(log.tilt_deg)),
        "pos_err_rmse_m": rmse(log.pos_error),
        "pos_err_max_m": float(np.max(np.linalg.norm(log.pos_error, axis=1))),
        **with_power(log, plant).power,
    }
    out["reached"] = bool(final_error <= crit.final_tolerance_m and float(log.tilt_deg[-1]) < MAX_TILT_DEG)
    out["passed"] = bool(out["reached"] and out["penetrations"] <= crit.max_penetrations)
    return out
