"""The body wrench of the hardware plant: the model's wrench map (`wrench.body_wrench`) with each
rotor's thrust scaled (battery, ground effect), the lower rotor in the upper one's wake, every vane's
incidence shifted by the crossflow, stalled vane lift, swirl recovery and the rotors' inertia on yaw.

With s1 = s2 = 1, no incidence shift, no stall, η = ε = 0, κ = 1 and no extra yaw it is `body_wrench`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from math import sin
from typing import Any, NamedTuple

from floatgs.airframe.rotor_effects import stalled_lift
from floatgs.airframe.wrench import S2, Wrench

ZERO3 = (0.0, 0.0, 0.0)
HeldTerms = tuple[float, ...]  # a tick's: s1, s2, four incidence shifts, held force and torque (12)
WrenchTerms = tuple[Any, ...]  # `wrench_terms` (11)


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


def wrench_terms(c: HardwareWrenchConstants) -> WrenchTerms:
    """The airframe's part of `substep_wrench`, computed once: 1 − ε, Kcs, flat plate, the stall
    (angle, post-stall ratio, transition; an infinite angle when the vanes do not stall), l1, l2,
    kM/kF, 1 − η and κ."""
    stall = c.stall if c.stall is not None else (math.inf, 1.0, 1.0)
    return (1.0 - c.lower_thrust_loss, c.kcs, c.flat_plate, *stall, c.l1, c.l2, c.km_kf, 1.0 - c.stator_recovery,
            c.lower_torque_ratio)


def substep_wrench(u: Sequence[float], held: HeldTerms, terms: WrenchTerms, extra_yaw_nm: float) -> Wrench:
    """(T_B, τ_B) of the actuator state u = (f1, f2, θ1, θ2, δ1, δ2), with a control tick's held
    terms (s1, s2, Δθ1, Δθ2, Δδ1, Δδ2, then a body force and torque added to the wrench: the air's) and
    the airframe's `wrench_terms`: effective thrusts f1' = s1 f1, f2' = (1 − ε) s2 f2, jets q1 = Kcs f1',
    q2 = Kcs (f1' + f2'), vane angles α = servo angle + incidence shift, lift L(q, α) (stalled or the
    model's), the vanes' drag q sin²α along −z_B, yaw (kM/kF)(f1'(1 − η) − κ s2 f2) + extra.

    It runs every physics step: what changes slower arrives in two flat tuples, unpacked once."""
    f1, f2, th1, th2, de1, de2 = u
    s1, s2, i1, i2, i3, i4, gx, gy, gz, hx, hy, hz = held
    keep, kcs, flat, sa, ratio, width, l1, l2, km_kf, kept_yaw, kappa = terms
    f1e = s1 * f1
    f2n = s2 * f2
    f2e = f2n * keep
    q1 = kcs * f1e
    q2 = kcs * (f1e + f2e)
    a1, a2, a3, a4 = th1 + i1, th2 + i2, de1 + i3, de2 + i4
    if flat:
        x1, x2, x3, x4 = sin(a1), sin(a2), sin(a3), sin(a4)
        drag = q1 * (x1 * x1 + x3 * x3) + q2 * (x2 * x2 + x4 * x4)
    else:
        drag = 0.0
    ns = -sa
    if not (ns <= a1 <= sa and ns <= a2 <= sa and ns <= a3 <= sa and ns <= a4 <= sa):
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
    yaw = km_kf * (f1e * kept_yaw - kappa * f2n) + extra_yaw_nm
    return ((S2 * (-a - b + cc + d) + gx, S2 * (a + b + cc + d) + gy, f1e + f2e - drag + gz),
            (S2 * (-ac * l1 + bd * l2) + hx, S2 * ((-a + cc) * l1 - (-b + d) * l2) + hy, yaw + hz))


def hardware_wrench(f1: float, f2: float, th1: float, th2: float, de1: float, de2: float,
                    s1: float, s2: float, incidence: tuple[float, float, float, float], extra_yaw_nm: float,
                    c: HardwareWrenchConstants) -> Wrench:
    """(T_B, τ_B) of the actuators alone (`substep_wrench` with no held force or torque): effective
    thrusts f1' = s1 f1, f2' = (1 − ε) s2 f2, jets q1 = Kcs f1', q2 = Kcs (f1' + f2'), vane angles
    α = servo angle + incidence shift, lift L(q, α) (stalled or the model's), the vanes' drag
    q sin²α along −z_B, and yaw (kM/kF)(f1'(1 − η) − κ s2 f2) + extra."""
    return substep_wrench((f1, f2, th1, th2, de1, de2), (s1, s2, *incidence, *ZERO3, *ZERO3), wrench_terms(c),
                          extra_yaw_nm)
