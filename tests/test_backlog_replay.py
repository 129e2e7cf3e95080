"""A joining browser's backlog: the same windows as viser's own window loop, without visiting every id
ever issued (viser 1.1.1 walks them all, ~0.6 µs each with the GIL held, so a join's cost grew with the
server's uptime)."""

from __future__ import annotations

import asyncio

from ui_support import running_station, wait_until
from viser._messages import SetPositionMessage, SetSceneNodeVisibilityMessage

from floatgs.ui.backlog_replay import next_window, use_held_message_windows
from floatgs.ui.soak import status_time_s
from floatgs.ui.viser_shim import new_message_buffer
from floatgs.ui.wsclient import ViserClient


class CountingDict(dict):
    """A buffer's message table that counts lookups by id."""

    lookups = 0

    def get(self, key, default=None):
        CountingDict.lookups += 1
        return super().get(key, default)


def _fill(buffer, nodes: int, updates: int) -> None:
    """`nodes` scene nodes moved `updates` times each (viser keeps the newest pose of each), with an
    echo of client 7's own change and a visibility message per node."""
    for n in range(nodes):
        buffer.push(SetSceneNodeVisibilityMessage(f"/n{n}", True))
    for u in range(updates):
        for n in range(nodes):
            buffer.push(SetPositionMessage(f"/n{n}", (float(u), float(n), 0.0)))
    echo = SetPositionMessage("/echo", (1.0, 2.0, 3.0))
    echo.excluded_self_client = 7
    buffer.push(echo)


def _drain(buffer, client_id: int, marker, *, between=None) -> list[list]:
    """Every window the generator yields until it has nothing left to send (`between` runs once,
    after the first window)."""
    async def run() -> list[list]:
        gen = buffer.window_generator(client_id, backlog_done_message=marker)
        windows = []
        try:
            while True:
                try:
                    windows.append([_key(m) for m in await asyncio.wait_for(gen.__anext__(), 0.2)])
                except TimeoutError:
                    return windows
                if between is not None and len(windows) == 1:
                    between(buffer)
        finally:
            await gen.aclose()
    return buffer.event_loop.run_until_complete(run())


def _key(message) -> tuple:
    return (type(message).__name__, getattr(message, "name", None), getattr(message, "position", None))


def _both(persistent: bool, client_id: int, *, nodes=100, updates=30, between=None) -> tuple[list, list]:
    """The windows viser's loop and ours yield from identically filled buffers."""
    out = []
    for ours in (False, True):
        loop = asyncio.new_event_loop()
        try:
            buffer = new_message_buffer(loop, persistent)
            if ours:
                use_held_message_windows(buffer)
            _fill(buffer, nodes, updates)
            out.append(_drain(buffer, client_id, SetPositionMessage("/backlog-done", (0.0, 0.0, 0.0)),
                              between=between))
        finally:
            loop.close()
    return out[0], out[1]


def test_the_backlog_comes_in_the_same_windows_as_from_viser():
    for persistent in (True, False):
        for client_id in (3, 7):  # 7 sent the echo: it is skipped for 7 alone
            viser_windows, our_windows = _both(persistent, client_id)
            assert our_windows == viser_windows
            sent = [m for w in our_windows for m in w]
            assert len(our_windows) > 1 and all(len(w) <= 128 for w in our_windows)
            assert sent[-1][1] == "/backlog-done"
            assert ("SetPositionMessage", "/echo", (1.0, 2.0, 3.0)) in sent or client_id == 7


def test_messages_pushed_during_the_backlog_and_in_an_atomic_block_match_viser():
    def push_more(buffer):
        buffer.push(SetPositionMessage("/late", (9.0, 9.0, 9.0)))
        buffer.atomic_start()  # nothing goes out while a block is open ...
        buffer.push(SetPositionMessage("/n1", (5.0, 5.0, 5.0)))
        buffer.event_loop.call_later(0.05, buffer.atomic_end)  # ... and all of it once it closes

    viser_windows, our_windows = _both(True, 3, between=push_more)
    assert our_windows == viser_windows
    sent = [m for w in our_windows for m in w]
    assert sent.index(("SetPositionMessage", "/late", (9.0, 9.0, 9.0))) > \
        sent.index(("SetPositionMessage", "/backlog-done", (0.0, 0.0, 0.0)))


def test_a_join_visits_the_held_messages_not_every_id_ever_issued():
    loop = asyncio.new_event_loop()
    try:
        buffer = new_message_buffer(loop, True)
        buffer.message_from_id = CountingDict()
        use_held_message_windows(buffer)
        _fill(buffer, nodes=50, updates=2000)  # 100 000 ids issued, 101 held
        assert buffer.message_counter > 100_000 and len(buffer.message_from_id) == 101
        CountingDict.lookups = 0
        windows = _drain(buffer, 3, None)
        assert sum(len(w) for w in windows) == 101
        assert CountingDict.lookups <= 2 * 101
    finally:
        loop.close()


def test_next_window_stops_at_the_window_size_and_at_an_open_atomic_block():
    loop = asyncio.new_event_loop()
    try:
        buffer = new_message_buffer(loop, True)
        _fill(buffer, nodes=100, updates=5)  # 201 held
        upto = buffer.message_counter - 1
        window, last = next_window(buffer, 3, -1, upto)
        assert len(window) == 128 and last < upto
        rest, last = next_window(buffer, 3, last, upto)
        assert len(rest) == 201 - 128 and last == upto
        buffer.atomic_start()
        assert next_window(buffer, 3, -1, upto) == ([], -1)
    finally:
        loop.close()


def test_a_watcher_joining_a_running_station_gets_the_page_and_live_status(tmp_path):
    """The patched loop end to end: a watcher that joins after many frames gets the panel (its
    backlog) and then the live status (the window loop keeps following the buffer)."""
    with running_station(tmp_path) as station:
        first = ViserClient(station.watch_url)
        try:
            assert wait_until(lambda: first.frames > 50, 20)
        finally:
            first.close()
        late = ViserClient(station.watch_url)
        try:
            assert wait_until(lambda: status_time_s(late) is not None, 20)
            t0 = status_time_s(late)
            assert wait_until(lambda: status_time_s(late) > t0 + 1.0, 10)
            assert late.error == ""
        finally:
            late.close()
