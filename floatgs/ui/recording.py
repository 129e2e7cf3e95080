"""Record a run (state, reference, actuators) from vehicle snapshots, streamed to a CSV file on disk.

The file is written while recording (format: `floatgs.replay.csvlog`): rows are collected and
written in whole lines at least every `FLUSH_EVERY_S` with one unbuffered `write` each, so a kill
-9 of the server loses at most the last `FLUSH_EVERY_S` (the operating system keeps what was
written). Nothing grows in memory with the recording's length; `csv_bytes()` reads the file back.
A write that fails (disk full, directory gone) stops the recording and says so in `error`.
"""

from __future__ import annotations

import os
import threading
import time
from pathlib import Path

from floatgs.replay.csvlog import CSV_COLUMNS, csv_line, header_line
from floatgs.vehicle import VehicleState

__all__ = ["CSV_COLUMNS", "FLUSH_EVERY_S", "Recorder", "recording_path"]

FLUSH_EVERY_S = 0.5
MAX_ROWS = 1_000_000  # ~5.5 h at 50 Hz, ~300 MB of CSV: then the recording stops and says so


def recording_path(directory: str | Path, label: str) -> Path:
    """A new file `DIR/floatgs_LABEL_YYYYmmdd_HHMMSS[_N].csv` (the directory is created)."""
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    safe = "".join(c if c.isalnum() or c in "-_" else "-" for c in label) or "run"
    stem = f"floatgs_{safe}_{time.strftime('%Y%m%d_%H%M%S')}"
    path, n = d / f"{stem}.csv", 2
    while path.exists():
        path, n = d / f"{stem}_{n}.csv", n + 1
    return path


class Recorder:
    """Streams distinct snapshots to a CSV file while recording (thread-safe)."""

    def __init__(self, directory: str | Path = "recordings", max_rows: int = MAX_ROWS,
                 flush_every_s: float = FLUSH_EVERY_S) -> None:
        self.directory = Path(directory)
        self.max_rows = max_rows
        self.flush_every_s = flush_every_s
        self._lock = threading.Lock()
        self._fd: int | None = None
        self._pending: list[str] = []
        self._last_flush = 0.0
        self._last_t: float | None = None
        self._rows = 0
        self._t0: float | None = None
        self._t1: float | None = None
        self.path: Path | None = None
        self.recording = False
        self.error = ""

    def start(self, label: str = "run") -> Path:
        """Open a new file (closing any open one) and start recording into it."""
        with self._lock:
            self._close_locked()
            path = recording_path(self.directory, label)
            self._fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o644)
            self.path, self.error = path, ""
            self._pending, self._rows, self._last_t, self._t0, self._t1 = [header_line()], 0, None, None, None
            self._flush_locked(time.monotonic())
            self.recording = True
            return path

    def stop(self, reason: str = "") -> Path | None:
        """Stop and close the file (all rows on disk); `reason`, if given, is kept in `error`."""
        with self._lock:
            self._close_locked()
            if reason:
                self.error = reason
            return self.path

    def __len__(self) -> int:
        return self._rows

    @property
    def duration_s(self) -> float:
        with self._lock:
            return self._t1 - self._t0 if self._t0 is not None and self._t1 is not None else 0.0

    def add(self, state: VehicleState) -> bool:
        """Append a snapshot if recording and it is new; True if it was added. Called by the render
        loop at its full rate (not the view's, which may slow down): it also writes out what is pending
        once `flush_every_s` has passed."""
        if not self.recording:
            return False
        with self._lock:
            if not self.recording:
                return False
            added = False
            if state.time_s != self._last_t:
                if self._rows >= self.max_rows:
                    self._close_locked()
                    self.error = f"stopped at {self.max_rows} samples (the longest recording)"
                    return False
                self._pending.append(csv_line(state))
                self._rows += 1
                self._last_t = state.time_s
                self._t0 = state.time_s if self._t0 is None else self._t0
                self._t1 = state.time_s
                added = True
            now = time.monotonic()
            if now - self._last_flush >= self.flush_every_s:
                self._flush_locked(now)
            return added

    def csv_bytes(self) -> bytes:
        """The last recording's file, as written so far."""
        with self._lock:
            if self._fd is not None:
                self._flush_locked(time.monotonic())
            path = self.path
        if path is None:
            return header_line().encode()
        return path.read_bytes()

    # -- under the lock ------------------------------------------------------------------------------
    def _flush_locked(self, now: float) -> None:
        self._last_flush = now
        if not self._pending or self._fd is None:
            return
        data = "".join(self._pending).encode()
        self._pending = []
        try:
            view = memoryview(data)
            while view:
                view = view[os.write(self._fd, view):]
        except OSError as exc:
            self.error = f"writing {self.path.name if self.path else 'the recording'} failed: {exc.strerror or exc}"
            self._close_locked(flush=False)

    def _close_locked(self, flush: bool = True) -> None:
        self.recording = False
        if self._fd is None:
            return
        if flush:
            self._flush_locked(time.monotonic())
        fd, self._fd = self._fd, None
        if fd is not None:
            try:
                os.close(fd)
            except OSError:
                pass
