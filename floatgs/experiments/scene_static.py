"""A static obstacle course (`kind = "static"`): fly the scene file's waypoints among its boxes and
cylinders, each leg in its own flight mode (or all in `mode` when given).

Passed: no more contact points with an obstacle at distance < 0 than the criteria allow, and the
drone ends within `final_tolerance_m` of the last waypoint, upright.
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
from floatgs.scene_parts import MODES
from floatgs.sim.scenes.static import StaticWorld, static_metrics
from floatgs.sim.simulation import SimConfig, Simulation


@dataclass(frozen=True)
class StaticConfig:
    scene: str = "obstacles"  # name or path of a scene file of kind "static"
    mode: str = ""  # "fa" or "ua" for every leg; "": each waypoint's own mode
    seed: int = 0
    realism: str = "ideal"  # the plant's realism profile: "ideal", "hardware" or a TOML
    out_dir: str | None = None
    progress: bool = False

    def __post_init__(self) -> None:
        if self.mode not in ("", *MODES):
            raise ValueError(f"mode: must be one of {', '.join(MODES)} or empty, got {self.mode!r}")


def run_static(config: StaticConfig = StaticConfig()) -> dict[str, Any]:
    """Fly the course; returns passed, penetrations, min_clearance_m, final_error_m and tracking figures."""
    spec = load_scene(config.scene)
    if spec.kind != "static":
        raise ValueError(f"scene: {spec.name!r} is a {spec.kind} scene, not a static obstacle course")
    traj = WaypointPath(spec.waypoints, mode=config.mode or None)
    wall0 = time.perf_counter()
    sim_config = SimConfig(seed=config.seed, realism=load_realism(config.realism))
    with Simulation(config=sim_config, start_position=spec.start_position_m) as sim:
        world = StaticWorld(sim, spec)
        log = fly(sim, traj, world=world, progress=Progress(traj.duration_s, config.progress, label=spec.name))
    wall = time.perf_counter() - wall0
    result: dict[str, Any] = {
        "scene": spec.name, "kind": "static", "mode": config.mode or "per waypoint", "seed": config.seed,
        "realism": config.realism, **static_metrics(spec, log, world, sim.plant, config.mode),
        "sim_s": float(traj.duration_s), "wall_s": wall, "flight_wall_s": log.wall_s, "flight_cpu_s": log.cpu_s,
    }
    if config.out_dir:
        result["png"] = scene_plot(spec, config.out_dir, f"{spec.name}.png", log, result)
    return result
