"""The inclined-gap mission: approach, roll to the slot angle, cross on its centre line, level out.

In FA mode the drone holds the roll while flying straight; in UA mode the same path is flown with the
attitude from flatness (level on a straight line), which is 268 mm wide across a 250 mm slot.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from floatgs.airframe.realism import load_realism
from floatgs.control.waypoints import WaypointPath
from floatgs.experiments.scene_output import scene_plot
from floatgs.experiments.tracking import Progress, fly
from floatgs.scene import load_scene
from floatgs.sim.scenes.gap import GapWorld, gap_metrics
from floatgs.sim.simulation import SimConfig, Simulation


@dataclass(frozen=True)
class GapConfig:
    scene: str = "gap"  # name or path of the scene file
    mode: str = "fa"
    seed: int = 0
    realism: str = "ideal"  # the plant's realism profile: "ideal", "hardware" or a TOML
    out_dir: str | None = None
    progress: bool = False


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
