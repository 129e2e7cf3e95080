"""Record a run (state, reference, actuators) from vehicle snapshots and turn it into CSV bytes."""

from __future__ import annotations

import io
import threading

from floatgs.vehicle import VehicleState

CSV_COLUMNS = (
    "time_s", "x_m", "y_m", "z_m", "vx_m_s", "vy_m_s", "vz_m_s", "qw", "qx", "qy", "qz",
    "p_rad_s", "q_rad_s", "r_rad_s", "x_ref_m", "y_ref_m", "z_ref_m", "qw_ref", "qx_ref", "qy_ref", "qz_ref",
    "f1_n", "f2_n", "theta1_rad", "theta2_rad", "delta1_rad", "delta2_rad",
    "f1_cmd_n", "f2_cmd_n", "theta1_cmd_rad", "theta2_cmd_rad", "delta1_cmd_rad", "delta2_cmd_rad",
    "body_force_x_n", "body_force_y_n", "body_force_z_n", "mode", "mode_blend", "armed", "saturated",
)


def state_fields(s: VehicleState) -> tuple:
    return (s.time_s, *s.position_m, *s.velocity_m_s, *s.quaternion_wxyz, *s.body_rate_rad_s,
            *s.reference_position_m, *s.reference_quaternion_wxyz, *s.actuators.as_tuple(),
            *s.actuator_commands.as_tuple(), *s.body_force_n, s.mode.value, s.mode_blend,
            int(s.armed), int(s.saturated))


class Recorder:
    """Collects distinct snapshots while recording (thread-safe); `csv_bytes()` at any time."""

    def __init__(self, max_rows: int = 200_000) -> None:
        self._lock = threading.Lock()
        self._rows: list[tuple] = []
        self._last_t: float | None = None
        self.max_rows = max_rows
        self.recording = False

    def start(self) -> None:
        with self._lock:
            self._rows, self._last_t, self.recording = [], None, True

    def stop(self) -> None:
        self.recording = False

    def __len__(self) -> int:
        with self._lock:
            return len(self._rows)

    @property
    def duration_s(self) -> float:
        with self._lock:
            return self._rows[-1][0] - self._rows[0][0] if len(self._rows) > 1 else 0.0

    def add(self, state: VehicleState) -> bool:
        """Append a snapshot if recording and it is new; True if it was added."""
        if not self.recording or state.time_s == self._last_t:
            return False
        with self._lock:
            if len(self._rows) >= self.max_rows:
                self.recording = False
                return False
            self._rows.append(state_fields(state))
            self._last_t = state.time_s
        return True

    def csv_bytes(self) -> bytes:
        with self._lock:
            rows = list(self._rows)
        out = io.StringIO()
        out.write(",".join(CSV_COLUMNS) + "\n")
        for row in rows:
            out.write(",".join(v if isinstance(v, str) else f"{v:.6g}" for v in row) + "\n")
        return out.getvalue().encode()
