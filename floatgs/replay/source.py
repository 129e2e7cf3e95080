"""A flown log as a vehicle the UI can show: `ReplayVehicle`, with play / pause / speed / seek.

It has no link and no loop: `state()` is the log's row at the replay clock (wall time × speed since the
last play / seek), so nothing runs while nobody looks. Every command is refused — a replay never arms
anything and never sends a byte — with a message saying so.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import replace
from pathlib import Path
from typing import Protocol, runtime_checkable

from floatgs.replay.flightlog import FlightLog
from floatgs.replay.limits import MAX_LOG_BYTES
from floatgs.vehicle import CommandResult, Setpoint, VehicleState, checked_setpoint

SPEEDS = (0.25, 0.5, 1.0, 2.0, 4.0, 8.0)
REFUSED = "this is a replay of a log: nothing is sent to any vehicle"


@runtime_checkable
class LogPlayback(Protocol):
    """A source that plays a recorded flight back (no vehicle behind it)."""

    log: FlightLog

    @property
    def time_s(self) -> float: ...

    @property
    def playing(self) -> bool: ...

    def play(self) -> None: ...

    def pause(self) -> None: ...

    def seek(self, t_s: float) -> None: ...

    def set_speed(self, speed: float) -> None: ...


def check_log_file(path: str | Path) -> Path:
    """`path` if it may be replayed (a .tlog or .csv file of at most `MAX_LOG_BYTES`), judged from its
    name and size alone (nothing of it is read); else a ValueError / FileNotFoundError naming it."""
    path = Path(path)
    suffix = path.suffix.lower()
    if suffix not in (".tlog", ".csv"):
        raise ValueError(f"{path.name}: cannot replay a {suffix or 'suffix-less'} file (a .tlog or a recording .csv)")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    size = path.stat().st_size
    if size > MAX_LOG_BYTES:
        raise ValueError(f"{path.name}: {size / 2**20:.0f} MiB; logs of at most {MAX_LOG_BYTES // 2**20} MiB "
                         "are replayed (the rows are held in memory)")
    return path


def read_log(path: str | Path) -> FlightLog:
    """A `.tlog` or a recording `.csv` by its suffix (`check_log_file` first); ValueError naming the
    file otherwise."""
    from floatgs.replay.csvlog import read_csv
    from floatgs.replay.tlog_reader import read_tlog

    path = check_log_file(path)
    return read_tlog(path) if path.suffix.lower() == ".tlog" else read_csv(path)


class ReplayVehicle:
    """Implements `floatgs.vehicle.Vehicle` (refusing every command) and `LogPlayback`."""

    def __init__(self, log: FlightLog, speed: float = 1.0, clock: Callable[[], float] = time.monotonic) -> None:
        self.log = log
        self._clock = clock
        self._lock = threading.Lock()
        self._t0 = 0.0  # replay time at the last play / seek
        self._wall0 = clock()
        self._playing = False
        self._speed = 1.0
        self.set_speed(speed)
        self._shown: tuple[int, bool, float, VehicleState] | None = None

    # -- playback ------------------------------------------------------------------------------------
    @property
    def time_s(self) -> float:
        with self._lock:
            return self._time_locked()

    def _time_locked(self) -> float:
        t = self._t0 + (self._clock() - self._wall0) * self._speed if self._playing else self._t0
        if t >= self.log.duration_s and self._playing:  # the end: stop there
            self._playing, self._t0 = False, self.log.duration_s
        return min(max(t, 0.0), self.log.duration_s)

    @property
    def playing(self) -> bool:
        with self._lock:
            self._time_locked()
            return self._playing

    @property
    def speed(self) -> float:
        return self._speed

    def play(self) -> None:
        with self._lock:
            t = self._time_locked()
            self._t0 = 0.0 if t >= self.log.duration_s else t  # play at the end starts over
            self._wall0, self._playing = self._clock(), True

    def pause(self) -> None:
        with self._lock:
            self._t0, self._playing = self._time_locked(), False

    def set_paused(self, paused: bool) -> CommandResult:
        """`floatgs.vehicle.Pausable`: the UI's Pause / Resume pause and play the replay."""
        self.pause() if paused else self.play()
        return CommandResult(True, "replay paused" if paused else "replay playing")

    def seek(self, t_s: float) -> None:
        t = float(t_s)
        if t != t:
            raise ValueError(f"seek: time must be a number, got {t_s!r}")
        with self._lock:
            self._t0, self._wall0 = min(max(t, 0.0), self.log.duration_s), self._clock()

    def set_speed(self, speed: float) -> None:
        s = float(speed)
        if not 0.0 < s <= 100.0:
            raise ValueError(f"speed: must be in (0, 100], got {speed!r}")
        with self._lock:
            self._t0, self._wall0 = self._time_locked(), self._clock()
            self._speed = s

    # -- Vehicle ---------------------------------------------------------------------------------------
    def state(self) -> VehicleState:
        with self._lock:
            t = self._time_locked()
            i = self.log.index_at(t)
            playing, speed = self._playing, self._speed
            shown = self._shown
        if shown is not None and shown[:3] == (i, playing, speed):
            return shown[3]
        s = self.log.state_at_index(i)
        label = f"replay: {'playing' if playing else 'paused'}"
        s = replace(s, real_time_factor=speed if playing else 0.0,
                    status_text=f"{label}{' · ' + s.status_text if s.status_text else ''}")
        with self._lock:
            self._shown = (i, playing, speed, s)
        return s

    def arm(self) -> CommandResult:
        return CommandResult(False, REFUSED)

    def disarm(self) -> CommandResult:
        return CommandResult(False, REFUSED)

    def set_setpoint(self, setpoint: Setpoint) -> CommandResult:
        checked_setpoint(setpoint)
        return CommandResult(False, REFUSED)

    def close(self) -> None:
        self.pause()
