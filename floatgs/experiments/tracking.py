"""Fly a trajectory headless and log it; the tracking metrics the experiments report."""

from __future__ import annotations

import csv
import gc
import math
import sys
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol

import numpy as np

from floatgs.airframe.params import AirframeParams, flight_airframes
from floatgs.airframe.power import energy_j, flight_power_w, flight_soc
from floatgs.airframe.realism import load_realism
from floatgs.control.trajectories import Hold
from floatgs.records import PackedRows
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


@dataclass
class TrackingLog:
    """One row per control tick, all in SI; R and R_ref are row-major 3×3 (body → world).

    `t` counts from the start of the flight. While disarmed R_ref, omega_cmd and u_cmd are NaN.
    """

    t: np.ndarray
    p: np.ndarray
    R: np.ndarray
    omega: np.ndarray
    p_ref: np.ndarray
    v_ref: np.ndarray
    a_ref: np.ndarray
    R_ref: np.ndarray
    omega_cmd: np.ndarray
    u_cmd: np.ndarray  # actuator commands (the allocation's output)
    u: np.ndarray  # actuator states
    ua_weight: np.ndarray
    saturated: np.ndarray
    extra: np.ndarray  # what the flight's `sample_extra` returned each tick, or zeros
    power_w: np.ndarray | None = None  # electrical power per row (rotors, servos, avionics), by `with_power`
    power: dict[str, float] = field(default_factory=dict)  # mean_power_w, energy_wh, battery_soc_end
    wall_s: float = 0.0  # wall time of the flight itself (no set-up)
    cpu_s: float = 0.0  # CPU time of the flying thread (what a shared machine does not distort)

    @property
    def pos_error(self) -> np.ndarray:
        return self.p_ref - self.p

    @property
    def tilt_deg(self) -> np.ndarray:
        return np.degrees(np.arccos(np.clip(self.R[:, 8], -1.0, 1.0)))

    @property
    def attitude_error_deg(self) -> np.ndarray:
        """Geodesic angle between R and R_ref: arccos((tr(R_refᵀR) − 1)/2)."""
        tr = np.einsum("ij,ij->i", self.R, self.R_ref)
        return np.degrees(np.arccos(np.clip((tr - 1.0) / 2.0, -1.0, 1.0)))

    @staticmethod
    def rpy_deg(R: np.ndarray) -> np.ndarray:
        roll = np.arctan2(R[:, 7], R[:, 8])
        pitch = -np.arcsin(np.clip(R[:, 6], -1.0, 1.0))
        yaw = np.arctan2(R[:, 3], R[:, 0])
        return np.degrees(np.stack([roll, pitch, yaw], axis=1))

    def write_csv(self, path: str | Path, every: int = 5) -> Path:
        """Write every `every`-th row (100 Hz at 500 Hz control)."""
        path = Path(path)
        rpy, rpy_ref = self.rpy_deg(self.R), self.rpy_deg(self.R_ref)
        header = (["t_s", "x_m", "y_m", "z_m", "x_ref_m", "y_ref_m", "z_ref_m", "vx_ref_m_s", "vy_ref_m_s",
                   "vz_ref_m_s", "ax_ref_m_s2", "ay_ref_m_s2", "az_ref_m_s2", "roll_deg", "pitch_deg",
                   "yaw_deg", "roll_ref_deg", "pitch_ref_deg", "yaw_ref_deg", "p_rad_s", "q_rad_s", "r_rad_s",
                   "p_cmd_rad_s", "q_cmd_rad_s", "r_cmd_rad_s", "f1_n", "f2_n", "theta1_rad", "theta2_rad",
                   "delta1_rad", "delta2_rad", "ua_weight", "saturated"])
        cols = np.column_stack([self.t, self.p, self.p_ref, self.v_ref, self.a_ref, rpy, rpy_ref, self.omega,
                                self.omega_cmd, self.u, self.ua_weight, self.saturated])
        with path.open("w", newline="") as fh:
            w = csv.writer(fh)
            w.writerow(header)
            for row in cols[::every]:
                w.writerow([f"{x:.6g}" for x in row])
        return path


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


# Column groups of the log: one flat row of doubles per control tick (`TrackingLog`'s array fields).
_COLUMNS = (("t", 1), ("p", 3), ("R", 9), ("omega", 3), ("p_ref", 3), ("v_ref", 3), ("a_ref", 3),
            ("R_ref", 9), ("omega_cmd", 3), ("u_cmd", 6), ("u", 6), ("ua_weight", 1), ("saturated", 1),
            ("extra", 1))
_NAN_OUT = (math.nan,) * 18  # R_ref, omega_cmd, u_cmd while disarmed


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


def pack_tick(rows: PackedRows, i: int, t: float, sim: Simulation, ref: Any, out: Any, x: float = 0.0) -> None:
    """Row `i` of a flight log (`fly`'s columns): the control tick just stepped, at flight time `t`."""
    st, act = sim.last_state, sim.actuators
    if st is None:
        raise RuntimeError("Simulation.step kept no state")
    pack, buf, off = rows.pack, rows.buffer, i * rows.row_size
    if out is not None:
        alloc = out.allocation
        pack(buf, off, t, *st.position, *st.R, *st.omega_body, *ref.position, *ref.velocity,
             *ref.acceleration, *out.reference_attitude, *out.rate_setpoint, *alloc.u, *act.state,
             out.ua_weight, 1.0 if alloc.saturated else 0.0, x)
    else:
        pack(buf, off, t, *st.position, *st.R, *st.omega_body, *ref.position, *ref.velocity,
             *ref.acceleration, *_NAN_OUT, *act.state, 0.0, 0.0, x)


def log_rows(duration_s: float, control_dt: float) -> PackedRows:
    """The empty buffer of a flight log `duration_s` long (one row per control tick)."""
    return PackedRows(_COLUMNS, int(round(duration_s / control_dt)))


def log_of(rows: PackedRows, n: int | None = None) -> TrackingLog:
    """The `TrackingLog` of the first `n` rows (all by default) of a buffer filled by `pack_tick`."""
    columns: dict[str, Any] = {k: v[:n] for k, v in rows.columns().items()}  # one array per field
    return TrackingLog(**columns)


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


def power_metrics(t_s: np.ndarray, u: np.ndarray, plant: AirframeParams) -> tuple[np.ndarray, dict[str, float]]:
    """Electrical power per sample of a flight (rotors, servos, avionics) and its mean, energy and the
    battery's state of charge at the end (from a full pack)."""
    r = plant.rotors
    power = flight_power_w(t_s, u, r.radius_m, r.air_density_kg_m3, plant.power)
    soc = flight_soc(t_s, power, plant.power)
    return power, {"mean_power_w": float(np.mean(power)) if len(power) else math.nan,
                   "energy_wh": energy_j(t_s, power) / 3600.0,
                   "battery_soc_end": float(soc[-1]) if len(soc) else 1.0}


def with_power(log: TrackingLog, plant: AirframeParams) -> TrackingLog:
    """`log` with its power per row and power figures filled in (kept out of `fly`: the battery's state
    of charge is integrated row by row, which the flight's speed figures must not count)."""
    log.power_w, log.power = power_metrics(log.t, log.u, plant)
    return log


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


def rmse(err: np.ndarray) -> float:
    """sqrt(mean ‖e‖²) over the samples (rows)."""
    if len(err) == 0:
        return math.nan
    e = err.reshape(len(err), -1)
    return float(np.sqrt(np.mean(np.sum(e * e, axis=1))))
