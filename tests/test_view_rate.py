"""The view gives way to the simulation: the render rate falls while the vehicle's loop cannot keep
real time and comes back once it can."""

from __future__ import annotations

import dataclasses
import math

import pytest
from ui_support import running_station, wait_until

from floatgs.ui.app import RENDER_HZ, RENDER_MIN_HZ
from floatgs.ui.view_rate import DECIDE_EVERY_S, RECOVER_S, ViewRate


def _feed(rate: ViewRate, rtf: float, seconds: float, t0: float = 0.0) -> float:
    t = t0
    while t < t0 + seconds:
        rate.update(t, rtf)
        t += 0.02  # the render loop asks every frame
    return t


def test_the_rate_falls_to_the_floor_at_once_when_the_simulation_lags():
    rate = ViewRate(50.0, 12.5)
    assert rate.update(0.0, 0.9) == 12.5
    assert rate.scale == pytest.approx(0.25)
    _feed(rate, 0.5, 20.0, 1.0)
    assert rate.hz == 12.5


def test_a_lag_while_climbing_back_sends_the_rate_to_the_floor_again():
    rate = ViewRate(50.0, 12.5)
    t = _feed(rate, 1.0, 20.0, _feed(rate, 0.5, 2.0))
    assert 12.5 < rate.hz
    assert rate.update(t + DECIDE_EVERY_S, 0.97) == 12.5


def test_the_rate_comes_back_only_after_a_steady_real_time():
    rate = ViewRate(50.0, 12.5)
    t = _feed(rate, 0.5, 10.0)
    low = rate.hz
    t = _feed(rate, 1.0, RECOVER_S - DECIDE_EVERY_S, t)
    assert rate.hz == low  # not on the first good second
    t = _feed(rate, 1.0, 2 * DECIDE_EVERY_S, t)
    assert rate.hz > low
    _feed(rate, 0.99, 30.0, t)  # between the thresholds: held where it is
    held = rate.hz
    assert low < held < 50.0
    _feed(rate, 1.0, 60.0, t + 30.0)
    assert rate.hz == 50.0


def test_a_vehicle_without_a_real_time_factor_is_drawn_at_the_full_rate():
    rate = ViewRate(50.0, 12.5)
    _feed(rate, 0.5, 10.0)
    assert rate.update(11.0, math.nan) == 50.0


def test_bad_bounds_are_refused():
    with pytest.raises(ValueError, match="min_hz"):
        ViewRate(10.0, 20.0)


def test_the_station_slows_its_view_while_the_simulation_lags(tmp_path, monkeypatch):
    with running_station(tmp_path) as st:
        vehicle = st.vehicle
        real_state = vehicle.state
        monkeypatch.setattr(vehicle, "state", lambda: dataclasses.replace(real_state(), real_time_factor=0.8))
        wait_until(lambda: st.stats["render_hz"] == RENDER_MIN_HZ, 30.0, "the view at its slowest")
        st.recorder.start("slow-view")
        frames0, t0, rows0 = st.stats["frames"], st.stats["plot_updates"], len(st.recorder)
        wait_until(lambda: st.stats["frames"] >= frames0 + 10, 30.0, "frames at the slow rate")
        frames, rows = st.stats["frames"] - frames0, len(st.recorder) - rows0
        assert st.stats["plot_updates"] - t0 <= 10  # the plots slowed down with the view
        # the recording keeps its own rate (RENDER_HZ, 4 × the slowest view's), not the view's
        assert rows >= 2 * frames, (rows, frames)
        st.recorder.stop()
        monkeypatch.setattr(vehicle, "state", real_state)
        wait_until(lambda: st.stats["render_hz"] == RENDER_HZ, 60.0, "the view back at its full rate")
