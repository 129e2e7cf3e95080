"""The FLOAT persona: our own contract (docs/mavlink.md), one component that is both the flight
controller and the FLOAT controller. Its heartbeat's custom_mode carries the guidance mode (SETPOINT,
HOLD, LAND, RETURN, or a failsafe) and FA / UA; DO_SET_MODE sets both (a generic ground station
can type the bare control code 1 or 2)."""

from __future__ import annotations

from typing import Any

from floatgs.link import autopilots, modes, protocol
from floatgs.link.mission_runner import FLOWN
from floatgs.link.personas.base import Persona
from floatgs.vehicle import VehicleState

_GUIDANCE_CODE = {modes.FLOAT_SETPOINT: protocol.GUIDANCE_SETPOINT, modes.FLOAT_HOLD: protocol.GUIDANCE_CMD_HOLD,
                  modes.FLOAT_LAND: protocol.GUIDANCE_CMD_LAND, modes.FLOAT_RETURN: protocol.GUIDANCE_CMD_RETURN}


class FloatPersona(Persona):
    autopilot = autopilots.FLOAT
    initial_mode = modes.FLOAT_SETPOINT
    float_component = protocol.MAV_COMP_ID_AUTOPILOT1  # one component plays both parts
    immediate_heartbeat = True
    guidance = {m: m for m in modes.FLOAT.selectable}
    # MAV_CMD_MISSION_START flies the mission (no mode of its own); a setpoint from the ground ends it.
    mission_commands = FLOWN | {protocol.MAV_CMD_FLOAT_SET_CONTROL_MODE}

    def reported_mode(self) -> str:
        fs = self.server.failsafe.state
        if fs in (protocol.GUIDANCE_HOLD, protocol.GUIDANCE_LAND):
            return "FAILSAFE_HOLD" if fs == protocol.GUIDANCE_HOLD else "FAILSAFE_LAND"
        return self.mode

    def custom_mode(self, st: VehicleState) -> int:
        guidance = modes.FLOAT.modes[self.reported_mode()]
        return protocol.encode_custom_mode(st.mode, guidance)

    def base_mode(self, st: VehicleState) -> int:
        return super().base_mode(st) | protocol.MAV_MODE_FLAG_GUIDED_ENABLED

    def heartbeats(self, st: VehicleState) -> list[tuple[int, Any]]:
        return super().heartbeats(st)[:1]

    def on_armed(self) -> None:
        self.mode = modes.FLOAT_SETPOINT  # armed, it holds where it is until a setpoint comes

    def tick(self, now: float, st: VehicleState) -> None:
        # the FLOAT's own guidance moves on by itself (RETURN → LAND, a setpoint → SETPOINT): report it
        if st.armed and st.autopilot_mode in _GUIDANCE_CODE and not self.server.failsafe.active:
            self.mode = st.autopilot_mode

    def mode_from_command(self, p1: float, p2: float, p3: float) -> str | None:
        return None  # `command` reads DO_SET_MODE itself: it carries FA / UA as well

    def command(self, msg: Any, st: VehicleState) -> int:
        if msg.command != protocol.MAV_CMD_DO_SET_MODE:
            if msg.command == protocol.MAV_CMD_FLOAT_SET_CONTROL_MODE:
                return self.float_command(msg)
            return super().command(msg, st)
        mav = self.mav
        if not int(msg.param1) & protocol.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return mav.MAV_RESULT_DENIED
        decoded = protocol.decode_custom_mode(msg.param2, strict=False)
        if decoded is None:
            return mav.MAV_RESULT_DENIED
        control, guidance = decoded
        name = next((n for n, code in _GUIDANCE_CODE.items() if code == guidance), None)
        if name is None or (name in (modes.FLOAT_LAND, modes.FLOAT_RETURN) and not st.armed):
            return mav.MAV_RESULT_DENIED
        self.control_mode(control)
        if name != self.mode or name != modes.FLOAT_SETPOINT:
            return self.enter(name, st)
        return mav.MAV_RESULT_ACCEPTED

    def accepts_setpoints(self, st: VehicleState) -> bool:
        self.server.runner.stop()
        return True  # a setpoint over a live link takes over from HOLD / LAND / RETURN / a mission, ends a failsafe
