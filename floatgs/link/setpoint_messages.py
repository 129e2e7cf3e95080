"""A `Setpoint` (ENU, FLU) as the MAVLink messages that carry it (NED, FRD): what a flight controller
and the FLOAT component are sent each stream tick. Pure encoding; the vehicle sends them."""

from __future__ import annotations

from typing import Any

from floatgs.control.so3 import rpy_to_quat
from floatgs.link import frames, protocol
from floatgs.vehicle import Setpoint


def position_target(mav: Any, sp: Setpoint, target: tuple[int, int], time_ms: int) -> Any:
    """SET_POSITION_TARGET_LOCAL_NED to the flight controller `target`: position, velocity and
    acceleration (each ignored when the setpoint has none) and yaw, in LOCAL_NED."""
    n, e, d = frames.enu_to_ned(sp.position_m)
    vel = frames.enu_to_ned(sp.velocity_m_s) if sp.velocity_m_s is not None else (0.0, 0.0, 0.0)
    acc = frames.enu_to_ned(sp.acceleration_m_s2) if sp.acceleration_m_s2 is not None else (0.0, 0.0, 0.0)
    mask = protocol.TRAJECTORY_TYPE_MASK
    if sp.velocity_m_s is None:
        mask |= protocol.POS_IGNORE_VEL
    if sp.acceleration_m_s2 is None:
        mask |= protocol.POS_IGNORE_ACC
    yaw = frames.yaw_enu_to_ned(sp.attitude_rpy_rad[2])
    return mav.MAVLink_set_position_target_local_ned_message(
        time_ms, target[0], target[1], protocol.MAV_FRAME_LOCAL_NED, mask, n, e, d, *vel, *acc, yaw, 0)


def attitude_target(mav: Any, sp: Setpoint, float_target: tuple[int, int], time_ms: int) -> Any:
    """SET_ATTITUDE_TARGET to the FLOAT component: the fully actuated attitude (FRD → NED quaternion),
    rates and thrust ignored."""
    q = frames.quat_enu_flu_to_ned_frd(rpy_to_quat(*sp.attitude_rpy_rad))
    return mav.MAVLink_set_attitude_target_message(time_ms, float_target[0], float_target[1],
                                                   protocol.ATTITUDE_TYPE_MASK, q, 0, 0, 0, 0)
