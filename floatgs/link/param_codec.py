"""PARAM_VALUE / PARAM_SET value encoding (MAVLink parameter protocol).

The wire carries every value in a float32 field plus a MAV_PARAM_TYPE. Integers travel two ways, and
the two ends must agree: PX4 copies the integer's bytes into the float ("bytewise"), ArduPilot and
most others convert it to a float ("C cast"). The ground station picks the encoding from the
vehicle's autopilot, the SITL persona from the autopilot it plays.
"""

from __future__ import annotations

import struct
from typing import Any

MAV_PARAM_TYPE_INT32 = 6
MAV_PARAM_TYPE_REAL32 = 9
_INT_TYPES = {1, 2, 3, 4, 5, 6}  # UINT8 .. INT32 (64-bit types do not fit a float32 bytewise)


def float32(value: float) -> float:
    """`value` rounded to float32, as it arrives at the other end."""
    return struct.unpack("<f", struct.pack("<f", float(value)))[0]


def encode_value(value: float, integer: bool, bytewise: bool) -> tuple[float, int]:
    """(param_value, param_type) for the wire."""
    if not integer:
        return float32(value), MAV_PARAM_TYPE_REAL32
    n = int(value)
    if bytewise:
        return struct.unpack("<f", struct.pack("<i", n))[0], MAV_PARAM_TYPE_INT32
    return float(n), MAV_PARAM_TYPE_INT32


def decode_value(param_value: float, param_type: int, bytewise: bool) -> float:
    """The number a PARAM_VALUE / PARAM_SET means."""
    if param_type in _INT_TYPES:
        if bytewise:
            return float(struct.unpack("<i", struct.pack("<f", param_value))[0])
        return float(int(param_value))
    return float(param_value)


def is_integer_type(param_type: int) -> bool:
    return param_type in _INT_TYPES


def param_id(msg: Any) -> str:
    """A message's 16-character param_id as text (NUL padding removed; undecodable bytes replaced)."""
    raw = msg.param_id
    text = raw if isinstance(raw, str) else bytes(raw).decode("ascii", "replace")
    return text.split("\x00", 1)[0]
