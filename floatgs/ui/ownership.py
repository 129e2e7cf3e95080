"""Who may command the vehicle: one browser holds control, the others watch.

Pure bookkeeping (thread-safe, no viser): the UI asks `check(client_id)` before every command and
tells the user the refusal message. The first client to arrive gets control when nobody holds it;
"take control" moves it; when the holder leaves, control is released (the vehicle holds).
"""

from __future__ import annotations

import threading

from floatgs.vehicle import CommandResult


class ControlOwnership:
    """The id of the client holding control, or None."""

    def __init__(self) -> None:
        self._lock = threading.Lock()
        self._holder: int | None = None
        self._clients: list[int] = []

    @property
    def holder(self) -> int | None:
        with self._lock:
            return self._holder

    @property
    def clients(self) -> list[int]:
        with self._lock:
            return list(self._clients)

    def client_joined(self, client_id: int) -> bool:
        """Register a client; it gets control if nobody holds it. True if it did."""
        with self._lock:
            if client_id not in self._clients:
                self._clients.append(client_id)
            if self._holder is None:
                self._holder = client_id
                return True
            return False

    def client_left(self, client_id: int) -> bool:
        """Forget a client. True if it held control (now released)."""
        with self._lock:
            if client_id in self._clients:
                self._clients.remove(client_id)
            if self._holder == client_id:
                self._holder = None
                return True
            return False

    def take(self, client_id: int) -> int | None:
        """Give control to `client_id`; returns the previous holder (None if there was none)."""
        with self._lock:
            if client_id not in self._clients:
                self._clients.append(client_id)
            previous, self._holder = self._holder, client_id
            return previous if previous != client_id else None

    def release(self, client_id: int) -> bool:
        """The holder gives control up. False if `client_id` did not hold it."""
        with self._lock:
            if self._holder != client_id:
                return False
            self._holder = None
            return True

    def check(self, client_id: int | None) -> CommandResult:
        """May `client_id` command now? The refusal says who holds control."""
        with self._lock:
            holder = self._holder
        if client_id is not None and client_id == holder:
            return CommandResult(True, "")
        if holder is None:
            return CommandResult(False, "Nobody holds control: press 'Take control' first.")
        return CommandResult(False, f"Client #{holder} holds control; you are watching. "
                                    "Press 'Take control' to fly.")
