"""Plan items (missions, fences, rally points) as the MAVLink mission protocol carries them, and the
mapping between the FLOAT's local ENU metres and the frame on the wire.

Frame: PX4 rejects MAV_FRAME_LOCAL_NED mission items (MAV_MISSION_UNSUPPORTED; PX4 issue #23036 asks for
them) and ArduCopter's local-frame mission items were proposed but never merged (ArduPilot PRs #8748,
#16259), so both are sent what both accept: MISSION_ITEM_INT in MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, with
x / y the latitude / longitude (degE7) of the local offset from one fixed home (`HOME_LAT_DEG`,
`HOME_LON_DEG`, flat earth: exact to well under a millimetre over a room) and z metres above home.
Resolution is 1e-7° ≈ 1.1 cm north, 0.75 cm east. Items with no position (DO_CHANGE_SPEED, RTL, the
FLOAT FA / UA command) travel in MAV_FRAME_MISSION.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from floatgs.link import protocol
from floatgs.link.param_codec import float32

MAV_MISSION_TYPE_MISSION, MAV_MISSION_TYPE_FENCE, MAV_MISSION_TYPE_RALLY = 0, 1, 2
MISSION_TYPES = {"mission": MAV_MISSION_TYPE_MISSION, "fence": MAV_MISSION_TYPE_FENCE, "rally": MAV_MISSION_TYPE_RALLY}
MAV_FRAME_MISSION = 2
MAV_FRAME_GLOBAL_RELATIVE_ALT_INT = 6
POSITION_FRAMES = (3, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)  # GLOBAL_RELATIVE_ALT and its _INT twin

MAV_CMD_NAV_WAYPOINT, MAV_CMD_NAV_RETURN_TO_LAUNCH, MAV_CMD_NAV_LAND, MAV_CMD_NAV_TAKEOFF = 16, 20, 21, 22
MAV_CMD_DO_CHANGE_SPEED = 178
MAV_CMD_MISSION_START = 300
MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION = 5001, 5003
MAV_CMD_NAV_RALLY_POINT = 5100
# The FLOAT's FA / UA per leg: the FLOAT set-control-mode command as a mission item (param1 1 FA, 2 UA).
MAV_CMD_FLOAT_SET_CONTROL_MODE = protocol.MAV_CMD_FLOAT_SET_CONTROL_MODE

HOME_LAT_DEG, HOME_LON_DEG = 47.397742, 8.545594  # the local origin on the wire (PX4 SITL's default home)
EARTH_RADIUS_M = 6378137.0

MAV_MISSION_RESULTS = {0: "ACCEPTED", 1: "ERROR", 2: "UNSUPPORTED_FRAME", 3: "UNSUPPORTED", 4: "NO_SPACE",
                       5: "INVALID", 13: "INVALID_SEQUENCE", 14: "DENIED", 15: "OPERATION_CANCELLED"}
MAV_MISSION_ACCEPTED, MAV_MISSION_ERROR, MAV_MISSION_UNSUPPORTED_FRAME, MAV_MISSION_UNSUPPORTED = 0, 1, 2, 3
MAV_MISSION_NO_SPACE, MAV_MISSION_INVALID, MAV_MISSION_INVALID_SEQUENCE = 4, 5, 13
MAV_MISSION_DENIED, MAV_MISSION_OPERATION_CANCELLED = 14, 15


def local_to_wire(east_m: float, north_m: float) -> tuple[int, int]:
    """(lat, lon) in degE7 of a local ENU offset from home."""
    lat = HOME_LAT_DEG + math.degrees(north_m / EARTH_RADIUS_M)
    lon = HOME_LON_DEG + math.degrees(east_m / (EARTH_RADIUS_M * math.cos(math.radians(HOME_LAT_DEG))))
    return round(lat * 1e7), round(lon * 1e7)


def wire_to_local(lat_e7: int, lon_e7: int) -> tuple[float, float]:
    """(east, north) metres from home of a latitude / longitude in degE7."""
    north = math.radians(lat_e7 * 1e-7 - HOME_LAT_DEG) * EARTH_RADIUS_M
    east = math.radians(lon_e7 * 1e-7 - HOME_LON_DEG) * EARTH_RADIUS_M * math.cos(math.radians(HOME_LAT_DEG))
    return east, north


@dataclass(frozen=True)
class PlanItem:
    """One MISSION_ITEM_INT's content (its seq is its place in the list)."""

    command: int
    frame: int = MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
    params: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    x: int = 0  # latitude degE7 (or param5)
    y: int = 0  # longitude degE7 (or param6)
    z: float = 0.0  # metres above home (or param7)
    autocontinue: bool = True
    extra: dict[str, Any] = field(default_factory=dict, compare=False)  # e.g. a .plan item's doJumpId

    def __post_init__(self) -> None:  # the wire carries float32: an item equals itself after a round trip
        object.__setattr__(self, "params", tuple(float32(v) for v in self.params))
        object.__setattr__(self, "z", float32(self.z))

    @property
    def local_m(self) -> tuple[float, float, float]:
        """(east, north, up) metres from home."""
        e, n = wire_to_local(self.x, self.y)
        return e, n, self.z

    def to_message(self, mav: Any, target: tuple[int, int], seq: int, mission_type: int,
                   current: bool = False) -> Any:
        p1, p2, p3, p4 = self.params
        return mav.MAVLink_mission_item_int_message(target[0], target[1], seq, self.frame, self.command,
                                                    int(current), int(self.autocontinue), p1, p2, p3, p4,
                                                    self.x, self.y, self.z, mission_type)

    @classmethod
    def from_message(cls, msg: Any) -> PlanItem:
        return cls(int(msg.command), int(msg.frame), (msg.param1, msg.param2, msg.param3, msg.param4),
                   int(msg.x), int(msg.y), float(msg.z), bool(msg.autocontinue))


def at(command: int, east_m: float, north_m: float, up_m: float, params: tuple[float, ...] = ()) -> PlanItem:
    """An item with a local position (waypoint, take-off, land, fence vertex, rally point)."""
    lat, lon = local_to_wire(east_m, north_m)
    p = (tuple(float(v) for v in params) + (0.0, 0.0, 0.0, 0.0))[:4]
    return PlanItem(command, MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, (p[0], p[1], p[2], p[3]), lat, lon, float(up_m))


def plain(command: int, params: tuple[float, ...] = ()) -> PlanItem:
    """An item without a position (DO_CHANGE_SPEED, RTL, FA / UA)."""
    p = (tuple(float(v) for v in params) + (0.0, 0.0, 0.0, 0.0))[:4]
    return PlanItem(command, MAV_FRAME_MISSION, (p[0], p[1], p[2], p[3]))


def mission_type_of(name: str) -> int:
    """MAV_MISSION_TYPE of 'mission', 'fence' or 'rally'; ValueError naming the choices otherwise."""
    try:
        return MISSION_TYPES[name.strip().lower()]
    except KeyError:
        raise ValueError(f"mission type {name!r}: expected one of {', '.join(MISSION_TYPES)}") from None


def result_name(result: int) -> str:
    return MAV_MISSION_RESULTS.get(result, f"result {result}")
