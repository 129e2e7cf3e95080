"""A flown log held for replay: numeric rows in the recording CSV's columns, and a timeline.

Rows are kept as one numpy array (a 30-minute log at 50 Hz is ~90 000 rows, ~30 MB), snapshots are
built only for the row being shown. The timeline is the log's own clock from 0, with any step back
(a reset of the simulated clock) counted as no time, so it never decreases and every instant of the
log has one row: the last one at or before it.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np

from floatgs.vehicle import VehicleState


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
        from floatgs.replay.csvlog import state_from_row

        s = state_from_row(self.rows[i], self.status[i])
        return replace(s, time_s=float(self.timeline_s[i]), float_component=self.float_component,
                       autopilot_mode=self.autopilot_modes[i] if self.autopilot_modes is not None else "")

    def index_at(self, t_s: float) -> int:
        """The row shown at replay time `t_s` (clamped to the log)."""
        i = int(np.searchsorted(self.timeline_s, t_s, side="right")) - 1
        return min(max(i, 0), len(self.rows) - 1)
