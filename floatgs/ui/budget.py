"""What one connection may cost the server: a message budget per websocket and a cap on watchers.

Every message a browser sends is decoded and checked on viser's one event loop, the loop that also
carries the pilot's Land and Emergency stop. A watch-only socket sending thousands of refused updates
a second made the pilot's presses take over a second, and every watcher costs the server a copy of
every frame. So:
- each websocket spends from two token buckets, one of messages and one of bytes, refilled at a
  steady rate up to a burst (a browser sends well under the rate: sliders at most 20 changes a second,
  camera poses at the page's frame rate; an upload of the largest log fits in the byte burst). A
  socket that overdraws either is closed with code 1008 and a reason saying which budget it exceeded
  (the reason is all its client needs);
- at most `MAX_WATCHERS` watch-only sockets are open at once, and they join at most
  `WATCHER_JOINS_PER_S` a second after a first `MAX_WATCHERS` (viser sends each new socket the whole
  UI: a flooder reconnecting as soon as its budget closes it made the server do that 2-3 times a
  second): the next one's handshake is answered 503 with the reason (its text the body), before
  viser sees it.
The pilot link is not capped: whoever holds its token can fly the drone anyway.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

from websockets.asyncio.server import ServerConnection
from websockets.typing import Data

from floatgs.replay.limits import MAX_LOG_BYTES

MESSAGES_PER_S = 200.0
MESSAGE_BURST = 200.0  # more than the parts of the largest upload (128) with the camera's poses
BYTES_PER_S = 4.0 * 2**20
BYTE_BURST = float(MAX_LOG_BYTES + 4 * 2**20)  # an upload of the largest log that may be replayed
MAX_WATCHERS = 8
WATCHER_JOINS_PER_S = 0.5  # new watch-only links (each is sent the whole UI): a burst of MAX_WATCHERS
DROP_CLOSE_TIMEOUT_S = 0.5
CLOSE_POLICY = 1008  # websocket close codes: policy violation,
CLOSE_TRY_LATER = 1013  # and try again later
OVER_MESSAGES = f"floatgs: over the message budget ({MESSAGES_PER_S:.0f} messages/s); closed"
OVER_BYTES = f"floatgs: over the byte budget ({BYTES_PER_S / 2**20:.0f} MiB/s); closed"
TOO_MANY_WATCHERS = f"floatgs: {MAX_WATCHERS} watch-only links are open already (the most there may be)"
WATCHERS_TOO_FAST = f"floatgs: watch-only links join at most {WATCHER_JOINS_PER_S:g} a second; try again"


class TokenBucket:
    """`rate_per_s` tokens a second, at most `burst` held; `spend` takes some if there are enough."""

    def __init__(self, rate_per_s: float, burst: float, clock: Callable[[], float] = time.monotonic) -> None:
        self.rate_per_s, self.burst, self._clock = rate_per_s, burst, clock
        self._tokens, self._t = burst, clock()

    def spend(self, amount: float) -> bool:
        now = self._clock()
        self._tokens = min(self.burst, self._tokens + (now - self._t) * self.rate_per_s)
        self._t = now
        if amount > self._tokens:
            return False
        self._tokens -= amount
        return True


class MessageBudget:
    """The two buckets of one connection; `charge` says which one a message overdrew ("" if none)."""

    def __init__(self, clock: Callable[[], float] = time.monotonic) -> None:
        self.messages = TokenBucket(MESSAGES_PER_S, MESSAGE_BURST, clock)
        self.bytes = TokenBucket(BYTES_PER_S, BYTE_BURST, clock)

    def charge(self, size_bytes: int) -> str:
        if not self.messages.spend(1.0):
            return OVER_MESSAGES
        if not self.bytes.spend(float(size_bytes)):
            return OVER_BYTES
        return ""


class BudgetedConnection(ServerConnection):
    """A websocket whose every received message is charged to its `MessageBudget`; overdrawn, it
    is closed with the reason, and its reader sees the connection closed."""

    dropped_for: str = ""  # why this connection was closed by its budget ("" if it was not)

    def __init__(self, *args: Any, **kwargs: Any) -> None:
        super().__init__(*args, **kwargs)
        self.budget = MessageBudget()

    async def recv(self, decode: bool | None = None) -> Data:  # type: ignore[override]  # one for both overloads
        while True:
            data = await super().recv(decode)  # raises ConnectionClosed once closed: viser's reader ends
            if self.dropped_for:
                continue  # closing: what it had queued is dropped unread, never handed on
            why = self.budget.charge(len(data))
            if not why:
                return data
            self.dropped_for = why
            # Its data still queued ahead of its reply to the close would hold the closing handshake for
            # websockets' 10 s: a dropped client gets a short one, then its TCP connection is cut.
            self.close_timeout = DROP_CLOSE_TIMEOUT_S
            await self.close(CLOSE_POLICY, why)
