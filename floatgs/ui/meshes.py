"""Triangle meshes for the 3-D view, as (vertices float32 (n, 3), faces uint32 (m, 3)) pairs.

Lines are drawn as thin tubes: a screen-space line in three.js is an instanced draw with one
instance per segment, which software WebGL sets up one by one (≈ 30 µs each here), while a tube
mesh of any length is a single draw.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike

TUBE_SIDES = 4


def tube_faces(n_segments: int, sides: int = TUBE_SIDES) -> np.ndarray:
    """Side triangles of `n_segments` separate `sides`-gon prisms laid out as `segment_tubes` does:
    per segment, ring A (its start) then ring B (its end), `sides` vertices each. Counter-clockwise
    seen from outside, so front faces point out."""
    i = np.arange(sides)
    j = (i + 1) % sides
    a_i, a_j, b_i, b_j = i, j, sides + i, sides + j
    one = np.concatenate([np.column_stack([a_i, a_j, b_i]), np.column_stack([a_j, b_j, b_i])])
    base = 2 * sides * np.arange(n_segments)[:, None, None]
    return (one[None] + base).reshape(-1, 3).astype(np.uint32)


def segment_tubes(segments: np.ndarray, radius_m: float, sides: int = TUBE_SIDES) -> np.ndarray:
    """Vertices of one prism of radius `radius_m` around each segment a→b of `segments` (k, 2, 3).

    Ring vertex m of a segment is p + r (cos φm u + sin φm w), φm = 2πm/sides, with d̂ = (b − a)/|b − a|,
    u = d̂ × e / |d̂ × e| (e = z, or x for a near-vertical segment) and w = d̂ × u; a zero-length
    segment gets d̂ = z and collapses to nothing on screen. Faces: `tube_faces(k, sides)`.
    """
    seg = np.asarray(segments, np.float64).reshape(-1, 2, 3)
    d = seg[:, 1] - seg[:, 0]
    length = np.linalg.norm(d, axis=1, keepdims=True)
    z = np.array([0.0, 0.0, 1.0])
    d_hat = np.where(length > 1e-12, d / np.maximum(length, 1e-12), z)
    e = np.where(np.abs(d_hat[:, 2:3]) > 0.9, np.array([1.0, 0.0, 0.0]), z)
    u = np.cross(d_hat, e)
    u /= np.linalg.norm(u, axis=1, keepdims=True)
    w = np.cross(d_hat, u)
    phi = 2.0 * math.pi * np.arange(sides) / sides
    ring = radius_m * (np.cos(phi)[None, :, None] * u[:, None] + np.sin(phi)[None, :, None] * w[:, None])
    verts = np.concatenate([seg[:, 0:1] + ring, seg[:, 1:2] + ring], axis=1)  # (k, 2·sides, 3)
    return verts.reshape(-1, 3).astype(np.float32)


def polyline_segments(points: ArrayLike, closed: bool = False) -> np.ndarray:
    """The (k, 2, 3) segments joining consecutive `points` (and the last to the first if `closed`)."""
    p = np.asarray(points, np.float64).reshape(-1, 3)
    q = np.roll(p, -1, axis=0) if closed else p[1:]
    return np.stack([p[: len(q)], q], axis=1)


def prism_mesh(outline: list[tuple[float, float]], z0: float, z1: float) -> tuple[np.ndarray, np.ndarray]:
    """Vertices and triangles of the outline extruded from z0 to z1 (side walls and both caps)."""
    n = len(outline)
    ring = np.array(outline)
    verts = np.vstack([np.column_stack([ring, np.full(n, z0)]), np.column_stack([ring, np.full(n, z1)]),
                       [[0.0, 0.0, z0], [0.0, 0.0, z1]]])
    faces = []
    for i in range(n):
        j = (i + 1) % n
        faces += [(i, j, n + j), (i, n + j, n + i), (2 * n, j, i), (2 * n + 1, n + i, n + j)]
    return verts.astype(np.float32), np.array(faces, dtype=np.uint32)


def without_collinear(outline: list[tuple[float, float]], tol_m: float = 1e-6) -> list[tuple[float, float]]:
    """`outline` less the points lying on a straight edge between their neighbours (the clipped
    rectangle's flat sides): the same shape in fewer triangles and rim segments (72 points → 28 for
    the FLOAT hull)."""
    n = len(outline)
    keep = []
    for i in range(n):
        (ax, ay), (bx, by), (cx, cy) = outline[i - 1], outline[i], outline[(i + 1) % n]
        if abs((bx - ax) * (cy - ay) - (by - ay) * (cx - ax)) > tol_m * math.dist((ax, ay), (cx, cy)):
            keep.append(outline[i])
    return keep


def cone_mesh(r0: float, r1: float, length: float, segments: int = 24) -> tuple[np.ndarray, np.ndarray]:
    """An open truncated cone from z = 0 (radius r0) down to z = −length (radius r1)."""
    a = np.linspace(0.0, 2.0 * math.pi, segments, endpoint=False)
    top = np.column_stack([r0 * np.cos(a), r0 * np.sin(a), np.zeros(segments)])
    bottom = np.column_stack([r1 * np.cos(a), r1 * np.sin(a), np.full(segments, -length)])
    faces = []
    for i in range(segments):
        j = (i + 1) % segments
        faces += [(i, segments + i, segments + j), (i, segments + j, j)]
    return np.vstack([top, bottom]).astype(np.float32), np.array(faces, dtype=np.uint32)


def box_edges(lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """The 12 edges of the axis-aligned box [lo, hi] as (12, 2, 3) segments."""
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    edges = [(i, j) for i in range(8) for j in range(i + 1, 8) if bin(i ^ j).count("1") == 1]
    return np.array([[corners[i], corners[j]] for i, j in edges], np.float32)


def box_mesh(size: tuple[float, float, float], center: tuple[float, float, float] = (0.0, 0.0, 0.0)
             ) -> tuple[np.ndarray, np.ndarray]:
    """A box of edge lengths `size` at `center`: four vertices per face (sharp edges when shaded)."""
    h, c = 0.5 * np.asarray(size, np.float64), np.asarray(center, np.float64)
    verts: list[np.ndarray] = []
    faces: list[tuple[int, int, int]] = []
    for axis in range(3):
        u, w = (axis + 1) % 3, (axis + 2) % 3
        for sign in (-1.0, 1.0):
            quad = []
            for a, b in ((-1, -1), (1, -1), (1, 1), (-1, 1)):
                p = np.zeros(3)
                p[axis], p[u], p[w] = sign * h[axis], a * h[u], b * h[w]
                quad.append(c + p)
            k = len(verts)
            verts += quad
            # (u, w, axis) is right-handed: counter-clockwise in (u, w) faces +axis
            faces += [(k, k + 1, k + 2), (k, k + 2, k + 3)] if sign > 0 else [(k, k + 2, k + 1), (k, k + 3, k + 2)]
    return np.array(verts, np.float32), np.array(faces, np.uint32)


def cylinder_mesh(radius_m: float, height_m: float, z_m: float = 0.0, sides: int = 16
                  ) -> tuple[np.ndarray, np.ndarray]:
    """An upright closed cylinder centred at height `z_m`."""
    a = 2.0 * math.pi * np.arange(sides) / sides
    outline = [(radius_m * math.cos(t), radius_m * math.sin(t)) for t in a]
    return prism_mesh(outline, z_m - 0.5 * height_m, z_m + 0.5 * height_m)
