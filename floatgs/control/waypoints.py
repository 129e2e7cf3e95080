"""A scene mission as a trajectory: rest-to-rest quintic moves between waypoints, with holds.

Each move from (p0, rpy0) to (p1, rpy1) over T uses s(τ) = 6τ⁵ − 15τ⁴ + 10τ³, τ = t/T:
    p = p0 + Δp s,  v = Δp s'/T,  a = Δp s''/T²,  j = Δp s'''/T³,  snap = Δp s''''/T⁴
and the same blend on roll, pitch, yaw (rate and acceleration feed-forward).
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence

from floatgs.control.trajectories import ZERO, Reference, Vec3, reference_from_fields
from floatgs.vehicle import FlightMode


def _quintic(tau: float) -> tuple[float, float, float, float, float]:
    t2 = tau * tau
    t3 = t2 * tau
    return (t3 * (6.0 * t2 - 15.0 * tau + 10.0), 30.0 * t2 * (tau - 1.0) ** 2,
            60.0 * tau * (2.0 * t2 - 3.0 * tau + 1.0), 60.0 * (6.0 * t2 - 6.0 * tau + 1.0), 720.0 * tau - 360.0)


class WaypointPath:
    """Fly through `waypoints` (objects with position_m, rpy_rad, move_s, hold_s, mode, action).

    `mode` overrides every waypoint's mode ("fa" / "ua") when given; a UA waypoint keeps only its yaw
    (an underactuated drone's roll and pitch follow from its acceleration). `events` lists
    (time_s, action) for the waypoints with an action, at the moment each is reached.
    """

    def __init__(self, waypoints: Sequence, mode: str | FlightMode | None = None) -> None:
        if not waypoints:
            raise ValueError("waypoints: need at least one")
        self.segments: list[tuple[float, float, float, Vec3, Vec3, Vec3, Vec3, FlightMode]] = []
        self.events: list[tuple[float, str]] = []
        t = 0.0
        prev_p, prev_r = tuple(waypoints[0].position_m), tuple(waypoints[0].rpy_rad)
        for w in waypoints:
            m = FlightMode.parse(mode if mode is not None else w.mode)
            p1, r1 = tuple(w.position_m), tuple(w.rpy_rad)
            if m is FlightMode.UNDERACTUATED:  # UA takes roll and pitch from flatness: only yaw is free
                r1 = (0.0, 0.0, r1[2])
            self.segments.append((t, w.move_s, w.hold_s, prev_p, p1, prev_r, r1, m))
            t += w.move_s
            if w.action:
                self.events.append((t, w.action))
            t += w.hold_s
            prev_p, prev_r = p1, r1
        self.duration_s = t
        self._starts = [s[0] for s in self.segments]
        self._holds = [Reference(s[4], rpy=s[6], mode=s[7]) for s in self.segments]
        self._drpy = [(s[6][0] - s[5][0], s[6][1] - s[5][1], math.remainder(s[6][2] - s[5][2], 2.0 * math.pi))
                      for s in self.segments]

    def sample(self, t: float) -> Reference:
        i = bisect.bisect_right(self._starts, t) - 1
        if i < 0:
            i = 0
        t0, move, _hold, p0, p1, r0, r1, mode = self.segments[i]
        dt = t - t0
        if move <= 0.0 or dt >= move:
            return self._holds[i]
        tau = dt / move if dt > 0.0 else 0.0
        s, s1, s2, s3, s4 = _quintic(tau)
        k1 = 1.0 / move
        k2, k3 = k1 * k1, k1 * k1 * k1
        c1, c2, c3, c4 = s1 * k1, s2 * k2, s3 * k3, s4 * k2 * k2
        dx, dy, dz = p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]
        ra, rb, rc = self._drpy[i]
        return reference_from_fields((
            (p0[0] + dx * s, p0[1] + dy * s, p0[2] + dz * s),
            (dx * c1, dy * c1, dz * c1), (dx * c2, dy * c2, dz * c2), (dx * c3, dy * c3, dz * c3),
            (dx * c4, dy * c4, dz * c4),
            (r0[0] + ra * s, r0[1] + rb * s, r0[2] + rc * s), (ra * c1, rb * c1, rc * c1),
            (ra * c2, rb * c2, rc * c2), mode))

    def active(self, t: float, on: str, off: str) -> bool:
        """Whether the last of the `on` / `off` events up to time t was `on`."""
        state = False
        for te, action in self.events:
            if te > t:
                break
            if action == on:
                state = True
            elif action == off:
                state = False
        return state

    def event_time(self, action: str) -> float:
        for te, a in self.events:
            if a == action:
                return te
        return math.nan


__all__ = ["WaypointPath", "ZERO"]
