"""A fixed-size window of telemetry samples (numpy ring buffer) for the live plots.

One row per sample: time, position, reference position, roll/pitch/yaw and their references (deg),
the six actuator commands (f1, f2 in N; θ1, θ2, δ1, δ2 in deg), the tracking errors and the electrical
power drawn (W; NaN when the vehicle reports none). Plain numpy, no viser: the plots read `window()`.
"""

from __future__ import annotations

import math

import numpy as np

from floatgs.control.so3 import quat_to_rpy
from floatgs.vehicle import VehicleState

COLUMNS = ("t", "x", "y", "z", "x_ref", "y_ref", "z_ref", "roll", "pitch", "yaw",
           "roll_ref", "pitch_ref", "yaw_ref", "f1", "f2", "theta1", "theta2", "delta1", "delta2",
           "pos_err_mm", "att_err_deg", "power_w")
INDEX = {name: i for i, name in enumerate(COLUMNS)}
OPTIONAL = INDEX["power_w"]  # columns from here on may be NaN (not every vehicle reports them)


def attitude_error_deg(q: tuple[float, ...], q_ref: tuple[float, ...]) -> float:
    """Angle of the rotation between two unit quaternions (w,x,y,z): 2 acos |⟨q, q_ref⟩| in degrees."""
    dot = abs(sum(a * b for a, b in zip(q, q_ref, strict=True)))
    return math.degrees(2.0 * math.acos(min(1.0, dot)))


def state_row(state: VehicleState) -> np.ndarray:
    """One history row from a vehicle snapshot (degrees for angles)."""
    rpy = np.degrees(quat_to_rpy(state.quaternion_wxyz))
    rpy_ref = np.degrees(quat_to_rpy(state.reference_quaternion_wxyz))
    u = state.actuator_commands
    err = math.dist(state.position_m, state.reference_position_m)
    return np.array([state.time_s, *state.position_m, *state.reference_position_m, *rpy, *rpy_ref,
                     u.f1_n, u.f2_n, *np.degrees((u.theta1_rad, u.theta2_rad, u.delta1_rad, u.delta2_rad)),
                     1000.0 * err, attitude_error_deg(state.quaternion_wxyz, state.reference_quaternion_wxyz),
                     state.power_w])


class TelemetryHistory:
    """The last `window_s` seconds of samples (at most `capacity` rows)."""

    def __init__(self, window_s: float = 10.0, capacity: int = 400) -> None:
        if not window_s > 0:
            raise ValueError(f"window_s: must be positive, got {window_s}")
        self.window_s = window_s
        self._data = np.zeros((capacity, len(COLUMNS)))
        self._n = 0  # rows written in total
        self._last_t = -math.inf

    def __len__(self) -> int:
        return min(self._n, self._data.shape[0])

    def clear(self) -> None:
        self._n = 0
        self._last_t = -math.inf

    def append(self, state: VehicleState) -> bool:
        """Add a sample; a snapshot not newer than the last one (or with NaN) is skipped. True if added."""
        if state.time_s < self._last_t:  # the vehicle was replaced or reset: start over
            self.clear()
        if state.time_s == self._last_t:
            return False
        row = state_row(state)
        if not np.all(np.isfinite(row[:OPTIONAL])):
            return False
        self._data[self._n % self._data.shape[0]] = row
        self._n += 1
        self._last_t = state.time_s
        return True

    def window(self) -> np.ndarray:
        """Rows of the last `window_s` seconds, oldest first, shape (n, len(COLUMNS))."""
        cap = self._data.shape[0]
        if self._n <= cap:
            rows = self._data[: self._n]
        else:
            k = self._n % cap
            rows = np.concatenate((self._data[k:], self._data[:k]))
        if len(rows) == 0:
            return rows
        return rows[rows[:, 0] >= rows[-1, 0] - self.window_s]

    def column(self, rows: np.ndarray, name: str) -> np.ndarray:
        return rows[:, INDEX[name]]
