"""Differential flatness for the underactuated mode: attitude, body rates and angular acceleration
from the thrust direction and its derivatives (Mellinger & Kumar 2011).
"""

from __future__ import annotations

import math

from floatgs.control.so3 import Mat3, Vec3, cross


def _dot(a: Vec3, b: Vec3) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]


def flat_attitude(force: Vec3, dforce: Vec3, ddforce: Vec3, yaw: float,
                  yaw_rate: float = 0.0) -> tuple[Mat3, Vec3, Vec3]:
    """R_r, ω_r (body) and α_r (body) for thrust vector F(t) with derivatives Ḟ, F̈ and a yaw reference.

        z = F/|F|,  ż = (Ḟ − (z·Ḟ)z)/f,  z̈ = (F̈ − f̈ z − 2ḟ ż)/f,  ḟ = z·Ḟ,  f̈ = ż·Ḟ + z·F̈
        y_B ∥ z × x_c,  x_c = (cos ψ, sin ψ, 0),  x_B = y_B × z
        ω = (−ż·y_B, ż·x_B, −ṅ·x_B/|n|),  α = (−z̈·y_B + ω_z ω_y, z̈·x_B − ω_z ω_x, 0)
    with n = z × x_c.
    """
    f = math.sqrt(_dot(force, force))
    if f < 1e-6:
        force, f = (0.0, 0.0, 1.0), 1.0
    z = (force[0] / f, force[1] / f, force[2] / f)
    inv_f = 1.0 / f
    fd = _dot(z, dforce)
    zd = ((dforce[0] - fd * z[0]) * inv_f, (dforce[1] - fd * z[1]) * inv_f, (dforce[2] - fd * z[2]) * inv_f)
    fdd = _dot(zd, dforce) + _dot(z, ddforce)
    zdd = ((ddforce[0] - fdd * z[0] - 2.0 * fd * zd[0]) * inv_f,
           (ddforce[1] - fdd * z[1] - 2.0 * fd * zd[1]) * inv_f,
           (ddforce[2] - fdd * z[2] - 2.0 * fd * zd[2]) * inv_f)
    cy, sy = math.cos(yaw), math.sin(yaw)
    xc = (cy, sy, 0.0)
    n = cross(z, xc)
    nn = math.sqrt(_dot(n, n))
    if nn < 1e-6:  # thrust horizontal along the yaw heading: pick the other axis
        n = cross(z, (-sy, cy, 0.0))
        nn = math.sqrt(_dot(n, n))
    yb = (n[0] / nn, n[1] / nn, n[2] / nn)
    xb = cross(yb, z)
    xcd = (-sy * yaw_rate, cy * yaw_rate, 0.0)
    n1, n2 = cross(zd, xc), cross(z, xcd)
    nd = (n1[0] + n2[0], n1[1] + n2[1], n1[2] + n2[2])
    wx, wy = -_dot(zd, yb), _dot(zd, xb)
    wz = -_dot(nd, xb) / nn
    ax = -_dot(zdd, yb) + wz * wy
    ay = _dot(zdd, xb) - wz * wx
    R = (xb[0], yb[0], z[0], xb[1], yb[1], z[1], xb[2], yb[2], z[2])
    return R, (wx, wy, wz), (ax, ay, 0.0)
