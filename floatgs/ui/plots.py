"""Live uPlot charts a pilot reads: position and attitude (reference dashed), rotor thrusts and servo
angles on separate charts against their limits (the thrust chart also the electrical power), tracking
error. Each update sends the whole window
(viser's uPlot takes the full data tuple).

Each chart's value axis spans at least `MIN_SPAN` (hover noise of ±0.05° then looks like noise, not
like an oscillation); its range is snapped to a grid of half that span so it changes rarely (a new
range is one more message). Hovering a chart shows the values under the cursor in the legend, which
names each series. While the link is lost, every title says the data is stale.
"""

from __future__ import annotations

import math

import numpy as np
import viser
from viser import uplot

from floatgs.airframe.params import AirframeParams
from floatgs.ui.history import INDEX, TelemetryHistory

# Axes x, y, z in red, green, blue (as the 3-D view's axes); the actuators in the 3-D view's colours:
# θ vanes orange-red, δ vanes blue; pair 1 solid, pair 2 dashed; the rotors amber and violet.
RED, GREEN, BLUE = "#e03131", "#2f9e44", "#1971c2"
VANE_THETA, VANE_DELTA = "#d6480f", "#1864ab"
ROTOR_1, ROTOR_2 = "#f59f00", "#7048e8"
GREY = "#868e96"
POWER = "#0c8599"  # teal: not an axis or an actuator colour
STALE_PREFIX = "STALE (link lost): "
MIN_SPAN = {"m": 0.2, "deg": 4.0, "mm": 20.0, "err_deg": 2.0, "W": 100.0}


def _series(label: str, color: str, dash: bool = False, scale: str = "y", width: float = 1.0) -> uplot.Series:
    # 1 px: the canvas draws hairlines on a fast path; a 1.6 px stroke cost ~10 % of the page's
    # frame rate in software rendering (a chart redraws 20 times a second).
    s: uplot.Series = {"label": label, "stroke": color, "width": width, "scale": scale, "points": {"show": False}}
    if dash:
        s["dash"] = (6.0, 4.0)
    return s


def _time_axis() -> uplot.Axis:
    return {"scale": "x", "label": "t (s)", "size": 32}


def padded_range(values: np.ndarray, min_span: float) -> tuple[float, float]:
    """[lo, hi] covering `values` and at least `min_span` wide, snapped outward to multiples of
    min_span / 2 (so small changes of the data keep the same range)."""
    finite = values[np.isfinite(values)]
    if finite.size == 0:
        return (-0.5 * min_span, 0.5 * min_span)
    lo, hi = float(finite.min()), float(finite.max())
    if hi - lo < min_span:
        mid = 0.5 * (lo + hi)
        lo, hi = mid - 0.5 * min_span, mid + 0.5 * min_span
    step = 0.5 * min_span
    return (math.floor(lo / step) * step, math.ceil(hi / step) * step)


