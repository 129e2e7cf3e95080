"""The watering mission: fly to the pot, tilt-hover so the can pours, level out, fly away.

Metrics (`watering_metrics`, also what the ground station's live mission is judged by): poured_kg,
in_pot_fraction (of the water that landed), pos_err_rmse_m while water flows (the drone's mass is
changing then), contacts with the pot and the mass change itself.
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from floatgs.airframe.params import AirframeParams, load_airframe
from floatgs.airframe.realism import load_realism
from floatgs.control.waypoints import WaypointPath
from floatgs.experiments.scene_output import scene_plot
from floatgs.experiments.tracking import Progress, TrackingLog, fly, rmse, with_power
from floatgs.scene import SceneSpec, load_scene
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


def watering_metrics(spec: SceneSpec, log: TrackingLog, world: WateringWorld, plant: AirframeParams,
                     mode: str) -> dict[str, Any]:
    """The watering mission's figures and its pass / fail from the flight's log (its `extra` column the
    spout's flow, kg/s) and the world's water: `passed` when some water was poured, at least
    `min_in_pot_fraction` of what landed is in the pot, and the position error's RMSE while pouring
    is at most `max_pos_err_rmse_m`. (`mode` does not change the verdict.)"""
    pouring = log.extra > 0.0
    crit = spec.criteria
    out: dict[str, Any] = {
        "poured_kg": float(world.poured_kg),
        "landed_kg": float(world.landed_kg),
        "in_pot_fraction": float(world.in_pot_fraction),
        "pos_err_rmse_m": rmse(log.pos_error[pouring]),
        "pos_err_max_pour_m": float(np.max(np.linalg.norm(log.pos_error[pouring], axis=1))) if pouring.any()
        else float("nan"),
        "pour_s": float(pouring.sum() * world.sim.control_dt),
        "pot_contacts": int(world.pot_contacts),
        "mass_start_kg": float(world.dry_mass_kg + spec.params.water_kg),
        "mass_end_kg": float(world.dry_mass_kg + world.water_kg),
        "drops_in_flight_end": int(len(world.pos)),
        **with_power(log, plant).power,
    }
    out["passed"] = bool(out["in_pot_fraction"] >= crit.min_in_pot_fraction
                         and out["pos_err_rmse_m"] <= crit.max_pos_err_rmse_m and out["poured_kg"] > 0)
    return out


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
