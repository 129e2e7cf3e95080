"""viser's message buffers woken on their own event loop only.

viser 1.1.1's `AsyncMessageBuffer.push` — called from whichever thread updates a handle: our render
thread, viser's callback pool — calls `message_event.set()` directly, then again through
`loop.call_soon_threadsafe` (or `atomic_end` does). `asyncio.Event.set` iterates the event's waiters
(a `collections.deque`) and completes their futures; asyncio objects are not thread-safe, and
meanwhile the loop thread removes the waiters of the producers it has just woken (one per browser on
the broadcast buffer). The render thread then died mid-frame with "deque mutated during iteration"
(the "View error" toast), and a future was completed off its loop.

`bind_events_to_loop(server)` gives every buffer (the broadcast one and each browser's own) an
`asyncio.Event` whose `set` from another thread does nothing: the loop-side `set` that viser
schedules right after (or at the end of an atomic block) wakes the producers, on the loop thread.
The swap is made on the loop thread as a browser connects, before its producers start waiting.
"""

from __future__ import annotations

import asyncio
from typing import Any

import viser

from floatgs.ui import viser_shim


class LoopBoundEvent(asyncio.Event):
    """An `asyncio.Event` that only its own loop sets; `set()` from any other thread is a no-op (the
    caller must also schedule `set` on the loop, as viser's buffer does)."""

    def __init__(self, loop: asyncio.AbstractEventLoop) -> None:
        super().__init__()
        self.home_loop = loop

    def set(self) -> None:
        if asyncio._get_running_loop() is self.home_loop:
            super().set()


def _bind(buffer: Any, loop: asyncio.AbstractEventLoop) -> None:
    """Give `buffer` a `LoopBoundEvent` for its message event, keeping the flag (on the loop thread,
    before anything waits on it)."""
    old = buffer.message_event
    if isinstance(old, LoopBoundEvent):
        return
    new = LoopBoundEvent(loop)
    if old.is_set():
        new.set()
    buffer.message_event = new


def bind_events_to_loop(server: viser.ViserServer) -> None:
    """From now on, every connecting browser's buffer (and, at the first one, the broadcast buffer:
    nothing waits on it before a browser's producers start) has a `LoopBoundEvent`."""
    def on_connect(connection: Any) -> None:  # runs on the loop thread, before the producers start
        loop = asyncio.get_running_loop()
        _bind(viser_shim.broadcast_buffer(server), loop)
        _bind(connection.get_message_buffer(), loop)

    viser_shim.on_socket_connect(server, on_connect)
