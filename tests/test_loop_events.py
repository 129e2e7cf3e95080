"""viser's message events are set on their own loop only: the render thread pushing while browsers
watch never iterates (or completes) an asyncio waiter off the loop thread, and many scene switches
with watchers connected show no "View error"."""

from __future__ import annotations

import asyncio
import collections
import threading

import pytest
from ui_support import running_station, wait_until

from floatgs.ui.loop_events import LoopBoundEvent
from floatgs.ui.wsclient import ViserClient


class WatchedWaiters(collections.deque):
    """An Event's waiters that note the thread of every iteration (what `Event.set` does)."""

    def __init__(self, items, threads: set[int]) -> None:
        super().__init__(items)
        self.threads = threads

    def __iter__(self):
        self.threads.add(threading.get_ident())
        return super().__iter__()


@pytest.fixture
def station(tmp_path):
    with running_station(tmp_path) as st:
        yield st


def _watch_events(station) -> tuple[set[int], int]:
    """Instrument every buffer's message event (on the loop thread); (iterating threads, loop thread)."""
    websock = station.server._websock_server
    loop = websock._background_event_loop
    threads: set[int] = set()
    done = threading.Event()
    loop_thread: list[int] = []

    def install() -> None:
        loop_thread.append(threading.get_ident())
        buffers = [websock._broadcast_buffer] + [s.message_buffer for s in websock._client_state_from_id.values()]
        for buffer in buffers:
            ev = buffer.message_event
            ev._waiters = WatchedWaiters(ev._waiters, threads)
        done.set()

    loop.call_soon_threadsafe(install)
    assert done.wait(10.0)
    return threads, loop_thread[0]


def test_every_buffer_is_woken_on_the_loop_thread_only(station):
    watchers = [ViserClient(station.watch_url) for _ in range(3)]
    try:
        for w in watchers:
            w.wait_for("Arming")
        websock = station.server._websock_server
        buffers = [websock._broadcast_buffer] + [s.message_buffer for s in websock._client_state_from_id.values()]
        assert len(buffers) == 4 and all(isinstance(b.message_event, LoopBoundEvent) for b in buffers)
        threads, loop_thread = _watch_events(station)
        f0 = [w.frames for w in watchers]
        wait_until(lambda: all(w.frames > f + 30 for w, f in zip(watchers, f0, strict=True)),
                   what="frames to every watcher")  # the render thread pushed all the while
        assert threads == {loop_thread}
    finally:
        for w in watchers:
            w.close()


def test_an_event_set_off_its_loop_is_left_to_the_loop():
    loop = asyncio.new_event_loop()
    try:
        ev = LoopBoundEvent(loop)
        ev.set()  # from this thread, which runs no loop
        assert not ev.is_set()

        async def on_loop() -> bool:
            ev.set()
            return ev.is_set()

        assert loop.run_until_complete(on_loop())
    finally:
        loop.close()


def test_many_scene_switches_with_watchers_show_no_view_error(station):
    pilot = ViserClient(station.url)
    watchers = [ViserClient(station.watch_url) for _ in range(4)]
    try:
        pilot.wait_for("Arming")
        for w in watchers:
            w.wait_for("Arming")
        for i in range(12):
            scene = ("gap", "empty", "watering")[i % 3]
            station.switch_scene(scene)
            wait_until(lambda s=scene: station.scene_name == s, what=f"scene {scene}")
            frames = station.stats["frames"]
            wait_until(lambda f=frames: station.stats["frames"] > f + 5, what="frames in the new scene")
        f0 = [w.frames for w in watchers]
        wait_until(lambda: all(w.frames > f + 10 for w, f in zip(watchers, f0, strict=True)),
                   what="every watcher served after the switches")
        assert station.stats["render_errors"] == 0
        assert not pilot.notified("View error") and not any(w.notified("View error") for w in watchers)
    finally:
        for c in (pilot, *watchers):
            c.close()
