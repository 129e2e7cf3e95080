"""A short soak (2 minutes, 3 watchers): a test of bounded memory and of a pilot loop that keeps
working, not of timing (speed belongs to `floatgs bench --soak`)."""

from __future__ import annotations

import math

from floatgs.ui.soak import rtf_windows, soak_bench


def test_rtf_windows_leave_out_a_restarted_clock():
    samples = [(0.5 * i, 0.5 * i) for i in range(41)]  # 20 s at real time
    samples += [(20.5 + 0.5 * i, 0.5 * i) for i in range(21)]  # a new vehicle: its clock starts at 0
    rtfs = rtf_windows(samples)
    assert len(rtfs) == 3 and all(abs(r - 1.0) < 1e-9 for r in rtfs)
    assert rtf_windows([(0.5 * i, 0.25 * i) for i in range(41)]) == [0.5, 0.5]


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
