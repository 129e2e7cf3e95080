"""A short soak (2 minutes, 3 watchers): a test of bounded memory and of a pilot loop that keeps
working, not of timing (speed belongs to `floatgs bench --soak`)."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import time

from ui_support import running_station, wait_until

from floatgs.ui.soak import (
    children_cpu_s,
    rate_over,
    rss_drift_mb,
    rtf_windows,
    scenes_between,
    soak_bench,
    status_sample,
)
from floatgs.ui.wsclient import ViserClient


def test_rtf_windows_leave_out_a_restarted_clock():
    samples = [(0.5 * i, 0.5 * i) for i in range(41)]  # 20 s at real time
    samples += [(20.5 + 0.5 * i, 0.5 * i) for i in range(21)]  # a new vehicle: its clock starts at 0
    windows = rtf_windows(samples)
    assert len(windows) == 3 and all(abs(w.rtf - 1.0) < 1e-9 for w in windows)
    assert [w.rtf for w in rtf_windows([(0.5 * i, 0.25 * i) for i in range(41)])] == [0.5, 0.5]
    assert [(w.start_s, w.end_s) for w in windows[:2]] == [(0.0, 10.0), (10.0, 20.0)]


def test_a_window_carries_the_host_steal_and_the_scenes_of_its_span():
    steal = [(0.5 * i, 0.05 * i if i < 20 else 1.0 + 0.5 * (i - 20)) for i in range(41)]  # 0.1, then 1 core
    assert abs(rate_over(steal, 0.0, 10.0) - 0.1) < 1e-9
    assert abs(rate_over(steal, 10.0, 20.0) - 1.0) < 1e-9
    assert math.isnan(rate_over(steal, 30.0, 40.0))  # past the last sample: no span to rate
    scenes = [(0.0, "empty"), (5.0, "empty"), (9.0, "gap"), (14.0, "gap"), (19.0, "curtain")]
    assert scenes_between(scenes, 6.0, 12.0) == ["empty", "gap"]
    assert scenes_between(scenes, 10.0, 20.0) == ["gap", "curtain"]


def test_a_child_s_cpu_counts_while_it_runs_and_once_it_is_reaped():
    """The server's children (the cloth's process) are counted with it, alive or gone."""
    before = children_cpu_s(os.getpid())
    burn = "import time\nt = time.process_time()\nwhile time.process_time() - t < 0.4: pass\ntime.sleep(30)"
    child = subprocess.Popen([sys.executable, "-c", burn])
    try:
        deadline = time.monotonic() + 20
        while children_cpu_s(os.getpid()) - before < 0.35 and time.monotonic() < deadline:
            time.sleep(0.05)
        alive = children_cpu_s(os.getpid()) - before
        assert 0.35 <= alive < 5.0
    finally:
        child.kill()
        child.wait()
    reaped = children_cpu_s(os.getpid()) - before
    assert reaped >= alive - 0.02  # its time moved to the reaped share, none of it lost


def test_a_status_reading_is_timed_by_its_arrival_not_by_when_it_is_read(tmp_path):
    """The RTF's samples pair the simulated time with when the server sent it, not a quarter second later."""
    with running_station(tmp_path) as station:
        client = ViserClient(station.watch_url)
        try:
            assert wait_until(lambda: status_sample(client) is not None, 20)
            seen: list[tuple[float, float, float]] = []  # (first read, arrival, simulated)
            t_end = time.monotonic() + 3.0
            while time.monotonic() < t_end:
                sample = status_sample(client)
                if sample is not None and (not seen or sample[1] != seen[-1][2]):
                    seen.append((time.monotonic(), *sample))
                time.sleep(0.002)
            changes = seen[1:]  # the first was there before the loop looked
            assert len(changes) >= 6  # the line comes at 4 Hz
            assert all(0.0 <= read - arrived < 0.05 for read, arrived, _ in changes)
            assert all(b[1] > a[1] and b[2] > a[2] for a, b in zip(changes, changes[1:], strict=False))
        finally:
            client.close()


def test_rss_drift_compares_whole_tours_of_the_scenes():
    tour_s = 240.0  # each tour: the memory 60 MB higher while the heavy scene is loaded

    def rss(leak_mb_per_tour: float) -> list[tuple[float, float]]:
        return [(t, 130.0 + 60.0 * ((t % tour_s) > 0.75 * tour_s) + leak_mb_per_tour * t / tour_s)
                for t in (0.5 * i for i in range(int(7.9 * tour_s / 0.5)))]

    ends = [tour_s * (k + 1) for k in range(7)]
    steady = rss(0.0)  # ends inside the heavy scene: its last sample is 60 MB over its first tour's
    assert steady[-1][1] - steady[int(tour_s / 0.5)][1] == 60.0
    assert rss_drift_mb(steady, ends, steady[int(tour_s / 0.5)][1]) == 0.0
    leaking = rss(2.0)  # 2 MB a tour: 5 tours from the second to the last
    assert abs(rss_drift_mb(leaking, ends, 0.0) - 10.0) < 0.1
    assert rss_drift_mb(leaking, ends[:2], 150.0) == leaking[-1][1] - 150.0  # too few tours: end − warm


def test_short_soak_keeps_memory_bounded_and_the_pilot_flying():
    # Two pilot cycles whatever the host's speed (the soak goes on until they are flown): what is
    # checked is what happened, not how fast.
    r = soak_bench(minutes=2.0, viewers=3, min_cycles=2)
    assert r["soak_pilot_errors"] == [] and r["soak_watcher_errors"] == []
    assert r["soak_ui_error_toasts"] == 0  # no callback or render frame failed
    assert r["soak_pilot_cycles"] >= 2, r
    acts = r["soak_pilot_actions"]
    assert acts.get("scene switch", 0) >= 1 and acts.get("record on", 0) >= 2, acts
    assert acts.get("mission start", 0) >= 2, acts
    # A switch counts once the server said its new drone was ready: missions ran in two scenes.
    assert set(r["soak_missions_flown"]) >= {"empty", "gap"}, r["soak_missions_flown"]
    assert r["soak_watcher_sessions"] >= 6  # the watchers left and came back each period
    assert r["soak_ws_frames_hz_min"] > 0.0  # every watcher session was served
    assert r["soak_rss_growth_mb"] <= 50.0, r
    assert math.isfinite(r["soak_rtf_median"])
