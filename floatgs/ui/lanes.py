"""Threads that run the UI's work in order, one kind of work each: the stop path never waits.

viser runs a plain callback in a pool of 32 threads fed in arrival order, and every command then took
the panels' command lock: a log being parsed under that lock held Land and Emergency stop back for
26.7 s, and thousands of refused callbacks from a flooding socket queued ahead of them in the pool.
So the work is split by what it may wait for:
- `Lane("ui-stop")` runs Land, Hold, Emergency stop and Disarm (from a button or a keyboard shortcut)
  and nothing else. Their callbacks are coroutines, which viser awaits on its event loop as the
  message arrives: they only enqueue here, behind other stop commands only, never behind the pool
  or the command lock. The vehicle's own loop applies them (its methods enqueue too).
- `Lane("ui-slow")` runs long work (writing an upload to disk, waiting for a log parsed in a process
  of its own: a parse on a thread here would hold the GIL) off the command lock; what it produces is
  applied under the lock in a short step at its end.
"""

from __future__ import annotations

import logging
import queue
import threading
from collections.abc import Callable

log = logging.getLogger("floatgs.ui")


class Lane:
    """One daemon thread running the jobs submitted to it, in order; a failing job is logged."""

    def __init__(self, name: str) -> None:
        self.name = name
        self._jobs: queue.SimpleQueue[Callable[[], None] | None] = queue.SimpleQueue()
        self.done = 0  # jobs finished (for tests and the bench)
        self._thread = threading.Thread(target=self._run, name=name, daemon=True)
        self._thread.start()

    def submit(self, job: Callable[[], None]) -> None:
        self._jobs.put(job)

    def _run(self) -> None:
        while (job := self._jobs.get()) is not None:
            try:
                job()
            except Exception:
                log.exception("%s: a job failed", self.name)
            finally:
                self.done += 1

    def close(self, timeout_s: float = 5.0) -> None:
        """Finish the jobs already submitted (for at most `timeout_s`), then end the thread."""
        self._jobs.put(None)
        if threading.current_thread() is not self._thread:
            self._thread.join(timeout=timeout_s)
