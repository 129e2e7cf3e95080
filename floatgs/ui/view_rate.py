"""The view's frame rate gives way to the simulation.

The simulated drone, its loop and the ground station's view share one Python process, and so one
core's worth of interpreter. When the world is heavy (the curtain's cloth) and several browsers watch,
the sum can exceed it; then something has to give, and it must be the view, not the physics: a drone
simulated at 0.9× real time flies a different flight from the one the pilot commands, while a view
at 25 frames a second only looks less smooth. So the render thread asks `ViewRate` once a second
how fast to draw, from the real-time factor the vehicle reports:

- below `LAGGING_RTF` the rate falls to `min_hz` at once: the load that made the simulation lag (a
  heavy phase of the world, browsers joining) is here now, and a fall by steps would keep it lagging
  for the seconds the steps take;
- at `KEEPING_RTF` or above for `RECOVER_S` seconds in a row it rises by `STEP_UP` (up to `max_hz`);
- a vehicle that reports no real-time factor (a real drone over MAVLink: NaN) is drawn at `max_hz`.

The rise is slow and waits for a steady real-time factor; a lag on the way up sends the rate back to
the floor, and it climbs again from there. So a load that comes and goes (the cloth's heavy phase, a
browser joining) costs the view its smoothness for a while rather than the simulation its real time.
"""

from __future__ import annotations

import math

LAGGING_RTF = 0.985  # the vehicle's loop (its RTF over the last 2 s) has fallen behind real time
KEEPING_RTF = 0.995
STEP_UP = 1.25
RECOVER_S = 2.0
DECIDE_EVERY_S = 1.0


class ViewRate:
    """How often the view draws, between `min_hz` and `max_hz`, from the vehicle's real-time factor."""

    def __init__(self, max_hz: float, min_hz: float) -> None:
        if not 0.0 < min_hz <= max_hz:
            raise ValueError(f"ViewRate: need 0 < min_hz <= max_hz, got {min_hz}, {max_hz}")
        self.max_hz, self.min_hz = max_hz, min_hz
        self.hz = max_hz
        self._next_decision_s = -math.inf
        self._keeping_since_s: float | None = None

    @property
    def scale(self) -> float:
        """The rate as a fraction of the full rate (the plots slow down with the 3-D view)."""
        return self.hz / self.max_hz

    def update(self, now_s: float, real_time_factor: float) -> float:
        """The rate to draw at now (Hz); decides at most once per `DECIDE_EVERY_S`."""
        if not math.isfinite(real_time_factor):
            self.hz, self._keeping_since_s = self.max_hz, None
            return self.hz
        if now_s < self._next_decision_s:
            return self.hz
        self._next_decision_s = now_s + DECIDE_EVERY_S
        if real_time_factor < LAGGING_RTF:
            self.hz = self.min_hz
            self._keeping_since_s = None
        elif real_time_factor >= KEEPING_RTF:
            if self._keeping_since_s is None:
                self._keeping_since_s = now_s
            elif now_s - self._keeping_since_s >= RECOVER_S and self.hz < self.max_hz:
                self.hz = min(self.max_hz, self.hz * STEP_UP)
                self._keeping_since_s = now_s
        else:
            self._keeping_since_s = None
        return self.hz
