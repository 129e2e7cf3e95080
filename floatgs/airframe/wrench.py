"""FLOAT wrench map u → (T_B, τ_B), the paper's mixer, and the saturation-aware allocation.

Actuators u = (f1, f2, θ1, θ2, δ1, δ2). Plain floats throughout: these run every physics step.

Surface lift, with q1 = Kcs f1 (upper surfaces, upper rotor's flow) and q2 = Kcs (f1+f2) (lower):
    linear:      F = q θ
    flat plate:  F = q sin(2θ)/2, with a drag q sin²θ along -z_B (the thrust loss)
Body wrench (s = √2/2, a = Fθ1, b = Fθ2, c = Fδ1, d = Fδ2):
    T_B = [ s(-a-b+c+d),  s(a+b+c+d),  f1+f2 - drag ]
    τ_B = [ s(-(a+c) l1 + (b+d) l2),  s((-a+c) l1 - (-b+d) l2),  (kM/kF)(f1-f2) ]
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

from floatgs.airframe.params import AirframeParams
from floatgs.records import record_maker

S2 = math.sqrt(0.5)
SQRT2 = math.sqrt(2.0)

Wrench = tuple[tuple[float, float, float], tuple[float, float, float]]


def surface_lift(q: float, angle_rad: float, flat_plate: bool) -> float:
    """Lift of one control surface in a jet of strength q = Kcs·f (N/rad)."""
    return q * math.sin(2.0 * angle_rad) * 0.5 if flat_plate else q * angle_rad


def surface_angle(q: float, lift_n: float, flat_plate: bool) -> float:
    """Inverse of `surface_lift`: the deflection giving `lift_n` (|lift| ≤ q/2 for the flat plate)."""
    if flat_plate:
        r = 2.0 * lift_n / q
        return 0.5 * math.asin(1.0 if r > 1.0 else -1.0 if r < -1.0 else r)
    return lift_n / q


def body_wrench(f1: float, f2: float, th1: float, th2: float, de1: float, de2: float,
                kcs: float, l1: float, l2: float, km_kf: float, flat_plate: bool) -> Wrench:
    """Forward wrench map u → (T_B, τ_B) in the body frame (N, N m)."""
    q1 = kcs * f1
    q2 = kcs * (f1 + f2)
    if flat_plate:
        a = q1 * math.sin(2.0 * th1) * 0.5
        b = q2 * math.sin(2.0 * th2) * 0.5
        c = q1 * math.sin(2.0 * de1) * 0.5
        d = q2 * math.sin(2.0 * de2) * 0.5
        s1, s2, s3, s4 = math.sin(th1), math.sin(th2), math.sin(de1), math.sin(de2)
        drag = q1 * (s1 * s1 + s3 * s3) + q2 * (s2 * s2 + s4 * s4)
    else:
        a, b, c, d = q1 * th1, q2 * th2, q1 * de1, q2 * de2
        drag = 0.0
    thrust = (S2 * (-a - b + c + d), S2 * (a + b + c + d), f1 + f2 - drag)
    torque = (S2 * (-(a + c) * l1 + (b + d) * l2), S2 * ((-a + c) * l1 - (-b + d) * l2), km_kf * (f1 - f2))
    return thrust, torque


def body_wrench_of(u: Sequence[float], params: AirframeParams) -> Wrench:
    """`body_wrench` of u = (f1, f2, θ1, θ2, δ1, δ2) with the constants taken from `params`."""
    s = params.surfaces
    f1, f2, th1, th2, de1, de2 = u
    return body_wrench(f1, f2, th1, th2, de1, de2, s.kcs_per_rad, s.l1_m, s.l2_m, params.rotors.km_over_kf_m,
                       s.flat_plate)


def mix(thrust: tuple[float, float, float], torque: tuple[float, float, float],
        kcs: float, l1: float, l2: float, km_kf: float) -> tuple[float, float, float, float, float, float]:
    """The paper's closed-form mixer (T_B, τ_B) → u for the linear lift model (no limits).

        f1 = ½(Tz + τz/c)   f2 = ½(Tz − τz/c)   c = kM/kF
        θ1 = √2(−Tx l2 + Ty l2 − τx − τy) / (Kcs (l1+l2)(Tz + τz/c))
        θ2 = √2(−Tx l1 + Ty l1 + τx + τy) / (2 Kcs (l1+l2) Tz)
        δ1 = √2( Tx l2 + Ty l2 − τx + τy) / (Kcs (l1+l2)(Tz + τz/c))
        δ2 = √2( Tx l1 + Ty l1 + τx − τy) / (2 Kcs (l1+l2) Tz)
    Singular at f1 = 0 or Tz = 0; use `allocate_wrench` in flight.
    """
    tx, ty, tz = thrust
    ux, uy, uz = torque
    up = tz + uz / km_kf
    den1 = kcs * (l1 + l2) * up
    den2 = 2.0 * kcs * (l1 + l2) * tz
    return (0.5 * up, 0.5 * (tz - uz / km_kf),
            SQRT2 * (-tx * l2 + ty * l2 - ux - uy) / den1,
            SQRT2 * (-tx * l1 + ty * l1 + ux + uy) / den2,
            SQRT2 * (tx * l2 + ty * l2 - ux + uy) / den1,
            SQRT2 * (tx * l1 + ty * l1 + ux - uy) / den2)


class Allocation(NamedTuple):
    """Result of an allocation: the actuator command and how far it had to give way."""

    u: tuple[float, float, float, float, float, float]
    lateral_scale: float  # 1 = full lateral force, < 1 = reduced to stay within the servos
    saturated: bool
    saturation: str  # comma-separated limits that bound: thrust, yaw, lateral, torque


_new_allocation = record_maker(Allocation)


class Allocator:
    """Saturation-aware allocation (T_B, τ_B) → u with the constants of one airframe.

    Priority when infeasible: collective thrust, then roll/pitch torque, then lateral force, then yaw
    torque. Lateral force is given up by one common scale k (its direction is kept). Never NaN: every
    division is by a rotor thrust of at least `thrust_min_n`.

    With the flat-plate model the surfaces' drag takes thrust away; the rotors make it up by solving
    total = Tz + drag(total) by fixed-point passes (|d drag/d total| ≈ 0.1). In the control loop one
    pass per tick from the previous tick's drag (warm start) suffices; a cold call takes `passes` = 4.
    """

    def __init__(self, params: AirframeParams, passes: int = 1) -> None:
        s, r = params.surfaces, params.rotors
        self.kcs, self.l1, self.l2 = s.kcs_per_rad, s.l1_m, s.l2_m
        self.km_kf = r.km_over_kf_m
        self.flat_plate = s.flat_plate
        self.fmin, self.fmax = r.thrust_min_n, r.thrust_max_n
        self.limit_rad = s.servo_limit_rad
        self.lift_per_q = surface_lift(1.0, self.limit_rad, self.flat_plate)  # max lift / q
        self.passes = passes if self.flat_plate else 1
        self._drag_guess = 0.0  # surfaces' thrust loss of the previous call
        inv_l = 1.0 / (self.l1 + self.l2)
        # what every call needs, unpacked at once: range of the rotor sum, pair split weights, ...
        self._consts = (2.0 * self.fmin, 2.0 * self.fmax, self.l2 * inv_l, self.l1 * inv_l, S2 * inv_l,
                        1.0 / self.km_kf, self.kcs, self.lift_per_q, self.flat_plate, self.passes)

    def allocate(self, tx: float, ty: float, tz: float, ux: float, uy: float, uz: float) -> Allocation:
        if not (math.isfinite(tx + ty + tz + ux + uy + uz)):
            raise ValueError(f"allocate_wrench: non-finite wrench demand T={(tx, ty, tz)}, tau={(ux, uy, uz)}")
        fmin2, fmax2, w2, w1, s2_inv_l, inv_kmkf, kcs, lift_per_q, flat, passes = self._consts
        thrust_flag = yaw_flag = clipped = False
        # Pair forces and moments: θ-pair pushes along (−1, 1)/√2, δ-pair along (1, 1)/√2; each pair
        # splits as upper = (P l2 − M)/(l1+l2), lower = (P l1 + M)/(l1+l2).
        p_th, p_de = (ty - tx) * S2, (tx + ty) * S2
        m_th, m_de = (ux + uy) * s2_inv_l, (ux - uy) * s2_inv_l
        dz0 = uz * inv_kmkf  # f1 − f2 asked for
        drag = self._drag_guess
        for _ in range(passes):
            total = tz + drag
            if total < fmin2:
                total, thrust_flag = fmin2, True
            elif total > fmax2:
                total, thrust_flag = fmax2, True
            dz = dz0
            lo = fmin2 - total if total < 0.5 * (fmin2 + fmax2) else total - fmax2
            hi = -lo
            if dz < lo:
                dz, yaw_flag = lo, True
            elif dz > hi:
                dz, yaw_flag = hi, True
            f1 = 0.5 * (total + dz)
            q1 = kcs * f1
            q2 = kcs * total
            lim1 = q1 * lift_per_q
            lim2 = q2 * lift_per_q
            a = p_th * w2 - m_th
            b = p_th * w1 + m_th
            c = p_de * w2 - m_de
            d = p_de * w1 + m_de
            k = 1.0
            if not (-lim1 <= a <= lim1 and -lim2 <= b <= lim2 and -lim1 <= c <= lim1 and -lim2 <= d <= lim2):
                # Largest k in [0, 1] scaling the lateral pair forces that keeps every lift in its limit.
                k = _lateral_scale(((p_th * w2, -m_th, lim1), (p_th * w1, m_th, lim2),
                                    (p_de * w2, -m_de, lim1), (p_de * w1, m_de, lim2)))
                a = k * p_th * w2 - m_th
                b = k * p_th * w1 + m_th
                c = k * p_de * w2 - m_de
                d = k * p_de * w1 + m_de
                tol1, tol2 = lim1 * (1.0 + 1e-9), lim2 * (1.0 + 1e-9)
                if abs(a) > tol1 or abs(c) > tol1 or abs(b) > tol2 or abs(d) > tol2:
                    clipped = True  # torque alone exceeds the surfaces: clip, the attitude loop will see it
                    a, c = _clip(a, lim1), _clip(c, lim1)
                    b, d = _clip(b, lim2), _clip(d, lim2)
            if flat:
                # |2F/q| ≤ sin(2 θ_max) < 1 here, so asin is safe
                th1 = 0.5 * math.asin(2.0 * a / q1)
                th2 = 0.5 * math.asin(2.0 * b / q2)
                de1 = 0.5 * math.asin(2.0 * c / q1)
                de2 = 0.5 * math.asin(2.0 * d / q2)
                s1, s2, s3, s4 = math.sin(th1), math.sin(th2), math.sin(de1), math.sin(de2)
                drag = q1 * (s1 * s1 + s3 * s3) + q2 * (s2 * s2 + s4 * s4)
            else:
                th1, th2, de1, de2 = a / q1, b / q2, c / q1, d / q2
        self._drag_guess = drag
        if not (thrust_flag or yaw_flag or clipped or k < 1.0 - 1e-9):
            # every lift within its limit, so every angle is within the servo range
            return _new_allocation(((f1, total - f1, th1, th2, de1, de2), 1.0, False, ""))
        lim = self.limit_rad
        u = (f1, total - f1, _clip(th1, lim), _clip(th2, lim), _clip(de1, lim), _clip(de2, lim))
        flags = [name for name, on in (("lateral", k < 1.0 - 1e-9), ("thrust", thrust_flag),
                                       ("torque", clipped), ("yaw", yaw_flag)) if on]
        return Allocation(u, k, True, ",".join(flags))


def allocate_wrench(thrust: tuple[float, float, float], torque: tuple[float, float, float],
                    params: AirframeParams) -> Allocation:
    """Saturation-aware allocation of a body wrench for `params` (see `Allocator`), from cold."""
    return Allocator(params, passes=4).allocate(*thrust, *torque)


def _lateral_scale(constraints: tuple[tuple[float, float, float], ...]) -> float:
    """Largest k in [0, 1] with |alpha k + beta| ≤ limit for every (alpha, beta, limit); 0 when a
    beta alone breaks its limit (the torque then has to be clipped)."""
    k = 1.0
    for alpha, beta, limit in constraints:
        if abs(beta) >= limit:
            return 0.0
        if alpha > 1e-12:
            k = min(k, (limit - beta) / alpha)
        elif alpha < -1e-12:
            k = min(k, (limit + beta) / -alpha)
    return max(k, 0.0)


def _clip(x: float, lim: float) -> float:
    return lim if x > lim else -lim if x < -lim else x
