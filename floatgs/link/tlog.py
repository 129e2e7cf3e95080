"""Telemetry logs (.tlog): the format MAVProxy, pymavlink's mavlogdump and QGroundControl read.

Each record is an 8-byte big-endian UNIX time in microseconds followed by one raw MAVLink packet.
"""

from __future__ import annotations

import os
import struct
import threading
import time
from pathlib import Path

_USEC = struct.Struct(">Q")


def session_path(directory: str | Path, prefix: str = "floatgs") -> Path:
    """A new, unused file name `DIR/PREFIX-YYYYmmdd-HHMMSS[-N].tlog` (the directory is created)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    stem = f"{prefix}-{time.strftime('%Y%m%d-%H%M%S')}"
    path = d / f"{stem}.tlog"
    n = 2
    while path.exists():
        path = d / f"{stem}-{n}.tlog"
        n += 1
    return path


class TlogWriter:
    """Appends timestamped packets; safe to call from several threads."""

    FLUSH_EVERY_S = 0.5  # at most the last half second of packets is lost if the process is killed

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._fh = open(self.path, "ab")  # noqa: SIM115 - held open for the session
        self._lock = threading.Lock()
        self._last_flush = time.monotonic()
        self.records = 0

    def write(self, packet: bytes, unix_time_s: float | None = None) -> None:
        usec = int((time.time() if unix_time_s is None else unix_time_s) * 1e6) & ~3
        with self._lock:
            if self._fh is None:
                return
            self._fh.write(_USEC.pack(usec) + bytes(packet))
            self.records += 1
            now = time.monotonic()
            if now - self._last_flush >= self.FLUSH_EVERY_S:
                self._fh.flush()
                self._last_flush = now

    def close(self) -> None:
        with self._lock:
            if self._fh is not None:
                self._fh.flush()
                os.fsync(self._fh.fileno())
                self._fh.close()
                self._fh = None
