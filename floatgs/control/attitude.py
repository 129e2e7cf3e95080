"""Cascaded SO(3) attitude control (paper §IV-B, with the sign of ω_d corrected) and feed-forward."""

from __future__ import annotations

from floatgs.control.so3 import Mat3, Vec3, mat_T_mul

ZERO3 = (0.0, 0.0, 0.0)


def attitude_error(R: Mat3, R_r: Mat3) -> tuple[Vec3, Mat3]:
    """R_e = ½(R_rᵀR − RᵀR_r)^∨, and R_rᵀR (to carry reference rates into the body frame)."""
    m = mat_T_mul(R_r, R)
    return (0.5 * (m[7] - m[5]), 0.5 * (m[2] - m[6]), 0.5 * (m[3] - m[1])), m


def rate_command(R: Mat3, R_r: Mat3, omega_r: Vec3, alpha_r: Vec3, kr: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """ω_d = −K_R R_e + RᵀR_r ω_r, and the reference angular acceleration in the body frame.

    The paper prints ω_d = +K_R R_e: with R_e defined as above that is positive feedback (the error
    grows to 180°), so the sign here is minus.
    """
    e, m = attitude_error(R, R_r)
    if omega_r == ZERO3 and alpha_r == ZERO3:
        return (-kr[0] * e[0], -kr[1] * e[1], -kr[2] * e[2]), ZERO3, e
    # RᵀR_r = mᵀ
    wf = (m[0] * omega_r[0] + m[3] * omega_r[1] + m[6] * omega_r[2],
          m[1] * omega_r[0] + m[4] * omega_r[1] + m[7] * omega_r[2],
          m[2] * omega_r[0] + m[5] * omega_r[1] + m[8] * omega_r[2])
    af = (m[0] * alpha_r[0] + m[3] * alpha_r[1] + m[6] * alpha_r[2],
          m[1] * alpha_r[0] + m[4] * alpha_r[1] + m[7] * alpha_r[2],
          m[2] * alpha_r[0] + m[5] * alpha_r[1] + m[8] * alpha_r[2])
    wd = (wf[0] - kr[0] * e[0], wf[1] - kr[1] * e[1], wf[2] - kr[2] * e[2])
    return wd, af, e


def rate_torque(omega_d: Vec3, omega: Vec3, integral: Vec3, alpha_ff: Vec3, inertia: Vec3,
                kp: Vec3, ki: Vec3) -> Vec3:
    """τ_d = K_Pω ω_e + K_Iω ∫ω_e + J α_ff + ω × Jω, with ω_e = ω_d − ω.

    (The derivative term of the paper is left out by default: on a noisy gyro it makes the servos
    jitter; `FlightController` adds it when its gain is non-zero.)
    """
    jx, jy, jz = inertia
    wx, wy, wz = omega
    hx, hy, hz = jx * wx, jy * wy, jz * wz
    return (kp[0] * (omega_d[0] - wx) + ki[0] * integral[0] + jx * alpha_ff[0] + wy * hz - wz * hy,
            kp[1] * (omega_d[1] - wy) + ki[1] * integral[1] + jy * alpha_ff[1] + wz * hx - wx * hz,
            kp[2] * (omega_d[2] - wz) + ki[2] * integral[2] + jz * alpha_ff[2] + wx * hy - wy * hx)
