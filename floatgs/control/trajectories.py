"""Reference trajectories: small objects whose `sample(t)` returns a `Reference`.

A reference carries position with its derivatives up to snap (for the flatness feed-forward) and an
attitude (ZYX roll, pitch, yaw) with its first two derivatives (for the rate and angular-acceleration
feed-forward), plus the flight mode the trajectory asks for.
"""

from __future__ import annotations

import bisect
import math
from dataclasses import dataclass
from typing import NamedTuple

from floatgs.control.so3 import Vec3, vec3
from floatgs.records import record_maker
from floatgs.vehicle import FlightMode

ZERO: Vec3 = (0.0, 0.0, 0.0)


class Reference(NamedTuple):
    position: Vec3
    velocity: Vec3 = ZERO
    acceleration: Vec3 = ZERO
    jerk: Vec3 = ZERO
    snap: Vec3 = ZERO
    rpy: Vec3 = ZERO
    rpy_rate: Vec3 = ZERO
    rpy_acc: Vec3 = ZERO
    mode: FlightMode | None = None  # None: keep whatever mode the vehicle is in


reference_from_fields = record_maker(Reference)  # all nine fields in one tuple: the loop's fast path


class Hold:
    """Hold one position and attitude."""

    def __init__(self, position: Vec3, rpy: Vec3 = ZERO, mode: FlightMode | None = None,
                 duration_s: float = math.inf) -> None:
        self.reference = Reference(vec3(position), rpy=vec3(rpy), mode=mode)
        self.duration_s = duration_s

    def sample(self, t: float) -> Reference:
        return self.reference


# --- phase-scheduled figure-8 -------------------------------------------------------------------

def _smoother(tau: float) -> tuple[float, float, float, float, float]:
    """Integral, value and first three derivatives of s(τ) = 6τ⁵ − 15τ⁴ + 10τ³ (C² ramp 0 → 1)."""
    t2, t3 = tau * tau, tau * tau * tau
    integral = t3 * (tau * tau * tau - 3.0 * t2 + 2.5 * tau)
    s = t3 * (6.0 * t2 - 15.0 * tau + 10.0)
    s1 = 30.0 * t2 * (tau - 1.0) ** 2
    s2 = 60.0 * tau * (2.0 * t2 - 3.0 * tau + 1.0)
    s3 = 60.0 * (6.0 * t2 - 6.0 * tau + 1.0)
    return integral, s, s1, s2, s3


@dataclass(frozen=True)
class _Leg:
    t0: float
    duration: float
    phase0: float
    rate0: float
    rate1: float
    mode: FlightMode | None


class PhaseSchedule:
    """A phase φ(t) built from legs: smooth rate ramps and constant-rate cruises to a target phase."""

    def __init__(self) -> None:
        self.legs: list[_Leg] = []
        self.t, self.phase, self.rate = 0.0, 0.0, 0.0
        self._starts: list[float] = []  # set by finish()
        self._leg: _Leg | None = None

    def ramp(self, rate: float, duration_s: float, mode: FlightMode | None = None) -> PhaseSchedule:
        leg = _Leg(self.t, duration_s, self.phase, self.rate, rate, mode)
        self.legs.append(leg)
        self.t += duration_s
        self.phase += duration_s * (self.rate + 0.5 * (rate - self.rate))
        self.rate = rate
        return self

    def cruise_to(self, phase: float, mode: FlightMode | None = None) -> PhaseSchedule:
        if self.rate <= 0 or phase < self.phase:
            raise ValueError(f"cruise_to: cannot reach phase {phase:.3f} from {self.phase:.3f}")
        duration = (phase - self.phase) / self.rate
        self.legs.append(_Leg(self.t, duration, self.phase, self.rate, self.rate, mode))
        self.t += duration
        self.phase = phase
        return self

    def cruise_for(self, duration_s: float, mode: FlightMode | None = None) -> PhaseSchedule:
        return self.cruise_to(self.phase + self.rate * duration_s, mode)

    @property
    def starts(self) -> list[float]:
        return [leg.t0 for leg in self.legs]

    def sample(self, t: float) -> tuple[float, float, float, float, float, FlightMode | None]:
        """φ, φ̇, φ̈, φ⃛, φ⁗ and the leg's mode at time t (clamped to the schedule)."""
        if t <= 0.0:
            leg = self.legs[0]
            return leg.phase0, leg.rate0, 0.0, 0.0, 0.0, leg.mode
        if self._leg is None:
            raise RuntimeError("PhaseSchedule.sample: call finish() first")
        leg = self._leg
        dt = t - leg.t0
        if not 0.0 <= dt < leg.duration:  # time moved to another leg (usually the next one)
            self._leg = leg = self.legs[bisect.bisect_right(self._starts, t) - 1]
            dt = t - leg.t0
        if dt >= leg.duration:  # past the end
            return self.phase, self.rate, 0.0, 0.0, 0.0, leg.mode
        dr = leg.rate1 - leg.rate0
        if dr == 0.0:
            return leg.phase0 + leg.rate0 * dt, leg.rate0, 0.0, 0.0, 0.0, leg.mode
        T = leg.duration
        integral, s, s1, s2, s3 = _smoother(dt / T)
        return (leg.phase0 + leg.rate0 * dt + dr * T * integral, leg.rate0 + dr * s,
                dr * s1 / T, dr * s2 / (T * T), dr * s3 / (T * T * T), leg.mode)

    def finish(self) -> PhaseSchedule:
        self._starts = self.starts
        self._leg = self.legs[0]
        return self


