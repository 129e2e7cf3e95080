"""Cascaded SO(3) attitude control (paper §IV-B, with the sign of ω_d corrected) and feed-forward."""

from __future__ import annotations

from collections.abc import Sequence

from floatgs.control.so3 import Mat3, Vec3, mat_T_vec, mat_vec

ZERO3 = (0.0, 0.0, 0.0)


def attitude_error(R: Mat3, R_r: Mat3) -> Vec3:
    """R_e = ½(R_rᵀR − RᵀR_r)^∨ (only the six off-diagonal entries of m = R_rᵀR are needed)."""
    r0, r1, r2, r3, r4, r5, r6, r7, r8 = R_r
    a0, a1, a2, a3, a4, a5, a6, a7, a8 = R
    m1 = r0 * a1 + r3 * a4 + r6 * a7
    m2 = r0 * a2 + r3 * a5 + r6 * a8
    m3 = r1 * a0 + r4 * a3 + r7 * a6
    m5 = r1 * a2 + r4 * a5 + r7 * a8
    m6 = r2 * a0 + r5 * a3 + r8 * a6
    m7 = r2 * a1 + r5 * a4 + r8 * a7
    return 0.5 * (m7 - m5), 0.5 * (m2 - m6), 0.5 * (m3 - m1)


def rate_command(R: Mat3, R_r: Mat3, omega_r: Vec3, alpha_r: Vec3, kr: Vec3) -> tuple[Vec3, Vec3, Vec3]:
    """ω_d = −K_R R_e + RᵀR_r ω_r, and the reference angular acceleration in the body frame RᵀR_r α_r.

    The paper prints ω_d = +K_R R_e: with R_e defined as above that is positive feedback (the error
    grows to 180°), so the sign here is minus.
    """
    e = attitude_error(R, R_r)
    if omega_r == ZERO3 and alpha_r == ZERO3:
        return (-kr[0] * e[0], -kr[1] * e[1], -kr[2] * e[2]), ZERO3, e
    wf = mat_T_vec(R, mat_vec(R_r, omega_r))
    af = mat_T_vec(R, mat_vec(R_r, alpha_r))
    return (wf[0] - kr[0] * e[0], wf[1] - kr[1] * e[1], wf[2] - kr[2] * e[2]), af, e


def rate_torque(omega_d: Vec3, omega: Vec3, integral: Sequence[float], alpha_ff: Vec3, inertia: Vec3,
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
