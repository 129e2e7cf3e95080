"""The watering mission: fly to the pot, tilt-hover so the can pours, level out, fly away.

Metrics (`floatgs.sim.scenes.watering.watering_metrics`, also what the ground station's live mission
is judged by): poured_kg, in_pot_fraction (of the water that landed), pos_err_rmse_m while water
flows (the drone's mass is changing then), contacts with the pot and the mass change itself.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from floatgs.airframe.params import load_airframe
from floatgs.airframe.realism import load_realism
from floatgs.control.waypoints import WaypointPath
from floatgs.experiments.scene_output import scene_plot
from floatgs.experiments.tracking import Progress, fly
from floatgs.scene import load_scene
from floatgs.sim.scenes import scene_airframe
from floatgs.sim.scenes.watering import WateringWorld, watering_metrics
from floatgs.sim.simulation import SimConfig, Simulation


@dataclass(frozen=True)
class WateringConfig:
    scene: str = "watering"
    mode: str = "fa"
    seed: int = 0
    realism: str = "ideal"  # the plant's realism profile: "ideal", "hardware" or a TOML
    wake: bool = True  # wake drag on the drops
    out_dir: str | None = None
    progress: bool = False


def run_watering(config: WateringConfig = WateringConfig()) -> dict[str, Any]:
    """Fly the watering mission; returns its figures and pass / fail (`watering_metrics`)."""
    spec = load_scene(config.scene)
    traj = WaypointPath(spec.waypoints, mode=config.mode)
    params = scene_airframe(spec, load_airframe())
    wall0 = time.perf_counter()
    sim_config = SimConfig(seed=config.seed, realism=load_realism(config.realism))
    with Simulation(params, sim_config, start_position=spec.start_position_m) as sim:
        world = WateringWorld(sim, spec, wake=config.wake)
        shots: list[np.ndarray] = []  # the drops in flight every 0.5 s while pouring
        every = int(round(0.5 / sim.control_dt))
        tick = [0]

        def extra() -> float:
            tick[0] += 1
            if world.pouring and tick[0] % every == 0:
                shots.append(world.pos.copy())
            return world.log_value()

        log = fly(sim, traj, world=world, progress=Progress(traj.duration_s, config.progress, label="watering"),
                  sample_extra=extra)
    wall = time.perf_counter() - wall0
    result: dict[str, Any] = {
        "scene": "watering", "mode": config.mode, "seed": config.seed, "realism": config.realism,
        **watering_metrics(spec, log, world, sim.plant, config.mode),
        "sim_s": float(traj.duration_s), "wall_s": wall, "flight_wall_s": log.wall_s, "flight_cpu_s": log.cpu_s,
    }
    if config.out_dir:
        mid = shots[len(shots) // 2] if shots else None
        result["png"] = scene_plot(spec, config.out_dir, "watering.png", log, world, mid, result)
    return result
