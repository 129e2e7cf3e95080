"""Hover attitude tracking (paper Fig. 8): ±20° sines at 1.5 rad/s on roll then pitch, first half
holding each peak for π/2 s, second half continuous, position held."""

from __future__ import annotations

import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from floatgs.control.trajectories import AttitudeSine
from floatgs.experiments.tracking import Progress, TrackingLog, fly, rmse
from floatgs.sim.simulation import SimConfig, Simulation


@dataclass(frozen=True)
class AttitudeConfig:
    seed: int = 0
    mismatch: bool = False
    amplitude_deg: float = 20.0
    omega_rad_s: float = 1.5
    cycles: int = 2
    out_dir: str | None = None
    progress: bool = False


def attitude_metrics(log: TrackingLog) -> dict[str, float]:
    att = log.attitude_error_deg
    return {
        "att_rmse_deg": rmse(att),
        "att_max_error_deg": float(att.max()),
        "pos_rmse_m": rmse(log.pos_error),
        "max_tilt_deg": float(log.tilt_deg.max()),
        "saturated_fraction": float(log.saturated.mean()),
    }


def run_attitude(config: AttitudeConfig = AttitudeConfig()) -> dict[str, Any]:
    """Fly the hover attitude sine headless; returns the metrics (and artefact paths with out_dir)."""
    import math

    traj = AttitudeSine(amplitude_rad=math.radians(config.amplitude_deg), omega_rad_s=config.omega_rad_s,
                        cycles=config.cycles)
    wall0 = time.perf_counter()
    with Simulation(config=SimConfig(seed=config.seed, mismatch=config.mismatch, ground=False),
                    start_position=traj.position) as sim:
        log = fly(sim, traj, progress=Progress(traj.duration_s, config.progress, label="attitude"))
    wall = time.perf_counter() - wall0
    result: dict[str, Any] = attitude_metrics(log)
    result.update(sim_s=float(traj.duration_s), wall_s=wall, seed=config.seed, mismatch=config.mismatch)
    if config.out_dir:
        out = Path(config.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result["csv"] = str(log.write_csv(out / "attitude.csv"))
        from floatgs.experiments.plots import plot_attitude

        result["png"] = str(plot_attitude(log, result, out / "attitude.png"))
    return result
