"""The watering mission: fly to the pot, tilt-hover so the can pours, level out, fly away.

Metrics: poured_kg, in_pot_fraction (of the water that landed), pos_err_rmse_m while water flows
(the drone's mass is changing then) and the mass change itself.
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
from floatgs.experiments.tracking import Progress, fly, rmse, with_power
from floatgs.scene import load_scene
from floatgs.sim.scenes import scene_airframe
from floatgs.sim.scenes.watering import WateringWorld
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
    spec = load_scene(config.scene)
    traj = WaypointPath(spec.waypoints, mode=config.mode)
    params = scene_airframe(spec, load_airframe())
    wall0 = time.perf_counter()
    sim_config = SimConfig(seed=config.seed, realism=load_realism(config.realism))
    with Simulation(params, sim_config, start_position=spec.start_position_m) as sim:
        world = WateringWorld(sim, spec, wake=config.wake)
        start_mass = sim.plant.body.mass_kg
        shots: list[np.ndarray] = []  # the drops in flight every 0.5 s while pouring
        every = int(round(0.5 / sim.control_dt))
        tick = [0]

        def extra() -> float:
            tick[0] += 1
            if world.pouring and tick[0] % every == 0:
                shots.append(world.pos.copy())
            return world.flow_kg_s

        log = fly(sim, traj, world=world, progress=Progress(traj.duration_s, config.progress, label="watering"),
                        sample_extra=extra)
    wall = time.perf_counter() - wall0
    pouring = log.extra > 0.0
    crit = spec.criteria
    result: dict[str, Any] = {
        "scene": "watering", "mode": config.mode, "seed": config.seed, "realism": config.realism,
        "poured_kg": float(world.poured_kg),
        "landed_kg": float(world.landed_kg),
        "in_pot_fraction": float(world.in_pot_fraction),
        "pos_err_rmse_m": rmse(log.pos_error[pouring]),
        "pos_err_max_pour_m": float(np.max(np.linalg.norm(log.pos_error[pouring], axis=1))) if pouring.any()
        else float("nan"),
        "pour_s": float(pouring.sum() * sim.control_dt),
        "mass_start_kg": float(start_mass),
        "mass_end_kg": float(world.dry_mass_kg + world.water_kg),
        "drops_in_flight_end": int(len(world.pos)),
        "sim_s": float(traj.duration_s), "wall_s": wall, "flight_wall_s": log.wall_s,
        "flight_cpu_s": log.cpu_s, **with_power(log, sim.plant).power,
    }
    result["passed"] = bool(result["in_pot_fraction"] >= crit.min_in_pot_fraction
                            and result["pos_err_rmse_m"] <= crit.max_pos_err_rmse_m and result["poured_kg"] > 0)
    if config.out_dir:
        mid = shots[len(shots) // 2] if shots else None
        result["png"] = scene_plot(spec, config.out_dir, "watering.png", log, world, mid, result)
    return result
