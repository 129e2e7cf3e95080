"""Fly a scene's mission headless: the simulation, the scene world's per-tick update, and a log."""

from __future__ import annotations

import struct
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from floatgs.experiments.tracking import PoseLog, Progress, gc_paused, power_metrics


@dataclass
class SceneLog(PoseLog):
    """One row per control tick (SI): time, position, reference position, R row-major, extra per tick."""

    t: np.ndarray
    p: np.ndarray
    p_ref: np.ndarray
    R: np.ndarray
    saturated: np.ndarray
    extra: np.ndarray  # whatever `sample_extra` returned each tick (float), or zeros
    u: np.ndarray  # actuator states (f1, f2, θ1, θ2, δ1, δ2)
    wall_s: float = 0.0  # wall time of the flight itself (no set-up)
    cpu_s: float = 0.0  # CPU time of the flying thread (what a shared machine does not distort)
    power: dict[str, float] = field(default_factory=dict)  # mean_power_w, energy_wh, battery_soc_end


_WIDTH = 24  # t, p (3), p_ref (3), R (9), saturated, extra, u (6)
_ROW = struct.Struct(f"{_WIDTH}d")


def fly_scene(sim: Any, world: Any, trajectory: Any, duration_s: float | None = None,
              progress: Progress | None = None, sample_extra: Any = None) -> SceneLog:
    """Fly `trajectory` from t = 0 of the simulation clock, calling `world.update` after every tick.

    Rows are packed as doubles into one buffer (as `fly` does): a list of per-tick tuples would
    leave tens of thousands of objects for the garbage collector to scan when the flight ends.
    """
    duration = trajectory.duration_s if duration_s is None else duration_s
    wall0, cpu0 = time.perf_counter(), time.thread_time()
    n = int(round(duration / sim.control_dt))
    t0 = sim.time_s
    buf = bytearray(n * _ROW.size)
    pack, size = _ROW.pack_into, _ROW.size
    sample, step, update, act = trajectory.sample, sim.step, world.update, sim.actuators
    with gc_paused():
        for i in range(n):
            tm = sim.time_s - t0
            ref = sample(tm)
            out = step(ref)
            update(sim, trajectory, tm)
            st = sim.last_state
            pack(buf, i * size, tm, *st.position, *ref.position, *st.R,
                 1.0 if out is not None and out.allocation.saturated else 0.0,
                 sample_extra() if sample_extra is not None else 0.0, *act.state)
            if progress is not None and i % 500 == 0:
                progress.update(tm)
    if progress is not None:
        progress.update(duration)
        progress.close()
    rows = np.frombuffer(buf, dtype=np.float64).reshape(n, _WIDTH)
    wall, cpu = time.perf_counter() - wall0, time.thread_time() - cpu0
    u = rows[:, 18:24]
    _, power = power_metrics(rows[:, 0], u, sim.plant)
    return SceneLog(rows[:, 0], rows[:, 1:4], rows[:, 4:7], rows[:, 7:16], rows[:, 16], rows[:, 17], u, wall, cpu,
                    power)
