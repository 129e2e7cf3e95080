"""The ArduCopter persona, after ArduPilot's documentation (Copter flight modes, commands in Guided
mode, parameters) and what ArduCopter 4.5's own SITL does.

- Heartbeat: autopilot MAV_AUTOPILOT_ARDUPILOTMEGA, custom_mode = the mode number; 1 Hz. A FLOAT
  onboard computer is a second component (191).
- DO_SET_MODE: param2 is the mode number. Arming is refused in LAND, RTL and SMART_RTL; an accepted
  arm or disarm says "Arming motors" / "Disarming motors".
- MAV_CMD_NAV_TAKEOFF is accepted in GUIDED, armed and landed (param7: metres above home), else FAILED.
- GUIDED follows SET_POSITION_TARGET_LOCAL_NED in the air. While landed its position controller keeps
  the vehicle on the ground ("disarmed or landed": ground handling), so a position target sent before a
  take-off has left the ground ends that take-off and the vehicle stays down.
- Armed and landed for DISARM_DELAY seconds (default 10; 0 never), it disarms itself.
- EXTENDED_SYS_STATE (the landed state) is sent only once a ground station asks for it
  (SET_MESSAGE_INTERVAL); taking off shows as MAV_LANDED_STATE_TAKEOFF.
- A disarm in the air is denied unless forced (param2 = 21196).
- Missions: item 0 is home (never flown). AUTO (DO_SET_MODE, or MAV_CMD_MISSION_START) flies from item 1,
  armed; armed and landed it needs a NAV_TAKEOFF first ("Auto: Missing Takeoff Cmd"); disarmed it enters
  AUTO and flies nothing, and arming in AUTO is refused. Fence (FENCE_ENABLE 0 by default): FENCE_TYPE
  bits 1 ceiling FENCE_ALT_MAX, 4 the uploaded inclusion polygons / circles; FENCE_ACTION 0 report only,
  1 RTL (or land), 2 land, others RTL.
- Integer parameters are cast to float on the wire.
"""

from __future__ import annotations

import math
from typing import Any

from floatgs.link import autopilots, protocol
from floatgs.link import mission_items as mi
from floatgs.link.personas.base import FenceRules, Persona, airborne
from floatgs.parameters import ParamSpec
from floatgs.vehicle import Setpoint, VehicleState

HOLD, SETPOINT, LAND, RETURN = "HOLD", "SETPOINT", "LAND", "RETURN"
DISARM_DELAY_S = 10  # ArduCopter's default DISARM_DELAY


