"""What the sliders may ask for: workspace box, feasible static tilt, and parsing typed input.

The tilt limit is an airframe's (`floatgs.control.tilt.TiltLimiter`, re-exported here): the station builds it
from the airframe the vehicle's controller allocates for (`floatgs.vehicle.KnownAirframe`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floatgs.control.tilt import TiltLimiter  # noqa: F401 - the sliders' tilt limit lives with the control laws
from floatgs.vehicle import finite_float as _finite

DEFAULT_WORKSPACE_MIN_M = (-4.0, -4.0, 0.0)  # the empty world's box; its floor is raised by `floored`
DEFAULT_WORKSPACE_MAX_M = (4.0, 4.0, 3.0)


@dataclass(frozen=True)
class Workspace:
    """An axis-aligned box (world metres) the position setpoint must stay in."""

    min_m: tuple[float, float, float] = DEFAULT_WORKSPACE_MIN_M
    max_m: tuple[float, float, float] = DEFAULT_WORKSPACE_MAX_M

    def __post_init__(self) -> None:
        for i, (lo, hi) in enumerate(zip(self.min_m, self.max_m, strict=True)):
            _finite(f"workspace_min_m[{i}]", lo)
            _finite(f"workspace_max_m[{i}]", hi)
            if not lo < hi:
                raise ValueError(f"workspace: min {lo} must be below max {hi} on axis {'xyz'[i]}")

    def floored(self, floor_z_m: float) -> Workspace:
        """The same box with its floor raised to at least `floor_z_m` (the CoM height standing on the
        floor: a setpoint below it would press the drone into the floor)."""
        lo = self.min_m
        return Workspace((lo[0], lo[1], max(lo[2], floor_z_m)), self.max_m)

    def clamp(self, position_m: tuple[float, float, float]) -> tuple[tuple[float, float, float], list[str]]:
        """The position clamped into the box, and the axes that were clamped ("x", "y", "z")."""
        out, clamped = [], []
        for i, v in enumerate(position_m):
            v = _finite("xyz"[i], v)
            c = min(max(v, self.min_m[i]), self.max_m[i])
            if c != v:
                clamped.append("xyz"[i])
            out.append(c)
        return (out[0], out[1], out[2]), clamped




def parse_vector(text: str, length: int, name: str) -> tuple[float, ...]:
    """'1, 2.5, 0.8' → (1.0, 2.5, 0.8); ValueError naming `name` on anything else (NaN and inf too)."""
    parts = [p for p in str(text).replace(";", ",").replace(" ", ",").split(",") if p.strip()]
    if len(parts) != length:
        raise ValueError(f"{name}: expected {length} comma-separated numbers, got {text!r}")
    out = []
    for i, part in enumerate(parts):
        try:
            v = float(part)
        except ValueError as exc:
            raise ValueError(f"{name}[{i}]: {part!r} is not a number") from exc
        if not math.isfinite(v):
            raise ValueError(f"{name}[{i}]: value must be finite, got {part!r}")
        out.append(v)
    return tuple(out)
