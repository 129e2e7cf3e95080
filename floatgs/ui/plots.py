"""Live uPlot charts: position and attitude (reference dashed), actuators against their limits,
tracking error. Each update sends the whole window (viser's uPlot takes the full data tuple)."""

from __future__ import annotations

import math

import numpy as np
import viser

from floatgs.airframe.params import AirframeParams
from floatgs.ui.history import INDEX, TelemetryHistory

RED, GREEN, BLUE = "#d9480f", "#2b8a3e", "#1971c2"
PURPLE, ORANGE, GREY = "#862e9c", "#e67700", "#868e96"


def _series(label: str, color: str, dash: bool = False, scale: str = "y", width: float = 1.0) -> dict:
    # 1 px: the canvas draws hairlines on a fast path; a 1.6 px stroke cost ~10 % of the page's
    # frame rate in software rendering (a chart redraws 20 times a second).
    s: dict = {"label": label, "stroke": color, "width": width, "scale": scale, "points": {"show": False}}
    if dash:
        s["dash"] = [6, 4]
    return s


def _time_axis() -> dict:
    return {"scale": "x", "label": "t (s)", "size": 36}


class LivePlots:
    """The four charts in the current GUI container; `update(history)` pushes the window."""

    def __init__(self, gui: viser.GuiApi, params: AirframeParams, height_px: int = 190) -> None:
        self.servo_limit_deg = math.degrees(params.surfaces.servo_limit_rad)
        self.thrust_max_n = params.rotors.thrust_max_n
        empty = np.zeros(2)
        x_scale = {"time": False, "auto": True}
        common = {"height": height_px, "legend": {"show": True, "live": False}, "cursor": {"show": False}}

        self.position = gui.add_uplot(
            (empty,) * 7,
            ({"label": "t"}, _series("x", RED), _series("y", GREEN), _series("z", BLUE),
             _series("x ref", RED, True), _series("y ref", GREEN, True), _series("z ref", BLUE, True)),
            title="Position (m): actual, reference dashed",
            scales={"x": x_scale, "y": {"auto": True}},
            axes=(_time_axis(), {"scale": "y", "label": "m", "size": 44}), **common)
        self.attitude = gui.add_uplot(
            (empty,) * 7,
            ({"label": "t"}, _series("roll", RED), _series("pitch", GREEN), _series("yaw", BLUE),
             _series("roll ref", RED, True), _series("pitch ref", GREEN, True), _series("yaw ref", BLUE, True)),
            title="Attitude (deg): actual, reference dashed",
            scales={"x": x_scale, "y": {"auto": True}},
            axes=(_time_axis(), {"scale": "y", "label": "deg", "size": 44}), **common)
        lim = self.servo_limit_deg
        self.actuators = gui.add_uplot(
            (empty,) * 9,
            ({"label": "t"}, _series("f1", ORANGE, scale="N"), _series("f2", PURPLE, scale="N"),
             _series("θ1", RED, scale="deg"), _series("θ2", RED, True, scale="deg"),
             _series("δ1", BLUE, scale="deg"), _series("δ2", BLUE, True, scale="deg"),
             _series(f"+{lim:.0f}°", GREY, True, scale="deg"), _series(f"−{lim:.0f}°", GREY, True, scale="deg")),
            title=f"Actuators: thrust (N, 0–{self.thrust_max_n:.0f}), servos (deg, limit ±{lim:.0f})",
            scales={"x": x_scale, "N": {"auto": False, "range": (0.0, self.thrust_max_n)},
                    "deg": {"auto": False, "range": (-lim - 5.0, lim + 5.0)}},
            axes=(_time_axis(), {"scale": "N", "label": "N", "size": 40},
                  {"scale": "deg", "label": "deg", "side": 1, "size": 40, "grid": {"show": False}}),
            **common)
        self.error = gui.add_uplot(
            (empty,) * 3,
            ({"label": "t"}, _series("position error (mm)", RED, scale="mm"),
             _series("attitude error (deg)", BLUE, scale="deg")),
            title="Tracking error",
            scales={"x": x_scale, "mm": {"auto": True}, "deg": {"auto": True}},
            axes=(_time_axis(), {"scale": "mm", "label": "mm", "size": 44},
                  {"scale": "deg", "label": "deg", "side": 1, "size": 40, "grid": {"show": False}}),
            **common)
        self.updates = 0

    def update(self, history: TelemetryHistory) -> bool:
        """Push the current window to the browser. False (nothing sent) with fewer than 2 samples."""
        rows = history.window()
        if len(rows) < 2:
            return False
        t = rows[:, 0] - rows[-1, 0]  # seconds before now: the newest sample sits at 0

        def cols(*names: str) -> tuple[np.ndarray, ...]:
            return tuple(rows[:, INDEX[n]] for n in names)

        ones = np.ones_like(t)
        self.position.data = (t, *cols("x", "y", "z", "x_ref", "y_ref", "z_ref"))
        self.attitude.data = (t, *cols("roll", "pitch", "yaw", "roll_ref", "pitch_ref", "yaw_ref"))
        self.actuators.data = (t, *cols("f1", "f2", "theta1", "theta2", "delta1", "delta2"),
                               self.servo_limit_deg * ones, -self.servo_limit_deg * ones)
        self.error.data = (t, *cols("pos_err_mm", "att_err_deg"))
        self.updates += 1
        return True
