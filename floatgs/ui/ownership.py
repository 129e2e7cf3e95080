"""Who may command the vehicle: one browser holds control, the others watch.

Pure bookkeeping (thread-safe, no viser): the UI asks `check(client_id)` before every command and
tells the user the refusal message. The first pilot client to arrive gets control when nobody holds
it; a watch-only client never does. Another pilot asking for control (`request`) does not take it:
the holder is asked and may refuse; if the holder does not answer within `handover_timeout_s`
(the pilot walked away, or the browser hangs), `expire` hands control over. When the holder leaves,
control is released (the vehicle holds).
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum

from floatgs.vehicle import CommandResult

HANDOVER_TIMEOUT_S = 15.0


class Handover(Enum):
    GRANTED = "granted"  # the requester holds control now
    ASKED = "asked"  # the holder was asked; `answer` or `expire` decides
    PENDING = "pending"  # another request is already waiting for the holder
    REFUSED = "refused"  # watch-only clients never get control


@dataclass(frozen=True)
class Request:
    requester: int
    holder: int
    deadline_s: float


class ControlOwnership:
    """The id of the client holding control (or None), the clients that may fly, a pending request."""

    def __init__(self, handover_timeout_s: float = HANDOVER_TIMEOUT_S,
                 clock: Callable[[], float] = time.monotonic) -> None:
        self._lock = threading.Lock()
        self._holder: int | None = None
        self._clients: list[int] = []
        self._pilots: set[int] = set()
        self._request: Request | None = None
        self.handover_timeout_s = handover_timeout_s
        self._clock = clock

    @property
    def holder(self) -> int | None:
        with self._lock:
            return self._holder

    @property
    def clients(self) -> list[int]:
        with self._lock:
            return list(self._clients)

    @property
    def request_pending(self) -> Request | None:
        with self._lock:
            return self._request

    def may_fly(self, client_id: int) -> bool:
        with self._lock:
            return client_id in self._pilots

    def client_joined(self, client_id: int, may_fly: bool = True) -> bool:
        """Register a client; a pilot gets control if nobody holds it. True if it did."""
        with self._lock:
            if client_id not in self._clients:
                self._clients.append(client_id)
            if may_fly:
                self._pilots.add(client_id)
            if self._holder is None and may_fly:
                self._holder = client_id
                return True
            return False

    def client_left(self, client_id: int) -> bool:
        """Forget a client (and a request by or to it). True if it held control (now released)."""
        with self._lock:
            if client_id in self._clients:
                self._clients.remove(client_id)
            self._pilots.discard(client_id)
            if self._request is not None and client_id in (self._request.requester, self._request.holder):
                self._request = None
            if self._holder == client_id:
                self._holder = None
                return True
            return False

    def request(self, client_id: int) -> Handover:
        """A client asks for control: granted at once if nobody holds it (or it already does)."""
        with self._lock:
            if client_id not in self._pilots:
                return Handover.REFUSED
            if self._holder is None or self._holder == client_id:
                self._holder, self._request = client_id, None
                return Handover.GRANTED
            if self._request is not None:
                return Handover.ASKED if self._request.requester == client_id else Handover.PENDING
            self._request = Request(client_id, self._holder, self._clock() + self.handover_timeout_s)
            return Handover.ASKED

    def answer(self, holder_id: int, allow: bool) -> Request | None:
        """The holder answers the pending request; returns it (None if there was none for them)."""
        with self._lock:
            req = self._request
            if req is None or req.holder != holder_id or self._holder != holder_id:
                return None
            self._request = None
            if allow:
                self._holder = req.requester
            return req

    def expire(self) -> Request | None:
        """Hand control over if the pending request's deadline passed unanswered; returns it."""
        with self._lock:
            req = self._request
            if req is None or self._clock() < req.deadline_s:
                return None
            self._request = None
            if req.requester in self._pilots and self._holder == req.holder:
                self._holder = req.requester
                return req
            return None

    def take(self, client_id: int) -> int | None:
        """Give control to `client_id` unconditionally; returns the previous holder (None if none)."""
        with self._lock:
            if client_id not in self._clients:
                self._clients.append(client_id)
            previous, self._holder, self._request = self._holder, client_id, None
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
            watcher = client_id in self._clients and client_id not in self._pilots
        if client_id is not None and client_id == holder:
            return CommandResult(True, "")
        if watcher:
            return CommandResult(False, "This is a watch-only link: it cannot command the vehicle.")
        if holder is None:
            return CommandResult(False, "Nobody holds control: press 'Take control' first.")
        return CommandResult(False, f"Client #{holder} holds control; you are watching. "
                                    "Press 'Take control' to ask for it.")
