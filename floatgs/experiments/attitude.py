"""Hover attitude tracking (paper Fig. 8): ±20° sines at 1.5 rad/s on roll then pitch, first half
holding each peak for π/2 s, second half continuous, position held."""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from floatgs.control.trajectories import AttitudeSine
from floatgs.experiments.tracking import run_tracking_experiment
from floatgs.sim.flight_log import TrackingLog, rmse


@dataclass(frozen=True)
class AttitudeConfig:
    seed: int = 0
    mismatch: bool = False
    gains: dict[str, Any] | None = None  # a --gains file's [control] / [paper_control] tables
    plant_mass_scale: float = 1.0  # the plant's mass and Kcs times these (the controller is not told)
    plant_kcs_scale: float = 1.0
    amplitude_deg: float = 20.0
    omega_rad_s: float = 1.5
    cycles: int = 2
    out_dir: str | None = None
    progress: bool = False
    realism: str = "ideal"  # "ideal", "hardware" or a realism TOML
    controller: str = "full"  # "full" or "paper"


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
    from floatgs.experiments.plots import plot_attitude

    traj = AttitudeSine(amplitude_rad=math.radians(config.amplitude_deg), omega_rad_s=config.omega_rad_s,
                        cycles=config.cycles)
    return run_tracking_experiment("attitude", traj, config, attitude_metrics, plot_attitude)
