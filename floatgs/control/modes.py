"""FA ↔ UA mode manager: a switch is a blend over `blend_s`, never a step."""

from __future__ import annotations

from floatgs.vehicle import FlightMode


class ModeManager:
    """Holds the requested mode and the blend factor b (0 = fully-actuated, 1 = underactuated).

    b moves at 1/blend_s per second towards the requested mode; the controller uses the smoothstep
    of b both to slerp the attitude reference (user's ↔ flatness) and to scale the lateral body force,
    so the actuator commands change continuously through a switch.
    """

    def __init__(self, mode: FlightMode = FlightMode.FULLY_ACTUATED, blend_s: float = 1.0) -> None:
        self.blend_s = blend_s
        self.reset(mode)

    def request(self, mode: FlightMode) -> None:
        self.mode = mode
        # b's target, kept as a number: an Enum member lookup costs ~0.5 µs in the control loop
        self.target = 1.0 if mode is FlightMode.UNDERACTUATED else 0.0

    def reset(self, mode: FlightMode) -> None:
        self.request(mode)
        self.b = self.target

    def step(self, dt: float) -> float:
        """Advance the blend; returns the smoothed weight of the UA law in [0, 1]."""
        target = self.target
        if self.b == target:
            return target
        d = dt / self.blend_s
        if self.b < target:
            self.b = min(target, self.b + d)
        elif self.b > target:
            self.b = max(target, self.b - d)
        b = self.b
        return b * b * (3.0 - 2.0 * b)

    def weight_rates(self) -> tuple[float, float]:
        """The UA weight's first and second time derivatives, s = 3b² − 2b³ with ḃ = ±1/blend_s:
        ṡ = 6 b (1 − b) ḃ, s̈ = 6 (1 − 2b) ḃ² (both 0 outside a switch)."""
        b = self.b
        if b == self.target:
            return 0.0, 0.0
        db = (1.0 if self.target > b else -1.0) / self.blend_s
        return 6.0 * b * (1.0 - b) * db, 6.0 * (1.0 - 2.0 * b) * db * db

    @property
    def switching(self) -> bool:
        return 0.0 < self.b < 1.0
