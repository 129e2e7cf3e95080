"""`OffboardSetpoints`: how the SITL's flight controller takes setpoints from a ground station.

SET_POSITION_TARGET_LOCAL_NED (to the flight controller) gives the position and yaw, SET_ATTITUDE_TARGET
(to the FLOAT component) the roll and pitch; each is checked (frame, mask, finite and in range, a unit
quaternion), converted from NED/FRD to ENU/FLU, the tilt clamped to what the servos hold, and their
combination applied to the vehicle while it is armed and the autopilot lets setpoints fly it. An
attitude older than `ATTITUDE_FRESH_S` no longer tilts the drone: it flies level.
"""

from __future__ import annotations

import collections
import math
import time
from collections.abc import Callable
from typing import Any

from floatgs.control.so3 import quat_to_rpy
from floatgs.control.tilt import TiltLimiter
from floatgs.link import frames, protocol
from floatgs.vehicle import Setpoint, VehicleState

POSITION_LIMIT_M = 1000.0  # a coordinate beyond this is a bad packet, not a place to fly to
ATTITUDE_FRESH_S = 1.0


class OffboardSetpoints:
    """The setpoint intake of one SITL: `allowed(now)` says whether the autopilot follows setpoints
    now (its mode, the failsafe); with `attitude_flies`, an attitude target alone is applied (the
    flight controller and the FLOAT controller are one component)."""

    def __init__(self, vehicle: Any, state: Callable[[], VehicleState], tilt: TiltLimiter,
                 allowed: Callable[[float], bool], attitude_flies: bool) -> None:
        self.vehicle = vehicle
        self.state = state  # the vehicle as the flight controller knows it
        self.tilt = tilt
        self.allowed = allowed
        self.attitude_flies = attitude_flies
        self.received = 0
        self.ignored = 0
        self.attitude_clamped = 0
        self.last_s = -math.inf  # monotonic time of the last position target taken
        self.listeners: list[Callable[[Setpoint, float], None]] = []  # f(setpoint, perf_counter time)
        self._times: collections.deque[float] = collections.deque(maxlen=64)
        self._pos: tuple[float, float, float] | None = None
        self._yaw: float | None = None
        self._rpy: tuple[float, float, float] | None = None
        self._rpy_s = -math.inf

    def rate_hz(self, window_s: float) -> float:
        """Position targets per second over the last `window_s` (PX4 enters OFFBOARD only on a live stream)."""
        now = time.monotonic()
        return sum(1 for t in self._times if now - t <= window_s) / window_s

    def position_target(self, msg: Any, now: float) -> None:
        """A SET_POSITION_TARGET_LOCAL_NED: position (and yaw unless masked) in the local NED frame."""
        mask = msg.type_mask
        values = (msg.x, msg.y, msg.z, msg.yaw)
        if (msg.coordinate_frame != protocol.MAV_FRAME_LOCAL_NED or mask & 7
                or not all(math.isfinite(v) and abs(v) < POSITION_LIMIT_M for v in values)):
            self.ignored += 1
            return
        self._times.append(now)
        self.last_s = now
        self._pos = frames.ned_to_enu((msg.x, msg.y, msg.z))
        self._yaw = None if mask & protocol.POS_IGNORE_YAW else frames.yaw_ned_to_enu(msg.yaw)
        self.apply(now)

    def attitude_target(self, msg: Any, now: float) -> None:
        """A SET_ATTITUDE_TARGET: the NED→FRD quaternion, its roll and pitch clamped to the tilt limit."""
        q = tuple(msg.q)
        norm = math.sqrt(sum(c * c for c in q)) if all(math.isfinite(c) for c in q) else math.nan
        if msg.type_mask & protocol.ATT_IGNORE_ATTITUDE or not 0.9 < norm < 1.1:
            self.ignored += 1
            return
        roll, pitch, yaw = quat_to_rpy(frames.quat_ned_frd_to_enu_flu(q))
        roll, pitch, clamped = self.tilt.clamp(roll, pitch)  # never more tilt than the servos can hold
        self.attitude_clamped += clamped
        self._rpy = (roll, pitch, yaw)
        self._rpy_s = now
        if self.attitude_flies:
            self.apply(now)

    def apply(self, now: float) -> None:
        """Fly the latest position, yaw and (fresh) attitude; the vehicle's own where one is missing."""
        st = self.state()
        if not st.armed or not self.allowed(now):
            self.ignored += 1
            return
        pos = self._pos if self._pos is not None else st.position_m
        yaw = self._yaw if self._yaw is not None else st.rpy_rad[2]
        if self._rpy is not None and now - self._rpy_s < ATTITUDE_FRESH_S:
            rpy = (self._rpy[0], self._rpy[1], yaw)
        else:
            rpy = (0.0, 0.0, yaw)
        sp = Setpoint(pos, rpy)
        self.vehicle.set_setpoint(sp)
        self.received += 1
        t = time.perf_counter()
        for listener in self.listeners:
            listener(sp, t)