def lemniscate_limits(amplitude_m: float) -> tuple[float, float]:
    """max |p'(φ)| and max |p''(φ)| of x = A sin φ, y = (A/2) sin 2φ (per unit phase rate)."""
    n = 4000
    acc = max(math.hypot(math.sin(2 * math.pi * i / n), 2 * math.sin(4 * math.pi * i / n)) for i in range(n))
    return math.sqrt(2.0) * amplitude_m, acc * amplitude_m


def lemniscate_rate(amplitude_m: float, vmax_m_s: float, amax_m_s2: float) -> float:
    """The phase rate at which the figure-8 of `amplitude_m` meets both speed and acceleration limits."""
    vel, acc = lemniscate_limits(amplitude_m)
    return min(vmax_m_s / vel, math.sqrt(amax_m_s2 / acc))


def lemniscate_amplitude(vmax_m_s: float, amax_m_s2: float) -> float:
    """The figure-8 amplitude at which vmax and amax are reached together."""
    vel, acc = lemniscate_limits(1.0)
    return acc * vmax_m_s**2 / (vel**2 * amax_m_s2)


class Figure8:
    """Lemniscate x = A sin φ, y = (A/2) sin 2φ about `center` in the horizontal plane, φ from a schedule.

    Derivatives by the chain rule (p' = dp/dφ):
        v = p'φ̇,  a = p''φ̇² + p'φ̈,  j = p'''φ̇³ + 3p''φ̇φ̈ + p'φ⃛,
        s = p''''φ̇⁴ + 6p'''φ̇²φ̈ + p''(3φ̈² + 4φ̇φ⃛) + p'φ⁗
    """

    def __init__(self, amplitude_m: float, schedule: PhaseSchedule, center: Vec3 = (0.0, 0.0, 1.0),
                 rpy: Vec3 = ZERO) -> None:
        self.A = amplitude_m
        self.schedule = schedule.finish()
        self.center = center
        self.rpy = rpy
        self.duration_s = schedule.t

    @classmethod
    def constant(cls, vmax_m_s: float, amax_m_s2: float, laps: float = 2.0, ramp_s: float = 5.0,
                 center: Vec3 = (0.0, 0.0, 1.0), mode: FlightMode | None = None) -> Figure8:
        """A figure-8 scaled to vmax/amax, flown `laps` times between smooth start and stop ramps."""
        amp = lemniscate_amplitude(vmax_m_s, amax_m_s2)
        w = lemniscate_rate(amp, vmax_m_s, amax_m_s2)
        ramp_s = min(ramp_s, math.pi * laps / w)  # each ramp takes at most a quarter of the phase
        sched = PhaseSchedule().ramp(w, ramp_s, mode)
        end = 2.0 * math.pi * laps
        sched.cruise_to(end - 0.5 * w * ramp_s, mode).ramp(0.0, ramp_s, mode)
        return cls(amp, sched, center)

    def sample(self, t: float) -> Reference:
        ph, r1, r2, r3, r4, mode = self.schedule.sample(t)
        A = self.A
        s1, c1 = math.sin(ph), math.cos(ph)
        s2, c2 = math.sin(2.0 * ph), math.cos(2.0 * ph)
        # dⁿp/dφⁿ for x and y
        x0, x1, x2, x3, x4 = A * s1, A * c1, -A * s1, -A * c1, A * s1
        y0, y1, y2, y3, y4 = 0.5 * A * s2, A * c2, -2.0 * A * s2, -4.0 * A * c2, 8.0 * A * s2
        r1s = r1 * r1
        kj2, ks3, ks2 = 3.0 * r1 * r2, 6.0 * r1s * r2, 3.0 * r2 * r2 + 4.0 * r1 * r3
        cx, cy, cz = self.center
        return reference_from_fields((
            (cx + x0, cy + y0, cz),
            (x1 * r1, y1 * r1, 0.0),
            (x2 * r1s + x1 * r2, y2 * r1s + y1 * r2, 0.0),
            (x3 * r1s * r1 + x2 * kj2 + x1 * r3, y3 * r1s * r1 + y2 * kj2 + y1 * r3, 0.0),
            (x4 * r1s * r1s + x3 * ks3 + x2 * ks2 + x1 * r4, y4 * r1s * r1s + y3 * ks3 + y2 * ks2 + y1 * r4, 0.0),
            self.rpy, ZERO, ZERO, mode))