class ArduPilotPersona(Persona):
    autopilot = autopilots.ARDUPILOT
    initial_mode = "STABILIZE"
    # Without sticks (no RC in the SITL) the pilot modes hold position.
    guidance = {"STABILIZE": HOLD, "ALT_HOLD": HOLD, "LOITER": HOLD, "POSHOLD": HOLD, "BRAKE": HOLD,
                "GUIDED": SETPOINT, "LAND": LAND, "RTL": RETURN, "SMART_RTL": RETURN, "AUTO": SETPOINT}
    mission_mode = "AUTO"
    mission_first_seq = 1
    streams_on_request = frozenset({protocol.MSG_ID_EXTENDED_SYS_STATE})
    set_mode_ack_command = 11  # it acknowledges a SET_MODE message as "command" MAVLINK_MSG_ID_SET_MODE

    def __init__(self, server: Any) -> None:
        super().__init__(server)
        self.disarm_delay_s = DISARM_DELAY_S
        self._landed_armed_since: float | None = None
        self._taking_off = False  # a NAV_TAKEOFF is climbing (until it reaches its height or is replaced)
        self._takeoff_z: float | None = None
        self.fence_enable, self.fence_type, self.fence_action_code, self.fence_alt_max_m = 0, 7, 1, 100.0

    def fence_rules(self) -> FenceRules:
        action = {0: "report", 2: "land"}.get(self.fence_action_code, "return")
        ceiling = self.fence_alt_max_m if self.fence_type & 1 else None
        return FenceRules(bool(self.fence_enable), bool(self.fence_type & 4), ceiling, action)

    def mission_denied(self, st: VehicleState) -> str:
        why = super().mission_denied(st)
        return "Auto: Missing Takeoff Cmd" if why.endswith("take-off") else why

    def start_mission(self, st: VehicleState) -> int:
        """Disarmed, ArduCopter still enters AUTO (a mission present) but flies nothing: arming in AUTO
        is refused by default."""
        if not st.armed and self.server.missions.plans[mi.MAV_MISSION_TYPE_MISSION][self.mission_first_seq:]:
            self.server.runner.stop()
            self.mode = "AUTO"
            return self.mav.MAV_RESULT_ACCEPTED
        return super().start_mission(st)

    def base_mode(self, st: VehicleState) -> int:
        base = super().base_mode(st) | 16  # MAV_MODE_FLAG_STABILIZE_ENABLED
        return base | protocol.MAV_MODE_FLAG_GUIDED_ENABLED if self.mode == "GUIDED" else base

    def arming_denied(self, st: VehicleState) -> str:
        if self.mode in ("LAND", "RTL", "SMART_RTL", "AUTO"):
            return f"Arm: Mode not armable ({self.mode})"
        return ""

    def on_armed(self) -> None:
        super().on_armed()
        self._landed_armed_since = None
        self.server.say("Arming motors")

    def disarm(self, forced: bool) -> None:
        super().disarm(forced)
        self._taking_off = False
        self.server.say("Disarming motors")

    def enter(self, name: str, st: VehicleState) -> int:
        self._taking_off = False
        return super().enter(name, st)

    def takeoff(self, msg: Any, st: VehicleState) -> int:
        mav = self.mav
        height = msg.param7
        landed = not airborne(st, self.server.standing_height_m)
        if self.mode != "GUIDED" or not st.armed or not landed or not (math.isfinite(height) and height > 0):
            return mav.MAV_RESULT_FAILED
        h = min(height, 10.0)
        r = self.vehicle.takeoff(h)
        if not r.accepted:
            return mav.MAV_RESULT_FAILED
        self._taking_off, self._takeoff_z = True, st.position_m[2] + h
        return mav.MAV_RESULT_ACCEPTED

    def landed_state(self, st: VehicleState) -> int:
        state = super().landed_state(st)
        if state == protocol.MAV_LANDED_STATE_IN_AIR and self._taking_off:
            return protocol.MAV_LANDED_STATE_TAKEOFF
        return state

    def accepts_setpoints(self, st: VehicleState) -> bool:
        if not super().accepts_setpoints(st):
            return False
        if st.armed and not airborne(st, self.server.standing_height_m):
            # Landed: the target replaces a take-off that has not left the ground, and nothing lifts it off.
            if self._taking_off:
                self._taking_off = False
                x, y, _ = st.position_m
                self.vehicle.set_setpoint(Setpoint((x, y, self.server.standing_height_m), (0.0, 0.0, st.rpy_rad[2])))
            return False
        self._taking_off = False  # in the air, a position target takes over from the climb
        return True

    def tick(self, now: float, st: VehicleState) -> None:
        if self._taking_off and self._takeoff_z is not None and st.position_m[2] > self._takeoff_z - 0.05:
            self._taking_off = False  # reached its height: GUIDED holds there
        if not st.armed or airborne(st, self.server.standing_height_m) or self.disarm_delay_s <= 0:
            self._landed_armed_since = None
            return
        if self._landed_armed_since is None:
            self._landed_armed_since = now
        elif now - self._landed_armed_since >= self.disarm_delay_s:
            self._landed_armed_since = None
            self.disarm(forced=False)

    def parameters(self) -> list[ParamSpec]:
        speed = [100.0 * self.vehicle.get_parameter("FLT_SPEED_MAX").parameter.value]

        def set_speed(v: float) -> None:
            if self.vehicle.set_parameter("FLT_SPEED_MAX", v / 100.0).accepted:
                speed[0] = v

        def set_disarm_delay(v: float) -> None:
            self.disarm_delay_s = int(v)

        def setter(attr: str, cast: type = int) -> Any:
            return lambda v: setattr(self, attr, cast(v))

        return [ParamSpec("WPNAV_SPEED", lambda: speed[0], set_speed, 20.0, 500.0,
                          "horizontal speed in GUIDED and RTL (the setpoint filter's limit), cm/s"),
                ParamSpec("DISARM_DELAY", lambda: self.disarm_delay_s, set_disarm_delay, 0, 127,
                          "disarms itself after this long armed on the ground, s (0: never)", integer=True),
                ParamSpec("FENCE_ENABLE", lambda: self.fence_enable, setter("fence_enable"), 0, 1,
                          "fence on (1) or off (0)", integer=True),
                ParamSpec("FENCE_TYPE", lambda: self.fence_type, setter("fence_type"), 0, 15,
                          "fence kinds, bits: 1 max altitude, 2 circle round home (not modelled), 4 polygons",
                          integer=True),
                ParamSpec("FENCE_ACTION", lambda: self.fence_action_code, setter("fence_action_code"), 0, 5,
                          "breach: 0 report only, 1 RTL or land, 2 land, 3-5 RTL", integer=True),
                ParamSpec("FENCE_ALT_MAX", lambda: self.fence_alt_max_m, setter("fence_alt_max_m", float), 1.0,
                          1000.0, "fence ceiling above home, m")]
