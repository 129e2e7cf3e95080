"""A browser that joins is sent the messages viser holds, without visiting every id ever issued.

viser 1.1.1 numbers each message its broadcast buffer takes (ids only grow) and keeps the newest
one per redundancy key, so after an hour of flying its ids run to ~2.5 million while it holds ~260
messages. A joining browser's window loop starts at id 0 and steps one id at a time to the newest,
looking each up: ~0.6 µs per id with the GIL held, about 1.5 s per browser after an hour. Five
watchers joining at once starved the simulation thread (the soak's 10-s real-time factor fell to
0.83 at 24 minutes, and the cost grew with uptime).

`replay_held_messages_only(server)` gives every buffer (the broadcast one and each browser's own) a
window loop that, when it is further behind than the buffer holds messages, visits the held ids
(in increasing order: ids are handed out as messages are inserted) instead of the range. Everything
else is viser's contract for a window generator: windows of at most `max_window_size` messages, none
taken while an atomic block is open, a browser's own echo skipped, the end-of-backlog marker after
the last message buffered when the generator was made, the per-client cursor kept for viser's
garbage sweep, and a window at most every `window_duration_sec` unless flushed.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import AsyncGenerator, Iterable
from typing import Any

import viser

from floatgs.ui import viser_shim


def _candidate_ids(buffer: Any, after_id: int, upto_id: int) -> Iterable[int]:
    """The ids that may hold a message in (after_id, upto_id]: the range when it is short, else the
    held ids (fewer to visit)."""
    if upto_id - after_id <= len(buffer.message_from_id):
        return range(after_id + 1, upto_id + 1)
    with buffer.buffer_lock:
        held = list(buffer.message_from_id)
    return [i for i in held if after_id < i <= upto_id]


def next_window(buffer: Any, client_id: int, after_id: int, upto_id: int) -> tuple[list[Any], int]:
    """The next window for `client_id` after message `after_id`, up to `upto_id`, and the last id it
    consumed (up to `upto_id` when nothing is left below it)."""
    window: list[Any] = []
    last = after_id
    for message_id in _candidate_ids(buffer, after_id, upto_id):
        if len(window) >= buffer.max_window_size or buffer.atomic_counter != 0:
            return window, last
        if buffer.persistent_messages:
            message = buffer.message_from_id.get(message_id)
        else:  # a browser's own buffer: a message is sent once
            with buffer.buffer_lock:
                message = buffer.pop_message_locked(message_id)
        last = message_id
        if message is not None and message.excluded_self_client != client_id:
            window.append(message)
    if buffer.atomic_counter == 0:
        last = max(last, upto_id)  # the ids between the held ones are empty
    return window, last


async def _window_loop(buffer: Any, client_id: int, backlog_last_id: int,
                       backlog_done_message: Any | None) -> AsyncGenerator[list[Any], None]:
    sent = -1
    marker_due = backlog_done_message is not None
    flushed = buffer.event_loop.create_task(buffer.flush_event.wait())
    buffer.generator_cursors[client_id] = sent
    try:
        while not buffer.done:
            upto = buffer.message_counter - 1
            if marker_due:
                upto = min(upto, backlog_last_id)  # the marker goes right after the backlog
            window, sent = next_window(buffer, client_id, sent, upto)
            buffer.generator_cursors[client_id] = sent
            if marker_due and sent >= backlog_last_id and buffer.atomic_counter == 0:
                marker_due = False
                window.append(backlog_done_message)
            if window:
                yield window
            else:
                await buffer.message_event.wait()
                buffer.message_event.clear()
            if not window or buffer.message_counter - 1 == sent:
                # caught up: wait out the window period unless someone flushes
                done, _ = await asyncio.wait([flushed], timeout=buffer.window_duration_sec)
                if flushed in done and not buffer.done:
                    buffer.flush_event.clear()
                    flushed = buffer.event_loop.create_task(buffer.flush_event.wait())
    finally:
        buffer.generator_cursors.pop(client_id, None)
        flushed.cancel()
        with contextlib.suppress(asyncio.CancelledError):
            await flushed


def use_held_message_windows(buffer: Any) -> None:
    """Make `buffer`'s window generators visit held ids (before anything iterates it)."""
    def window_loop(client_id: int, backlog_last_id: int, backlog_done_message: Any | None = None
                    ) -> AsyncGenerator[list[Any], None]:
        return _window_loop(buffer, client_id, backlog_last_id, backlog_done_message)

    viser_shim.replace_window_loop(buffer, window_loop)


def replay_held_messages_only(server: viser.ViserServer) -> None:
    """The broadcast buffer, and from now on every connecting browser's own, replay held ids only."""
    use_held_message_windows(viser_shim.broadcast_buffer(server))  # before the URL is out: no browser yet

    def on_connect(connection: Any) -> None:  # on the loop thread, before the browser's producers start
        use_held_message_windows(connection.get_message_buffer())

    viser_shim.on_socket_connect(server, on_connect)
