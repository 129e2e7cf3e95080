"""Telemetry logs (.tlog): the format MAVProxy, pymavlink's mavlogdump and QGroundControl read.

Each record is an 8-byte big-endian UNIX time in microseconds followed by one raw MAVLink packet.
A log is never in the way of flying: a file that cannot be opened or written (read-only folder, full
disk, file-size limit) stops the log with a warning (`error`), never the link that writes to it.
"""

from __future__ import annotations

import logging
import os
import signal
import struct
import threading
import time
from pathlib import Path
from typing import BinaryIO

_USEC = struct.Struct(">Q")
log = logging.getLogger("floatgs.link")
if hasattr(signal, "SIGXFSZ"):  # past a file-size limit a write must fail (EFBIG), not kill the process
    try:
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
    except ValueError:  # not the main thread: whoever set up the process decides
        pass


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


def open_session(directory: str | Path | None) -> tuple[str | None, str]:
    """(path of a new session log, '') — or (None, why not) when the folder cannot hold one."""
    if directory is None:
        return None, ""
    try:
        path = session_path(directory)
        with open(path, "ab"):
            pass
        return str(path), ""
    except OSError as exc:
        why = f"tlog disabled: cannot write in {directory}: {exc.strerror or exc}"
        log.warning(why)
        return None, why


class TlogWriter:
    """Appends timestamped packets; safe to call from several threads; never raises after opening.

    Opening raises OSError (the caller decides); a failing write or flush closes the log and sets
    `error` (logged once as a warning): the packets are sent all the same.
    """

    FLUSH_EVERY_S = 0.5  # at most the last half second of packets is lost if the process is killed

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self._fh: BinaryIO | None = open(self.path, "ab")  # noqa: SIM115 - held open for the session
        self._lock = threading.Lock()
        self._last_flush = time.monotonic()
        self.records = 0
        self.error = ""

    def write(self, packet: bytes, unix_time_s: float | None = None) -> None:
        usec = int((time.time() if unix_time_s is None else unix_time_s) * 1e6) & ~3
        with self._lock:
            if self._fh is None:
                return
            try:
                self._fh.write(_USEC.pack(usec) + bytes(packet))
                self.records += 1
                now = time.monotonic()
                if now - self._last_flush >= self.FLUSH_EVERY_S:
                    self._fh.flush()
                    self._last_flush = now
            except (OSError, ValueError) as exc:
                self._fail(exc)

    def _fail(self, exc: Exception) -> None:
        self.error = f"tlog {self.path} stopped: {getattr(exc, 'strerror', None) or exc}"
        log.warning(self.error)
        fh, self._fh = self._fh, None
        if fh is None:
            return
        try:
            fh.close()
        except (OSError, ValueError):
            pass

    def close(self) -> None:
        with self._lock:
            if self._fh is not None:
                try:
                    self._fh.flush()
                    os.fsync(self._fh.fileno())
                    self._fh.close()
                except (OSError, ValueError) as exc:
                    self._fail(exc)
                self._fh = None
