"""Position control (paper §IV-A, plus an integral and a drag feed-forward) and the FA / UA thrust laws."""

from __future__ import annotations

from floatgs.control.so3 import Mat3, Vec3, cross, mat_T_vec

GRAVITY = 9.81


def desired_acceleration(p: Vec3, v: Vec3, p_r: Vec3, v_r: Vec3, a_r: Vec3, integral: Vec3,
                         kp: Vec3, kv: Vec3, ki: Vec3, drag_per_kg: float) -> Vec3:
    """p̈_d = p̈_r + Kv(ṗ_r + Kp(p_r − p) − ṗ) + Ki ∫(p_r − p) + (c_d/m)|ṗ_r|ṗ_r.

    The integral removes the offset of an unknown mass or control-surface gain; the last term cancels
    the body drag the reference speed will meet.
    """
    vx, vy, vz = v_r
    d = (vx * vx + vy * vy + vz * vz) ** 0.5 * drag_per_kg
    return (a_r[0] + kv[0] * (vx + kp[0] * (p_r[0] - p[0]) - v[0]) + ki[0] * integral[0] + d * vx,
            a_r[1] + kv[1] * (vy + kp[1] * (p_r[1] - p[1]) - v[1]) + ki[1] * integral[1] + d * vy,
            a_r[2] + kv[2] * (vz + kp[2] * (p_r[2] - p[2]) - v[2]) + ki[2] * integral[2] + d * vz)


def world_force(mass_kg: float, acc_d: Vec3) -> Vec3:
    """F = m(p̈_d − g), g = (0, 0, −9.81)."""
    return (mass_kg * acc_d[0], mass_kg * acc_d[1], mass_kg * (acc_d[2] + GRAVITY))


def body_force(force_world: Vec3, R: Mat3, omega: Vec3, lookahead_s: float, lateral_gain: float) -> Vec3:
    """T_d = R_predᵀ F with its lateral part scaled by `lateral_gain`.

    FA (gain 1): T_d = Rᵀ(m p̈_d − m g), the paper's law, evaluated in the attitude predicted
    `lookahead_s` ahead (R_pred ≈ R(I + [ω t]×)) so the force is right when the actuators deliver it.
    UA (gain 0): T_x = T_y = 0 and T_z = F·z_B. Between, the mode blend.
    """
    b = mat_T_vec(R, force_world)
    w = (omega[0] * lookahead_s, omega[1] * lookahead_s, omega[2] * lookahead_s)
    wb = cross(w, b)
    return ((b[0] - wb[0]) * lateral_gain, (b[1] - wb[1]) * lateral_gain, b[2] - wb[2])
