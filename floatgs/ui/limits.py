"""What the sliders may ask for: workspace box, feasible static tilt, and parsing typed input.

The tilt limit comes from the airframe: hovering in place at roll φ, pitch θ needs the body force
T_B = m g Rᵀ e_z = m g (−sin θ, sin φ cos θ, cos φ cos θ) (yaw does not change it) with zero torque.
The attitude is feasible when `Allocator.allocate` meets `margin`·(lateral part) of that force
without saturating; `margin` > 1 keeps a reserve for the position and attitude loops (a drone held
exactly at the static limit drifts as soon as it is disturbed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floatgs.airframe.params import AirframeParams, load_airframe
from floatgs.airframe.wrench import Allocator
from floatgs.constants import GRAVITY_M_S2

DEFAULT_WORKSPACE_MIN_M = (-4.0, -4.0, 0.0)  # the empty world's box; its floor is raised by `floored`
DEFAULT_WORKSPACE_MAX_M = (4.0, 4.0, 3.0)


def _finite(name: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name}: expected a number, got {value!r}") from exc
    if not math.isfinite(v):
        raise ValueError(f"{name}: value must be finite, got {value!r}")
    return v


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


class TiltLimiter:
    """Feasible static roll/pitch of one airframe (see the module docstring)."""

    def __init__(self, params: AirframeParams | None = None, margin: float = 1.2) -> None:
        if not margin >= 1.0:
            raise ValueError(f"margin: must be at least 1, got {margin}")
        self.params = params or load_airframe()
        self.margin = margin
        self.weight_n = self.params.body.mass_kg * GRAVITY_M_S2
        self._alloc = Allocator(self.params, passes=6)

    def feasible(self, roll_rad: float, pitch_rad: float) -> bool:
        """True when hovering at this roll and pitch leaves the allocation unsaturated (with margin)."""
        sr, cr = math.sin(roll_rad), math.cos(roll_rad)
        sp, cp = math.sin(pitch_rad), math.cos(pitch_rad)
        w, k = self.weight_n, self.margin
        if cr * cp <= 0.0:
            return False
        return not self._alloc.allocate(-w * sp * k, w * sr * cp * k, w * cr * cp, 0.0, 0.0, 0.0).saturated

    def clamp(self, roll_rad: float, pitch_rad: float) -> tuple[float, float, bool]:
        """(roll, pitch) scaled down by one common factor to the feasible limit; True if it was clamped."""
        roll_rad, pitch_rad = _finite("roll", roll_rad), _finite("pitch", pitch_rad)
        if self.feasible(roll_rad, pitch_rad):
            return roll_rad, pitch_rad, False
        lo, hi = 0.0, 1.0
        for _ in range(30):
            mid = 0.5 * (lo + hi)
            if self.feasible(mid * roll_rad, mid * pitch_rad):
                lo = mid
            else:
                hi = mid
        return lo * roll_rad, lo * pitch_rad, True

    def max_tilt_rad(self, azimuth_rad: float = 0.0) -> float:
        """Largest feasible tilt with roll = t cos(azimuth), pitch = t sin(azimuth)."""
        big = math.radians(80.0)
        r, p, _ = self.clamp(big * math.cos(azimuth_rad), big * math.sin(azimuth_rad))
        return math.hypot(r, p)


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
