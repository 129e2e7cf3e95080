"""Feasible static tilt of an airframe.

Hovering in place at roll φ, pitch θ needs the body force
T_B = m g Rᵀ e_z = m g (−sin θ, sin φ cos θ, cos φ cos θ) (yaw does not change it) with zero torque.
The attitude is feasible when `Allocator.allocate` meets `margin`·(lateral part) of that force
without saturating; `margin` > 1 keeps a reserve for the position and attitude loops (a drone held
exactly at the static limit drifts as soon as it is disturbed). The UI's sliders and the SITL's
attitude setpoints are both clamped with it.
"""

from __future__ import annotations

import math

from floatgs.airframe.params import AirframeParams, load_airframe
from floatgs.airframe.wrench import Allocator
from floatgs.constants import GRAVITY_M_S2
from floatgs.vehicle import finite_float as _finite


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
