"""A .tlog (this ground station's, `floatgs sitl --tlog`'s, or QGroundControl / MAVProxy's from a PX4 or
ArduPilot vehicle) as a `FlightLog`.

The packets are decoded by the link's own `TelemetryDecoder` (the same ENU / FLU conversions as in
flight), fed with each record's timestamp; a row is taken at every LOCAL_POSITION_NED of the tracked
vehicle, and at an attitude message when no row was taken in the last `ATTITUDE_ROW_S`. Without a FLOAT
component (PX4, ArduPilot) the actuators stay zero and the log says so; the autopilot's mode names
are kept per row.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from floatgs.link.telemetry import TelemetryDecoder
from floatgs.replay.csvlog import numeric_row
from floatgs.replay.flightlog import FlightLog

ATTITUDE_ROW_S = 0.02
_ATTITUDE = ("ATTITUDE_QUATERNION", "ATTITUDE")


def read_tlog(path: str | Path) -> FlightLog:
    """A tlog as a `FlightLog`; ValueError naming the file when it holds no vehicle's position."""
    from pymavlink import mavutil

    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    log = mavutil.mavlink_connection(str(path), dialect="common", robust_parsing=True)
    decoder = TelemetryDecoder()
    rows: list[np.ndarray] = []
    status: list[str] = []
    modes: list[str] = []
    t_first: float | None = None
    last_row_t = -np.inf
    try:
        while True:
            try:
                msg = log.recv_match()
            except Exception as exc:  # a record cut short at the end (killed mid-write) ends the log
                if rows:
                    break
                raise ValueError(f"{path.name}: not a readable tlog ({type(exc).__name__}: {exc})") from None
            if msg is None:
                break
            if msg.get_type() == "BAD_DATA":
                continue
            stamp = float(getattr(msg, "_timestamp", 0.0))
            t_first = stamp if t_first is None else t_first
            if not decoder.handle(msg, now_s=stamp):
                continue
            mtype = msg.get_type()
            t = stamp - t_first
            if not decoder.have_position or not (
                    mtype == "LOCAL_POSITION_NED" or (mtype in _ATTITUDE and t - last_row_t >= ATTITUDE_ROW_S)):
                continue
            state = decoder.vehicle_state(link_ok=True)
            row = numeric_row(state)
            row[0] = t
            rows.append(row)
            modes.append(state.autopilot_mode)
            status.append(state.status_text)
            last_row_t = t
    finally:
        log.close()
    if not rows:
        raise ValueError(f"{path.name}: no vehicle position in this tlog (LOCAL_POSITION_NED); nothing to replay")
    autopilot = decoder.autopilot_name()
    note = "" if decoder.is_float else (f"{autopilot or 'unknown'} autopilot, no FLOAT actuators in the log: "
                                         "the vanes and rotors are not shown moving")
    return FlightLog(source=path.name, kind="tlog", rows=np.array(rows), status=status,
                     float_component=decoder.is_float, note=note, autopilot_modes=modes)
