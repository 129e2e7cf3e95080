"""The simulated FLOAT's own guidance modes (it has no autopilot): follow setpoints (SETPOINT), hold
where it is (HOLD), land where it is and disarm once down (LAND), fly back above the point where it
was armed and land there (RETURN); and the take-off. Used by the vehicle's loop only: it moves the
setpoint filter's target and says what it did."""

from __future__ import annotations

import math
from typing import Any

SETPOINT, HOLD, LAND, RETURN = "SETPOINT", "HOLD", "LAND", "RETURN"
GUIDANCE_MODES = (SETPOINT, HOLD, LAND, RETURN)
LANDED_HEIGHT_M = 0.03  # CoM this close to standing height, and
LANDED_SPEED_M_S = 0.15  # slower than this: landed
RETURN_CLIMB_M = 0.5  # RETURN flies at least this high above home
ARRIVED_M, ARRIVED_SPEED_M_S = 0.05, 0.1
_TEXT = {HOLD: "holding", LAND: "landing", RETURN: "returning home", SETPOINT: "following setpoints"}


class Guidance:
    def __init__(self, home_m: tuple[float, float, float], standing_height_m: float) -> None:
        """`standing_height_m`: the CoM's height when the drone stands on the floor."""
        self.mode = HOLD
        self.home_m = tuple(home_m)
        self.standing_height_m = standing_height_m
        self._goal: tuple[tuple[float, ...], str] | None = None  # a take-off's or setpoint's target, what to say there

    def armed(self, position_m: tuple[float, float, float]) -> None:
        """Armed here: this is home, and it holds where it is until a setpoint comes."""
        self.home_m, self.mode = tuple(position_m), SETPOINT

    def takeoff(self, height_m: float, position_m: tuple, yaw_rad: float, filt: Any) -> str:
        self.mode = SETPOINT
        target = (position_m[0], position_m[1], self.home_m[2] + height_m)
        filt.set_target(target, (0.0, 0.0, yaw_rad))
        self._goal = target, f"took off: holding {height_m:g} m up"
        return f"taking off to {height_m:g} m"

    def setpoint(self, position_m: tuple, rpy_rad: tuple, filt: Any) -> str:
        """Fly to a setpoint sent straight to the vehicle (SETPOINT mode): the filter's new target."""
        self.mode = SETPOINT
        filt.set_target(tuple(position_m), tuple(rpy_rad))
        x, y, z = position_m
        where = f"({x:.2f}, {y:.2f}, {z:.2f}) m"
        self._goal = tuple(position_m), f"at setpoint {where}"
        return f"flying to setpoint {where}"

    def enter(self, mode: str, position_m: tuple, yaw_rad: float, filt: Any) -> str:
        """HOLD / LAND where it is, RETURN above home first, SETPOINT keeps the target."""
        self.mode = mode
        self._goal = None
        if mode == HOLD:
            filt.reset(tuple(position_m), (0.0, 0.0, yaw_rad))
        elif mode == LAND:
            self._land_here(position_m, yaw_rad, filt)
        elif mode == RETURN:
            z = max(position_m[2], self.home_m[2] + RETURN_CLIMB_M)
            filt.set_target((self.home_m[0], self.home_m[1], z), (0.0, 0.0, yaw_rad))
        return _TEXT[mode]

    def step(self, position_m: tuple, velocity_m_s: tuple, yaw_rad: float, filt: Any) -> tuple[str, bool]:
        """(status text or '', disarm now): RETURN lands once above home, LAND disarms once down, a
        take-off or setpoint says so once it is reached."""
        speed = math.hypot(*velocity_m_s)
        if self.mode == SETPOINT and self._goal is not None:
            target, arrived = self._goal
            if list(target) != list(filt.target_p):  # a mission (or a reset) moved the target since
                self._goal = None
            elif math.dist(position_m, target) < ARRIVED_M and speed < ARRIVED_SPEED_M_S:
                self._goal = None
                return arrived, False
        elif self.mode == RETURN:
            if math.dist(position_m[:2], self.home_m[:2]) < ARRIVED_M and speed < ARRIVED_SPEED_M_S:
                self.mode = LAND
                self._land_here(position_m, yaw_rad, filt)
                return "returned: landing", False
        elif (self.mode == LAND and position_m[2] < self.standing_height_m + LANDED_HEIGHT_M
              and speed < LANDED_SPEED_M_S):
            return "landed, disarmed", True
        return "", False

    def _land_here(self, position_m: tuple, yaw_rad: float, filt: Any) -> None:
        filt.set_target((position_m[0], position_m[1], self.standing_height_m - 0.05), (0.0, 0.0, yaw_rad))