class LivePlots:
    """The five charts in the current GUI container; `update(history)` pushes the window."""

    def __init__(self, gui: viser.GuiApi, params: AirframeParams, window_s: float, height_px: int = 165) -> None:
        self.servo_limit_deg = lim = math.degrees(params.surfaces.servo_limit_rad)
        self.thrust_max_n = params.rotors.thrust_max_n
        empty = np.zeros(2)
        # A fixed x range (seconds before now): with an auto x scale, viser's client re-derives the x range
        # from saved relative bounds when the scales change (a new y range), gets [0, 1] or nothing, and
        # the chart stays blank.
        x_scale: uplot.Scale = {"time": False, "auto": False, "range": (-window_s, 0.0)}
        legend: uplot.Legend = {"show": True, "live": True}
        cursor: uplot.Cursor = {"show": True, "x": True, "y": False, "points": {"show": False}}
        self.titles: dict[str, str] = {}
        self.ranges: dict[str, tuple[float, float]] = {}

        def chart(key: str, title: str, data_n: int, series: tuple[uplot.Series, ...], scales: dict[str, uplot.Scale],
                  axes: tuple[uplot.Axis, ...]) -> viser.GuiUplotHandle:
            self.titles[key] = title
            return gui.add_uplot((empty,) * data_n, ({"label": "t"}, *series), title=title,
                                 scales={"x": x_scale, **scales}, axes=(_time_axis(), *axes), height=height_px,
                                 legend=legend, cursor=cursor)

        self.position = chart(
            "position", "Position (m): actual solid, reference dashed", 7,
            (_series("x", RED, scale="m"), _series("y", GREEN, scale="m"), _series("z", BLUE, scale="m"),
             _series("x ref", RED, True, "m"), _series("y ref", GREEN, True, "m"), _series("z ref", BLUE, True, "m")),
            {"m": {"auto": False, "range": (-0.1, 0.1)}}, ({"scale": "m", "label": "m", "size": 44},))
        self.attitude = chart(
            "attitude", "Attitude (deg): actual solid, reference dashed", 7,
            (_series("roll", RED, scale="deg"), _series("pitch", GREEN, scale="deg"),
             _series("yaw", BLUE, scale="deg"), _series("roll ref", RED, True, "deg"),
             _series("pitch ref", GREEN, True, "deg"), _series("yaw ref", BLUE, True, "deg")),
            {"deg": {"auto": False, "range": (-2.0, 2.0)}}, ({"scale": "deg", "label": "deg", "size": 44},))
        self.thrust = chart(
            "thrust", f"Rotor thrust (N, left; limit {self.thrust_max_n:.0f} N), electrical power (W, right)", 5,
            (_series("f1 upper rotor", ROTOR_1, scale="N"), _series("f2 lower rotor", ROTOR_2, scale="N"),
             _series(f"max {self.thrust_max_n:.0f} N", GREY, True, "N"), _series("power (W)", POWER, scale="W")),
            {"N": {"auto": False, "range": (0.0, self.thrust_max_n * 1.05)},
             "W": {"auto": False, "range": (0.0, MIN_SPAN["W"])}},
            ({"scale": "N", "label": "N", "size": 44},
             {"scale": "W", "label": "W", "side": 1, "size": 44, "grid": {"show": False}}))
        self.servos = chart(
            "servos", f"Servo angles (deg), limit ±{lim:.0f}°", 7,
            (_series("θ1 upper vane", VANE_THETA, scale="deg"), _series("θ2 lower vane", VANE_THETA, True, "deg"),
             _series("δ1 upper vane", VANE_DELTA, scale="deg"), _series("δ2 lower vane", VANE_DELTA, True, "deg"),
             _series(f"+{lim:.0f}°", GREY, True, "deg"), _series(f"−{lim:.0f}°", GREY, True, "deg")),
            {"deg": {"auto": False, "range": (-lim - 3.0, lim + 3.0)}}, ({"scale": "deg", "label": "deg", "size": 44},))
        self.error = chart(
            "error", "Tracking error: position (mm, left), attitude (deg, right)", 3,
            (_series("position error (mm)", RED, scale="mm"), _series("attitude error (deg)", BLUE, scale="err_deg")),
            {"mm": {"auto": False, "range": (0.0, MIN_SPAN["mm"])},
             "err_deg": {"auto": False, "range": (0.0, MIN_SPAN["err_deg"])}},
            ({"scale": "mm", "label": "mm", "size": 44},
             {"scale": "err_deg", "label": "deg", "side": 1, "size": 40, "grid": {"show": False}}))
        self.charts = {"position": self.position, "attitude": self.attitude, "thrust": self.thrust,
                       "servos": self.servos, "error": self.error}
        self.stale = False
        self.updates = 0

    def set_stale(self, stale: bool) -> None:
        """Mark every chart's title while the data is not live (the link is lost)."""
        if stale == self.stale:
            return
        self.stale = stale
        for key, handle in self.charts.items():
            handle.title = (STALE_PREFIX if stale else "") + self.titles[key]

    def _fit(self, key: str, handle: viser.GuiUplotHandle, scale: str, span_key: str, *columns: np.ndarray,
             floor_zero: bool = False) -> None:
        lo, hi = padded_range(np.concatenate(columns), MIN_SPAN[span_key])
        if floor_zero:
            lo = 0.0
        if self.ranges.get(key + scale) != (lo, hi):
            self.ranges[key + scale] = (lo, hi)
            handle.scales = {**(handle.scales or {}), scale: {"auto": False, "range": (lo, hi)}}

    def update(self, history: TelemetryHistory) -> bool:
        """Push the current window to the browser. False (nothing sent) with fewer than 2 samples."""
        rows = history.window()
        if len(rows) < 2:
            return False
        t = rows[:, 0] - rows[-1, 0]  # seconds before now: the newest sample sits at 0

        def cols(*names: str) -> tuple[np.ndarray, ...]:
            return tuple(rows[:, INDEX[n]] for n in names)

        ones = np.ones_like(t)
        pos = cols("x", "y", "z", "x_ref", "y_ref", "z_ref")
        att = cols("roll", "pitch", "yaw", "roll_ref", "pitch_ref", "yaw_ref")
        err = cols("pos_err_mm", "att_err_deg")
        self._fit("position", self.position, "m", "m", *pos)
        self._fit("attitude", self.attitude, "deg", "deg", *att)
        self._fit("error", self.error, "mm", "mm", err[0], floor_zero=True)
        self._fit("error", self.error, "err_deg", "err_deg", err[1], floor_zero=True)
        self.position.data = (t, *pos)
        self.attitude.data = (t, *att)
        power = rows[:, INDEX["power_w"]]
        self._fit("thrust", self.thrust, "W", "W", power, floor_zero=True)
        self.thrust.data = (t, *cols("f1", "f2"), self.thrust_max_n * ones, power)
        self.servos.data = (t, *cols("theta1", "theta2", "delta1", "delta2"),
                            self.servo_limit_deg * ones, -self.servo_limit_deg * ones)
        self.error.data = (t, *err)
        self.updates += 1
        return True