def bimodal_figure8(center: Vec3 = (0.0, 0.0, 1.0), fa_vmax: float = 1.5, fa_amax: float = 0.7,
                    ua_vmax: float = 3.0, ua_amax: float = 3.0, fa_laps: int = 1, ua_laps: int = 2,
                    ramp_s: float = 5.0, speed_change_s: float = 4.0, blend_s: float = 1.0) -> Figure8:
    """The paper's bi-modal figure-8 (Fig. 7).

    One lemniscate, sized so the UA limits are met together (the FA limits then hold at a slower rate):
    start from rest in FA, fly `fa_laps` FA laps with the attitude held at zero, switch to UA at the
    centre crossing (where the reference acceleration vanishes) and speed up, fly `ua_laps` UA laps,
    slow down, switch back to FA at a centre crossing and come to rest at the centre after one more
    FA lap.
    """
    FA, UA = FlightMode.FULLY_ACTUATED, FlightMode.UNDERACTUATED
    amp = lemniscate_amplitude(ua_vmax, ua_amax)
    w_fa = lemniscate_rate(amp, fa_vmax, fa_amax)
    w_ua = lemniscate_rate(amp, ua_vmax, ua_amax)
    two_pi = 2.0 * math.pi
    # small figure-8s turn fast: keep each ramp within a quarter lap of phase
    ramp_s = min(ramp_s, math.pi * fa_laps / w_fa)
    speed_change_s = min(speed_change_s, math.pi * ua_laps / (w_fa + w_ua))
    s = PhaseSchedule().ramp(w_fa, ramp_s, FA)
    s.cruise_to(two_pi * fa_laps, FA)
    s.cruise_for(blend_s, UA)  # the switch, at constant speed through the centre
    s.ramp(w_ua, speed_change_s, UA)
    s.cruise_to(two_pi * (fa_laps + ua_laps) - 0.5 * (w_ua + w_fa) * speed_change_s, UA)
    s.ramp(w_fa, speed_change_s, UA)  # ends on a centre crossing, phase 2π(fa_laps + ua_laps)
    s.cruise_for(blend_s, FA)  # switch back at the centre
    end = 2.0 * math.pi * (fa_laps + ua_laps + 1)
    s.cruise_to(end - 0.5 * w_fa * ramp_s, FA).ramp(0.0, ramp_s, FA)
    return Figure8(amp, s, center)


# --- attitude sine ------------------------------------------------------------------------------

