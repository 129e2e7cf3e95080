"""The FLOAT drone as one PyBullet rigid body: collision hull, mass and inertia from the parameters."""

from __future__ import annotations

import pybullet as p

from floatgs.airframe.geometry import hull_outline
from floatgs.airframe.params import AirframeParams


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
