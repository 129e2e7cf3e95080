"""Commands to one component: COMMAND_LONG, then that component's COMMAND_ACK for that command, with a
timeout and retries (incrementing `confirmation`), then the change seen in its telemetry. One command
is in flight at a time; the caller's thread waits, the I/O thread hands the ACK over (`on_ack`)."""

from __future__ import annotations

import collections
import threading
import time
from typing import Any

from floatgs.link.codec import Endpoint, mavlink
from floatgs.vehicle import CommandResult


class _AckWait:
    def __init__(self, command: int, component: tuple[int, int]) -> None:
        self.command, self.component = command, component
        self.event = threading.Event()
        self.result: int | None = None


class CommandSender:
    def __init__(self, timeout_s: float, retries: int) -> None:
        self.timeout_s, self.retries = timeout_s, max(1, retries)
        self._lock = threading.Lock()
        self._wait: _AckWait | None = None

    def on_ack(self, msg: Any, src: tuple[int, int]) -> None:
        """A COMMAND_ACK arrived from `src` (I/O thread)."""
        wait = self._wait
        if wait is not None and msg.command == wait.command and src == wait.component:
            wait.result = msg.result
            wait.event.set()

    def run(self, ep: Endpoint, target: tuple[int, int], command: int, params: tuple[float, ...], label: str,
            done: Any, texts: collections.deque) -> CommandResult:
        """Send, wait for the ACK, then up to 1.5 s for `done()`; a refusal carries the vehicle's own
        STATUSTEXT (from `texts`, the decoder's (time, severity, text) history) when one came with it."""
        mav = mavlink()
        with self._lock:
            p = list(params) + [0.0] * (7 - len(params))
            sent_s = time.monotonic()
            wait = _AckWait(command, target)
            self._wait = wait
            try:
                result = None
                for attempt in range(self.retries):
                    ep.send(mav.MAVLink_command_long_message(target[0], target[1], command, attempt, *p))
                    deadline = time.monotonic() + self.timeout_s
                    while time.monotonic() < deadline:
                        if wait.event.wait(max(0.0, deadline - time.monotonic())):
                            result = wait.result
                            if result == mav.MAV_RESULT_IN_PROGRESS:
                                wait.event.clear()
                                deadline = time.monotonic() + self.timeout_s
                                continue
                            break
                    if result is not None:
                        break
            finally:
                self._wait = None
            if result is None:
                return CommandResult(False, f"{label}: no COMMAND_ACK after {self.retries} tries")
            if result != mav.MAV_RESULT_ACCEPTED:
                names = mav.enums["MAV_RESULT"]
                name = names[result].name if result in names else str(result)
                return CommandResult(False, f"{label}: {name.removeprefix('MAV_RESULT_')}"
                                     + _reason_since(texts, sent_s))
            deadline = time.monotonic() + 1.5  # the vehicle reports the change in its next heartbeat
            while not done() and time.monotonic() < deadline:
                time.sleep(0.01)
            return CommandResult(True, f"{label}: accepted" + ("" if done() else " (not yet reported)"))


def _reason_since(texts: collections.deque, sent_s: float) -> str:
    """The vehicle's own words for a refusal: STATUSTEXT that arrived since the command was sent (or
    just after its ACK); `texts` holds (monotonic time, severity, text)."""
    deadline = time.monotonic() + 0.3
    while not any(t >= sent_s for t, _, _ in list(texts)) and time.monotonic() < deadline:
        time.sleep(0.02)
    new = [text for t, _, text in list(texts) if t >= sent_s]
    return f" — vehicle says: {new[-1]}" if new else ""
