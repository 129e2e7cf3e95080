"""The FLOAT drone as one PyBullet rigid body: collision hull, mass and inertia from the parameters."""

from __future__ import annotations

import math

import pybullet as p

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


def hull_vertices(params: AirframeParams) -> list[tuple[float, float, float]]:
    """The extruded hull (convex), centred on the CoM."""
    hz = 0.5 * params.body.hull_height_m
    ring = hull_outline(params)
    return [(x, y, z) for z in (-hz, hz) for x, y in ring]


def create_drone_body(client: int, params: AirframeParams, position: tuple[float, float, float],
                      quat_xyzw: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 1.0)) -> int:
    """A maximal-coordinates body (soft-body anchors need it) with no damping of its own: drag is ours."""
    shape = p.createCollisionShape(p.GEOM_MESH, vertices=hull_vertices(params), physicsClientId=client)
    body = p.createMultiBody(baseMass=params.body.mass_kg, baseCollisionShapeIndex=shape,
                             basePosition=position, baseOrientation=quat_xyzw,
                             useMaximalCoordinates=True, physicsClientId=client)
    p.changeDynamics(body, -1, mass=params.body.mass_kg, localInertiaDiagonal=params.body.inertia_kg_m2,
                     linearDamping=0.0,
                     angularDamping=0.0, lateralFriction=0.6, restitution=0.1, physicsClientId=client)
    return body
