"""Fly a trajectory headless and log it (the log: `floatgs.sim.flight_log`); the tracking metrics the
experiments report."""

from __future__ import annotations

import gc
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from floatgs.airframe.params import flight_airframes
from floatgs.airframe.realism import load_realism
from floatgs.control.trajectories import Hold
from floatgs.records import PackedRows
from floatgs.sim.flight_log import TrackingLog, log_of, log_rows, pack_tick, with_power
from floatgs.sim.simulation import SimConfig, Simulation


class Progress:
    """A progress bar on stderr, shown only once a run has taken more than `after_s` of wall time."""

    def __init__(self, total_s: float, enabled: bool = True, after_s: float = 2.0, label: str = "") -> None:
        self.total, self.enabled, self.after, self.label = total_s, enabled, after_s, label
        self.t0 = time.perf_counter()
        self.shown = False

    def update(self, done_s: float) -> None:
        if not self.enabled or time.perf_counter() - self.t0 < self.after:
            return
        frac = min(1.0, done_s / self.total) if self.total > 0 else 1.0
        bar = "#" * int(30 * frac) + "." * (30 - int(30 * frac))
        sys.stderr.write(f"\r{self.label} [{bar}] {100 * frac:5.1f}%  sim {done_s:6.1f}/{self.total:.1f} s")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


@contextmanager
def gc_paused() -> Iterator[None]:
    """The garbage collector off for a flight loop: the loop makes no reference cycles, and the
    collections its allocations trigger would rescan the whole heap every few milliseconds."""
    was_enabled = gc.isenabled()
    gc.disable()
    try:
        yield
    finally:
        if was_enabled:
            gc.enable()


class World(Protocol):
    """What a flight calls after every control tick besides the simulation (a scene's world)."""

    def update(self, sim: Simulation, mission: Any, t_mission: float | None) -> None: ...


def fly(sim: Simulation, trajectory: Any, duration_s: float | None = None, progress: Progress | None = None,
        world: World | None = None, sample_extra: Callable[[], float] | None = None) -> TrackingLog:
    """Fly `trajectory` from the simulation's present time for its duration (or `duration_s`) and log
    every tick; with a `world`, call `world.update(sim, trajectory, t)` after each tick, and log what
    `sample_extra()` returns in the `extra` column.

    The garbage collector is paused and each row packed into a preallocated buffer (`PackedRows`):
    keeping the tick's objects alive instead costs more than the simulation step itself.
    """
    duration = duration_s if duration_s is not None else trajectory.duration_s
    wall0, cpu0 = time.perf_counter(), time.thread_time()
    rows = log_rows(duration, sim.control_dt)
    with gc_paused():
        _fly_into(rows, sim, trajectory, world, sample_extra, progress)
    if progress is not None:
        progress.update(duration)
        progress.close()
    log = log_of(rows)
    log.wall_s, log.cpu_s = time.perf_counter() - wall0, time.thread_time() - cpu0
    return log


def _fly_into(rows: PackedRows, sim: Simulation, trajectory: Any, world: World | None,
              sample_extra: Callable[[], float] | None, progress: Progress | None) -> None:
    step, sample = sim.step, trajectory.sample
    update = world.update if world is not None else None
    t0 = sim.time_s
    for i in range(rows.rows):
        t = sim.time_s - t0
        ref = sample(t)
        out = step(ref)
        if update is not None:
            update(sim, trajectory, t)
        pack_tick(rows, i, t, sim, ref, out, sample_extra() if sample_extra is not None else 0.0)
        if progress is not None and i % 1000 == 0:
            progress.update(t)

SETTLE_S = 3.0  # a flight on a realism profile starts from this long a hover at the first reference


def settle(sim: Simulation, start: Any) -> None:
    """On a non-ideal plant, hover at the reference's start for SETTLE_S before the flight (unlogged):
    a hardware run begins from a settled hover, not from the model's trim, which the servos' zero
    offsets and the drawn plant do not hold. The ideal plant starts trimmed and flies at once."""
    if sim.hardware is not None:
        fly(sim, Hold(start.position, start.rpy, mode=start.mode), duration_s=SETTLE_S)


class TrackingConfig(Protocol):
    """What every tracking experiment's config holds (frozen dataclasses: Figure8Config, AttitudeConfig),
    read-only."""

    @property
    def seed(self) -> int: ...
    @property
    def mismatch(self) -> bool: ...
    @property
    def gains(self) -> dict[str, Any] | None: ...
    @property
    def plant_mass_scale(self) -> float: ...
    @property
    def plant_kcs_scale(self) -> float: ...
    @property
    def out_dir(self) -> str | None: ...
    @property
    def progress(self) -> bool: ...
    @property
    def realism(self) -> str: ...  # "ideal", "hardware" or a realism TOML
    @property
    def controller(self) -> str: ...  # "full" or "paper"


def run_tracking_experiment(name: str, trajectory: Any, config: TrackingConfig,
                            metrics: Callable[[TrackingLog], dict[str, float]],
                            plot: Callable[[TrackingLog, dict[str, Any], Path], Path]) -> dict[str, Any]:
    """Fly `trajectory` in free space from its start, compute `metrics` (and the power figures), and
    with `out_dir` write `<name>.csv` and `<name>.png` (by `plot`). Returns the metrics with sim_s,
    wall_s and paths. The config's `realism` names the plant's realism profile, `controller` the flight
    controller."""
    wall0 = time.perf_counter()
    start = trajectory.sample(0.0)
    model, plant = flight_airframes(config.gains, config.mismatch, config.plant_mass_scale, config.plant_kcs_scale)
    sim_config = SimConfig(seed=config.seed, mismatch=config.mismatch, ground=False,
                           realism=load_realism(config.realism), controller=config.controller)
    with Simulation(model, config=sim_config, start_position=start.position, start_rpy=start.rpy,
                    plant=plant) as sim:
        settle(sim, start)
        log = with_power(fly(sim, trajectory, progress=Progress(trajectory.duration_s, config.progress, label=name)),
                         sim.plant)
    result: dict[str, Any] = metrics(log)
    result.update(log.power)
    result.update(sim_s=float(trajectory.duration_s), wall_s=time.perf_counter() - wall0, seed=config.seed,
                  mismatch=config.mismatch, realism=config.realism, controller=config.controller,
                  finite=bool(np.isfinite(log.p).all() and np.isfinite(log.u).all()))
    if config.out_dir:
        out = Path(config.out_dir)
        out.mkdir(parents=True, exist_ok=True)
        result["csv"] = str(log.write_csv(out / f"{name}.csv"))
        result["png"] = str(plot(log, result, out / f"{name}.png"))
    return result
