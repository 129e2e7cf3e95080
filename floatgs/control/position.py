"""Position control (paper §IV-A, plus an integral and a drag feed-forward) and the FA / UA thrust laws."""

from __future__ import annotations

from collections.abc import Sequence

from floatgs.constants import GRAVITY_M_S2
from floatgs.control.so3 import Mat3, Vec3


def position_force(p: Vec3, v: Vec3, p_r: Vec3, v_r: Vec3, a_r: Vec3, integral: Sequence[float], kp: Vec3, kv: Vec3,
                   ki: Vec3, drag_per_kg: float, mass_kg: float) -> Vec3:
    """The world force F = m(p̈_d − g), g = (0, 0, −GRAVITY_M_S2), for the desired acceleration

        p̈_d = p̈_r + Kv(ṗ_r + Kp(p_r − p) − ṗ) + Ki ∫(p_r − p) + (c_d/m)|ṗ_r|ṗ_r.

    The integral removes the offset of an unknown mass or control-surface gain; the last term cancels
    the body drag the reference speed will meet.
    """
    vx, vy, vz = v_r
    d = (vx * vx + vy * vy + vz * vz) ** 0.5 * drag_per_kg
    return (mass_kg * (a_r[0] + kv[0] * (vx + kp[0] * (p_r[0] - p[0]) - v[0]) + ki[0] * integral[0] + d * vx),
            mass_kg * (a_r[1] + kv[1] * (vy + kp[1] * (p_r[1] - p[1]) - v[1]) + ki[1] * integral[1] + d * vy),
            mass_kg * (a_r[2] + kv[2] * (vz + kp[2] * (p_r[2] - p[2]) - v[2]) + ki[2] * integral[2] + d * vz
                       + GRAVITY_M_S2))


def body_force(force_world: Vec3, R: Mat3, omega: Vec3, lookahead_s: float, lateral_gain: float) -> Vec3:
    """T_d = R_predᵀ F with its lateral part scaled by `lateral_gain`.

    FA (gain 1): T_d = Rᵀ(m p̈_d − m g), the paper's law, evaluated in the attitude predicted
    `lookahead_s` ahead (R_pred ≈ R(I + [ω t]×)) so the force is right when the actuators deliver it.
    UA (gain 0): T_x = T_y = 0 and T_z = F·z_B. Between, the mode blend.
    """
    fx, fy, fz = force_world
    bx = R[0] * fx + R[3] * fy + R[6] * fz  # Rᵀ F
    by = R[1] * fx + R[4] * fy + R[7] * fz
    bz = R[2] * fx + R[5] * fy + R[8] * fz
    wx, wy, wz = omega[0] * lookahead_s, omega[1] * lookahead_s, omega[2] * lookahead_s
    # R_predᵀ F = (I − [ω t]×) Rᵀ F
    return ((bx - wy * bz + wz * by) * lateral_gain, (by - wz * bx + wx * bz) * lateral_gain,
            bz - wx * by + wy * bx)
