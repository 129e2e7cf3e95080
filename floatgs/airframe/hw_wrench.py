"""The body wrench of the hardware plant: the model's wrench map (`wrench.body_wrench`) with each
rotor's thrust scaled (battery, ground effect), the lower rotor in the upper one's wake, every vane's
incidence shifted by the crossflow, stalled vane lift, swirl recovery and the rotors' inertia on yaw.

With s1 = s2 = 1, no incidence shift, no stall, η = ε = 0, κ = 1 and no extra yaw it is `body_wrench`.
"""

from __future__ import annotations

from math import sin
from typing import NamedTuple

from floatgs.airframe.rotor_effects import stalled_lift
from floatgs.airframe.wrench import S2, Wrench


class HardwareWrenchConstants(NamedTuple):
    kcs: float
    l1: float
    l2: float
    km_kf: float
    flat_plate: bool
    stall: tuple[float, float, float] | None  # (stall angle rad, post-stall ratio, transition rad)
    stator_recovery: float  # η
    lower_thrust_loss: float  # ε
    lower_torque_ratio: float  # κ


def hardware_wrench(f1: float, f2: float, th1: float, th2: float, de1: float, de2: float,
                    s1: float, s2: float, incidence: tuple[float, float, float, float], extra_yaw_nm: float,
                    c: HardwareWrenchConstants) -> Wrench:
    """(T_B, τ_B) with effective thrusts f1' = s1 f1, f2' = (1 − ε) s2 f2, jets q1 = Kcs f1',
    q2 = Kcs (f1' + f2'), vane angles α = servo angle + incidence shift, lift L(q, α) (stalled or
    the model's), the vanes' drag q sin²α along −z_B, and yaw (kM/kF)(f1'(1 − η) − κ s2 f2) + extra."""
    kcs, l1, l2, km_kf, flat, st, eta, eps, kappa = c
    f1e = s1 * f1
    f2n = s2 * f2
    f2e = f2n * (1.0 - eps)
    q1 = kcs * f1e
    q2 = kcs * (f1e + f2e)
    i1, i2, i3, i4 = incidence
    a1, a2, a3, a4 = th1 + i1, th2 + i2, de1 + i3, de2 + i4
    if flat:
        x1, x2, x3, x4 = sin(a1), sin(a2), sin(a3), sin(a4)
        drag = q1 * (x1 * x1 + x3 * x3) + q2 * (x2 * x2 + x4 * x4)
    else:
        drag = 0.0
    stalled = False
    if st is not None:
        sa, ratio, width = st
        ns = -sa
        stalled = not (ns <= a1 <= sa and ns <= a2 <= sa and ns <= a3 <= sa and ns <= a4 <= sa)
    if stalled:
        a = stalled_lift(q1, a1, sa, ratio, width, flat)
        b = stalled_lift(q2, a2, sa, ratio, width, flat)
        cc = stalled_lift(q1, a3, sa, ratio, width, flat)
        d = stalled_lift(q2, a4, sa, ratio, width, flat)
    elif flat:  # below the stall the lift is the model's
        a = q1 * sin(2.0 * a1) * 0.5
        b = q2 * sin(2.0 * a2) * 0.5
        cc = q1 * sin(2.0 * a3) * 0.5
        d = q2 * sin(2.0 * a4) * 0.5
    else:
        a, b, cc, d = q1 * a1, q2 * a2, q1 * a3, q2 * a4
    ac, bd = a + cc, b + d
    thrust = (S2 * (-a - b + cc + d), S2 * (a + b + cc + d), f1e + f2e - drag)
    yaw = km_kf * (f1e * (1.0 - eta) - kappa * f2n) + extra_yaw_nm
    torque = (S2 * (-ac * l1 + bd * l2), S2 * ((-a + cc) * l1 - (-b + d) * l2), yaw)
    return thrust, torque
