"""Flight-mode tables per autopilot: names ↔ HEARTBEAT.custom_mode ↔ MAV_CMD_DO_SET_MODE parameters.

Each autopilot encodes its modes its own way, and a mode number that means one thing to one
autopilot means another to the next, so the ground station picks the table from the heartbeat and
never sends a mode the vehicle would read differently:

- PX4 (px4_custom_mode.h): custom_mode = sub_mode << 24 | main_mode << 16; DO_SET_MODE takes
  param1 = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 = main mode, param3 = sub mode (AUTO only).
- ArduCopter: custom_mode is the mode number (STABILIZE 0, …, GUIDED 4, …, LAND 9);
  DO_SET_MODE takes param1 = MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, param2 = the number.
- FLOAT (our own contract, docs/mavlink.md): custom_mode = 0x46 << 16 | guidance << 8 | control;
  the guidance byte is the flight mode, the control byte is FA / UA and is not changed by a mode change.
"""

from __future__ import annotations

from dataclasses import dataclass

from floatgs.link import protocol

MAV_AUTOPILOT_ARDUPILOTMEGA = 3
MAV_AUTOPILOT_PX4 = 12


@dataclass(frozen=True)
class ModeTable:
    """One autopilot's modes: name → heartbeat custom_mode (the part that identifies the mode)."""

    autopilot: str
    modes: dict[str, int]
    selectable: tuple[str, ...]  # what a user may ask for (a failsafe mode is only ever reported)

    def names(self) -> tuple[str, ...]:
        return self.selectable

    def identity(self, custom_mode: int) -> int:
        """The bits of a heartbeat's custom_mode that name the mode."""
        return int(custom_mode)

    def name_of(self, custom_mode: int) -> str:
        ident = self.identity(custom_mode)
        for name, value in self.modes.items():
            if value == ident:
                return name
        return f"Mode({custom_mode})"

    def lookup(self, name: str) -> str:
        """The canonical name for `name` (case-insensitive); ValueError listing the modes otherwise."""
        key = str(name).strip().upper()
        for candidate in self.selectable:
            if candidate.upper() == key:
                return candidate
        raise ValueError(f"mode {name!r}: not a {self.autopilot} mode; expected one of {', '.join(self.selectable)}")

    def command_params(self, name: str, current_custom_mode: int = 0) -> tuple[float, float, float]:
        """(param1, param2, param3) of MAV_CMD_DO_SET_MODE for mode `name`."""
        return float(protocol.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(self.modes[self.lookup(name)]), 0.0


class Px4Modes(ModeTable):
    def identity(self, custom_mode: int) -> int:
        main, sub = (int(custom_mode) >> 16) & 0xFF, (int(custom_mode) >> 24) & 0xFF
        return px4_custom_mode(main, sub if main == PX4_MAIN_AUTO else 0)

    def command_params(self, name: str, current_custom_mode: int = 0) -> tuple[float, float, float]:
        value = self.modes[self.lookup(name)]
        return float(protocol.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float((value >> 16) & 0xFF), float(value >> 24)


class FloatModes(ModeTable):
    def identity(self, custom_mode: int) -> int:
        return (int(custom_mode) >> 8) & 0xFF

    def command_params(self, name: str, current_custom_mode: int = 0) -> tuple[float, float, float]:
        guidance = self.modes[self.lookup(name)]
        custom = protocol.MARKER << 16 | guidance << 8 | (int(current_custom_mode) & 0xFF)
        return float(protocol.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED), float(custom), 0.0


PX4_MAIN_MANUAL, PX4_MAIN_ALTCTL, PX4_MAIN_POSCTL, PX4_MAIN_AUTO = 1, 2, 3, 4
PX4_MAIN_ACRO, PX4_MAIN_OFFBOARD, PX4_MAIN_STABILIZED = 5, 6, 7
PX4_SUB_TAKEOFF, PX4_SUB_LOITER, PX4_SUB_MISSION, PX4_SUB_RTL, PX4_SUB_LAND = 2, 3, 4, 5, 6


def px4_custom_mode(main: int, sub: int = 0) -> int:
    """PX4's HEARTBEAT.custom_mode for a main mode and (in AUTO) a sub mode."""
    return (sub & 0xFF) << 24 | (main & 0xFF) << 16


PX4 = Px4Modes("PX4", {
    "MANUAL": px4_custom_mode(PX4_MAIN_MANUAL), "STABILIZED": px4_custom_mode(PX4_MAIN_STABILIZED),
    "ACRO": px4_custom_mode(PX4_MAIN_ACRO), "ALTCTL": px4_custom_mode(PX4_MAIN_ALTCTL),
    "POSCTL": px4_custom_mode(PX4_MAIN_POSCTL), "OFFBOARD": px4_custom_mode(PX4_MAIN_OFFBOARD),
    "AUTO.TAKEOFF": px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_TAKEOFF),
    "AUTO.LOITER": px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_LOITER),
    "AUTO.MISSION": px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_MISSION),
    "AUTO.RTL": px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_RTL),
    "AUTO.LAND": px4_custom_mode(PX4_MAIN_AUTO, PX4_SUB_LAND),
}, ("MANUAL", "STABILIZED", "ALTCTL", "POSCTL", "OFFBOARD", "AUTO.LOITER", "AUTO.RTL", "AUTO.LAND", "AUTO.TAKEOFF",
    "AUTO.MISSION"))

ARDUCOPTER_NUMBERS = {
    "STABILIZE": 0, "ACRO": 1, "ALT_HOLD": 2, "AUTO": 3, "GUIDED": 4, "LOITER": 5, "RTL": 6, "CIRCLE": 7,
    "LAND": 9, "DRIFT": 11, "SPORT": 13, "FLIP": 14, "AUTOTUNE": 15, "POSHOLD": 16, "BRAKE": 17, "THROW": 18,
    "AVOID_ADSB": 19, "GUIDED_NOGPS": 20, "SMART_RTL": 21, "FLOWHOLD": 22, "FOLLOW": 23, "ZIGZAG": 24,
}
ARDUCOPTER = ModeTable("ArduCopter", ARDUCOPTER_NUMBERS,
                       ("STABILIZE", "ALT_HOLD", "LOITER", "POSHOLD", "BRAKE", "GUIDED", "LAND", "RTL", "SMART_RTL",
                        "AUTO"))

FLOAT_SETPOINT, FLOAT_HOLD, FLOAT_LAND, FLOAT_RETURN = "SETPOINT", "HOLD", "LAND", "RETURN"
FLOAT = FloatModes("FLOAT", {
    FLOAT_SETPOINT: protocol.GUIDANCE_SETPOINT, "FAILSAFE_HOLD": protocol.GUIDANCE_HOLD,
    "FAILSAFE_LAND": protocol.GUIDANCE_LAND, FLOAT_HOLD: protocol.GUIDANCE_CMD_HOLD,
    FLOAT_LAND: protocol.GUIDANCE_CMD_LAND, FLOAT_RETURN: protocol.GUIDANCE_CMD_RETURN,
}, (FLOAT_SETPOINT, FLOAT_HOLD, FLOAT_LAND, FLOAT_RETURN))

