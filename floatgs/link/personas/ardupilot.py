"""The ArduCopter persona, after ArduPilot's documentation (Copter flight modes, commands in Guided
mode, parameters).

- Heartbeat: autopilot MAV_AUTOPILOT_ARDUPILOTMEGA, custom_mode = the mode number; 1 Hz. A FLOAT
  onboard computer is a second component (191).
- DO_SET_MODE: param2 is the mode number. GUIDED follows SET_POSITION_TARGET_LOCAL_NED (and holds
  the last target); MAV_CMD_NAV_TAKEOFF is accepted in GUIDED, armed and on the ground (param7:
  metres above home). Arming is refused in LAND, RTL and SMART_RTL.
- A disarm in the air is denied unless forced (param2 = 21196).
- Integer parameters are cast to float on the wire.
"""

from __future__ import annotations

import math
from typing import Any

from floatgs.link import autopilots, protocol
from floatgs.link.personas.base import Persona, airborne
from floatgs.parameters import ParamSpec
from floatgs.vehicle import VehicleState

HOLD, SETPOINT, LAND, RETURN = "HOLD", "SETPOINT", "LAND", "RETURN"


class ArduPilotPersona(Persona):
    autopilot = autopilots.ARDUPILOT
    initial_mode = "STABILIZE"
    # Without sticks (no RC in the SITL) the pilot modes hold position.
    guidance = {"STABILIZE": HOLD, "ALT_HOLD": HOLD, "LOITER": HOLD, "POSHOLD": HOLD, "BRAKE": HOLD,
                "GUIDED": SETPOINT, "LAND": LAND, "RTL": RETURN, "SMART_RTL": RETURN}

    def base_mode(self, st: VehicleState) -> int:
        base = super().base_mode(st) | 16  # MAV_MODE_FLAG_STABILIZE_ENABLED
        return base | protocol.MAV_MODE_FLAG_GUIDED_ENABLED if self.mode == "GUIDED" else base

    def arming_denied(self, st: VehicleState) -> str:
        if self.mode in ("LAND", "RTL", "SMART_RTL"):
            return f"Arm: Mode not armable ({self.mode})"
        return ""

    def takeoff(self, msg: Any, st: VehicleState) -> int:
        mav = self.mav
        height = msg.param7
        on_floor = not airborne(st, self.server.standing_height_m)
        if self.mode != "GUIDED" or not st.armed or not on_floor or not (math.isfinite(height) and height > 0):
            return mav.MAV_RESULT_FAILED
        r = self.vehicle.takeoff(min(height, 10.0))
        return mav.MAV_RESULT_ACCEPTED if r.accepted else mav.MAV_RESULT_FAILED

    def parameters(self) -> list[ParamSpec]:
        speed = [100.0 * self.vehicle.get_parameter("FLT_SPEED_MAX").parameter.value]

        def set_speed(v: float) -> None:
            if self.vehicle.set_parameter("FLT_SPEED_MAX", v / 100.0).accepted:
                speed[0] = v

        return [ParamSpec("WPNAV_SPEED", lambda: speed[0], set_speed, 20.0, 500.0,
                          "horizontal speed in GUIDED and RTL (the setpoint filter's limit), cm/s")]
