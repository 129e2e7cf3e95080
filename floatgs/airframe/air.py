"""Turbulence: the Dryden gust model in its first-order form, discretised exactly (pure functions)."""

from __future__ import annotations

import math


def dryden_coefficients(sigma_m_s: float, length_scale_m: float, airspeed_m_s: float,
                        dt_s: float) -> tuple[float, float]:
    """Discrete first-order Dryden filter w⁺ = a w + b n, n ~ N(0, 1):

        a = exp(−V dt / L),  b = σ √(1 − a²)

    the exact discretisation of the spectrum Φ(ω) = σ² (2L/πV) / (1 + (Lω/V)²) (MIL-F-8785C, its
    longitudinal form used on all three axes), whose stationary variance is σ² at any step. Indoors
    σ ≈ 0.1–0.2 m/s, L ≈ 1–3 m."""
    a = math.exp(-airspeed_m_s * dt_s / length_scale_m)
    return a, sigma_m_s * math.sqrt(max(0.0, 1.0 - a * a))


def dryden_step(w: float, a: float, b: float, n: float) -> float:
    """One step of the filter: w⁺ = a w + b n."""
    return a * w + b * n