class AttitudeSine:
    """Hover attitude tracking (paper Fig. 8): ±amplitude sines at `omega` on roll, then pitch.

    First half: each axis in turn, the sine holds every peak for `hold_s` (π/2 s in the paper).
    Second half: each axis in turn, the sine runs continuously. Position stays at `position`.
    """

    def __init__(self, position: Vec3 = (0.0, 0.0, 1.0), amplitude_rad: float = math.radians(20.0),
                 omega_rad_s: float = 1.5, cycles: int = 2, hold_s: float = math.pi / 2,
                 axes: tuple[int, ...] = (0, 1), settle_s: float = 1.0) -> None:
        self.position = vec3(position)
        self.A, self.w = amplitude_rad, omega_rad_s
        # Pieces: (t0, duration, axis, phase0, moving). A moving piece advances the sine's phase.
        self.pieces: list[tuple[float, float, int, float, bool]] = []
        t = settle_s
        quarter = 0.5 * math.pi / omega_rad_s
        for axis in axes:  # held peaks
            phase = 0.0
            for _ in range(cycles):
                for k in range(4):
                    self.pieces.append((t, quarter, axis, phase, True))
                    t += quarter
                    phase += 0.5 * math.pi
                    if k in (0, 2):  # at a peak
                        self.pieces.append((t, hold_s, axis, phase, False))
                        t += hold_s
        for axis in axes:  # continuous
            period = 2.0 * math.pi / omega_rad_s
            self.pieces.append((t, cycles * period, axis, 0.0, True))
            t += cycles * period
        self.duration_s = t + settle_s
        self._starts = [p[0] for p in self.pieces]

    def sample(self, t: float) -> Reference:
        i = bisect.bisect_right(self._starts, t) - 1
        ang = [0.0, 0.0, 0.0]
        rate = [0.0, 0.0, 0.0]
        acc = [0.0, 0.0, 0.0]
        if i >= 0:
            t0, dur, axis, phase0, moving = self.pieces[i]
            dt = min(t - t0, dur)
            if t - t0 <= dur:
                ph = phase0 + (self.w * dt if moving else 0.0)
                ang[axis] = self.A * math.sin(ph)
                if moving:
                    rate[axis] = self.A * self.w * math.cos(ph)
                    acc[axis] = -self.A * self.w * self.w * math.sin(ph)
        return Reference(self.position, rpy=vec3(ang), rpy_rate=vec3(rate), rpy_acc=vec3(acc),
                         mode=FlightMode.FULLY_ACTUATED)


# --- setpoint shaping for interactive flight ------------------------------------------------------

class SetpointFilter:
    """Turns step setpoints (sliders) into a smooth, feasible reference.

    Per axis a critically damped second-order filter with its velocity and acceleration clamped;
    the attitude moves towards its target at a bounded rate. Stepped by the loop at the control rate.
    """

    def __init__(self, position: Vec3, rpy: Vec3 = ZERO, vmax_m_s: float = 1.0, amax_m_s2: float = 1.5,
                 omega_rad_s: float = 2.5, att_rate_rad_s: float = 0.8) -> None:
        self.vmax, self.amax, self.w, self.att_rate = vmax_m_s, amax_m_s2, omega_rad_s, att_rate_rad_s
        self.reset(position, rpy)

    def reset(self, position: Vec3, rpy: Vec3 = ZERO) -> None:
        """Start again at rest at `position`, `rpy`, with that as the target."""
        self.p = list(position)
        self.v = [0.0, 0.0, 0.0]
        self.a = [0.0, 0.0, 0.0]
        self.rpy = list(rpy)
        self.rpy_rate = [0.0, 0.0, 0.0]
        self.target_p = list(position)
        self.target_rpy = list(rpy)

    def set_target(self, position: Vec3, rpy: Vec3) -> None:
        self.target_p = list(position)
        self.target_rpy = list(rpy)

    def step(self, dt: float) -> Reference:
        w, vmax, amax = self.w, self.vmax, self.amax
        for i in range(3):
            v_des = (self.target_p[i] - self.p[i]) * w * 0.5
            v_des = max(-vmax, min(vmax, v_des))
            a = max(-amax, min(amax, (v_des - self.v[i]) * 2.0 * w))
            self.a[i] = a
            self.v[i] += a * dt
            self.p[i] += self.v[i] * dt
        step = self.att_rate * dt
        for i in range(3):
            err = self.target_rpy[i] - self.rpy[i]
            if i == 2:
                err = math.remainder(err, 2.0 * math.pi)
            d = max(-step, min(step, err))
            self.rpy_rate[i] = d / dt
            self.rpy[i] += d
        p, v, acc, r, rr = self.p, self.v, self.a, self.rpy, self.rpy_rate
        return Reference((p[0], p[1], p[2]), (v[0], v[1], v[2]), (acc[0], acc[1], acc[2]), rpy=(r[0], r[1], r[2]),
                         rpy_rate=(rr[0], rr[1], rr[2]))
