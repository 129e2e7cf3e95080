"""Airframe geometry shared by the simulation (collision hull) and the UI (drawing): pure, no PyBullet."""

from __future__ import annotations

import math

import numpy as np

from floatgs.airframe.params import AirframeParams


def hull_outline(params: AirframeParams, points: int = 72) -> list[tuple[float, float]]:
    """Horizontal outline of the hull: the (depth × width) rectangle ∩ the circumscribed circle.

    Body x is the depth (230 mm), body y the width (180 mm, the narrowest side), as the gap needs.
    """
    b = params.body
    hx, hy, r = 0.5 * b.hull_depth_m, 0.5 * b.hull_width_m, 0.5 * b.hull_diameter_m
    out: list[tuple[float, float]] = []
    for i in range(points):
        a = 2.0 * math.pi * i / points
        pt = (max(-hx, min(hx, r * math.cos(a))), max(-hy, min(hy, r * math.sin(a))))
        if not out or (abs(pt[0] - out[-1][0]) > 1e-9 or abs(pt[1] - out[-1][1]) > 1e-9):
            out.append(pt)
    return out


def standing_height_m(params: AirframeParams) -> float:
    """CoM height of the drone standing upright on a floor at z = 0: the hull is centred on the CoM,
    so it is half the hull height."""
    return 0.5 * params.body.hull_height_m


def near_hull(points_body_m: np.ndarray, params: AirframeParams, margin_m: float) -> np.ndarray:
    """Which points (N, 3, body frame, metres from the CoM) lie within `margin_m` of the hull: inside
    the hull (`hull_outline` extruded over its height) grown by the margin on every side,
        |z| ≤ h/2 + m,  |x| ≤ d/2 + m,  |y| ≤ w/2 + m,  √(x² + y²) ≤ D/2 + m
    (d, w, D, h the hull's depth, width, circumscribed diameter and height). The grown box's corners
    reach up to m·(√2 − 1) further than the true offset surface: a conservative test."""
    b, m = params.body, margin_m
    q = np.asarray(points_body_m, dtype=float).reshape(-1, 3)
    x, y, z = np.abs(q[:, 0]), np.abs(q[:, 1]), np.abs(q[:, 2])
    return ((z <= 0.5 * b.hull_height_m + m) & (x <= 0.5 * b.hull_depth_m + m) & (y <= 0.5 * b.hull_width_m + m)
            & (x * x + y * y <= (0.5 * b.hull_diameter_m + m) ** 2))
