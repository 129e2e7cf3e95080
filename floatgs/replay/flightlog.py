"""A flown log held for replay: numeric rows in the recording CSV's columns, and a timeline.

Rows are kept as one numpy array (a 30-minute log at 50 Hz is ~90 000 rows, ~30 MB), snapshots are
built only for the row being shown. The timeline is the log's own clock from 0, with any step back
(a reset of the simulated clock) counted as no time, so it never decreases and every instant of the
log has one row: the last one at or before it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from floatgs.control.so3 import quat4, vec3
from floatgs.vehicle import Actuators, FlightMode, VehicleState


@dataclass
class FlightLog:
    source: str  # the file's name, for the user
    kind: str  # "recording" or "tlog"
    rows: np.ndarray  # shape (n, len(NUMERIC_COLUMNS)), see floatgs.replay.csvlog
    status: list[str]  # per row: what the vehicle said (mode name, STATUSTEXT); may repeat
    float_component: bool = True  # False for a PX4 / ArduPilot log: no FLOAT vanes, rotors or FA / UA mode
    note: str = ""  # what the log lacks, told to the user
    autopilot_modes: list[str] | None = None  # per row, the autopilot's mode name (a tlog)
    timeline_s: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        if self.rows.ndim != 2 or len(self.rows) == 0:
            raise ValueError(f"{self.source}: no samples to replay")
        if len(self.status) != len(self.rows):
            raise ValueError(f"{self.source}: {len(self.status)} status texts for {len(self.rows)} rows")
        if self.autopilot_modes is not None and len(self.autopilot_modes) != len(self.rows):
            raise ValueError(f"{self.source}: {len(self.autopilot_modes)} modes for {len(self.rows)} rows")
        dt = np.diff(self.rows[:, 0])
        self.timeline_s = np.concatenate(([0.0], np.cumsum(np.where(dt > 0.0, dt, 0.0))))

    def __len__(self) -> int:
        return len(self.rows)

    @property
    def duration_s(self) -> float:
        return float(self.timeline_s[-1])

    def state_at_index(self, i: int) -> VehicleState:
        """The snapshot of row `i`, its time on the timeline."""
        s = state_from_row(self.rows[i], self.status[i])
        return replace(s, time_s=float(self.timeline_s[i]), float_component=self.float_component,
                       autopilot_mode=self.autopilot_modes[i] if self.autopilot_modes is not None else "")

    def index_at(self, t_s: float) -> int:
        """The row shown at replay time `t_s` (clamped to the log)."""
        i = int(np.searchsorted(self.timeline_s, t_s, side="right")) - 1
        return min(max(i, 0), len(self.rows) - 1)


def state_from_row(row: np.ndarray, status: str = "") -> VehicleState:
    """The snapshot a numeric row holds (inverse of `numeric_row`)."""
    r = [float(v) for v in row]
    return VehicleState(
        time_s=r[0], position_m=vec3(r[1:4]), velocity_m_s=vec3(r[4:7]), quaternion_wxyz=quat4(r[7:11]),
        body_rate_rad_s=vec3(r[11:14]), reference_position_m=vec3(r[14:17]),
        reference_quaternion_wxyz=quat4(r[17:21]), actuators=Actuators(*r[21:27]),
        actuator_commands=Actuators(*r[27:33]), body_force_n=vec3(r[33:36]),
        mode=FlightMode.UNDERACTUATED if r[36] >= 0.5 else FlightMode.FULLY_ACTUATED, mode_blend=r[37],
        armed=r[38] >= 0.5, saturated=r[39] >= 0.5, link_ok=True, status_text=status)
