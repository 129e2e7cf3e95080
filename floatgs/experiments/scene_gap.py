"""The inclined-gap mission: approach, roll to the slot angle, cross on its centre line, level out.

In FA mode the drone holds the roll while flying straight; in UA mode the same path is flown with the
attitude from flatness (level on a straight line), which is 268 mm wide across a 250 mm slot.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from floatgs.airframe.params import AirframeParams
from floatgs.airframe.realism import load_realism
from floatgs.control.waypoints import WaypointPath
from floatgs.experiments.scene_output import scene_plot
from floatgs.experiments.tracking import Progress, TrackingLog, fly, rmse, with_power
from floatgs.scene import SceneSpec, load_scene
from floatgs.sim.scenes.gap import GapWorld
from floatgs.sim.simulation import SimConfig, Simulation


@dataclass(frozen=True)
class GapConfig:
    scene: str = "gap"  # name or path of the scene file
    mode: str = "fa"
    seed: int = 0
    realism: str = "ideal"  # the plant's realism profile: "ideal", "hardware" or a TOML
    out_dir: str | None = None
    progress: bool = False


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


def run_gap(config: GapConfig = GapConfig()) -> dict[str, Any]:
    """Fly the gap mission; returns traversed, penetrations, min_clearance_m and tracking figures."""
    spec = load_scene(config.scene)
    traj = WaypointPath(spec.waypoints, mode=config.mode)
    wall0 = time.perf_counter()
    sim_config = SimConfig(seed=config.seed, realism=load_realism(config.realism))
    with Simulation(config=sim_config, start_position=spec.start_position_m) as sim:
        world = GapWorld(sim, spec)
        log = fly(sim, traj, world=world, progress=Progress(traj.duration_s, config.progress, label="gap"))
    wall = time.perf_counter() - wall0
    result: dict[str, Any] = {
        "scene": "gap", "mode": config.mode, "seed": config.seed, "realism": config.realism,
        **gap_metrics(spec, log, world, sim.plant, config.mode),
        "sim_s": float(traj.duration_s), "wall_s": wall, "flight_wall_s": log.wall_s, "flight_cpu_s": log.cpu_s,
    }
    if config.out_dir:
        result["png"] = scene_plot(spec, config.out_dir, f"gap_{config.mode}.png", log, result)
    return result
