"""The FLOAT drone's 3-D model (`web_assets/float_drone.glb`), built from the airframe geometry.

Body frame FLU, origin at the CoM. Parts, each a named node of the glTF so the view can move it:
`hull` (the depth × width rectangle ∩ the Ø circle, extruded over the hull height, see-through) with
`hull_rims` (its outline top and bottom); `rotor_upper` at the top and `rotor_lower` below it on
the same axis (two-blade prop and hub, spinning about body z); the vanes `vane_theta1`,
`vane_delta1` (above the CoM, at l1, in the upper rotor's flow) and `vane_theta2`, `vane_delta2`
(below it, at −l2). A vane's node is its hinge: yawed to the hinge axis (θ: 45°, δ: 135°), the
vane hanging below it, deflected by rotating the node about its own x.

    python -m floatgs.ui.drone_model [PATH]     # rebuild (default: web_assets/float_drone.glb)
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np

from floatgs.airframe.geometry import hull_outline
from floatgs.airframe.params import AirframeParams, load_airframe
from floatgs.control.so3 import quat_axis_angle
from floatgs.resources import data_dir
from floatgs.ui.glb import Part, Piece, write_glb
from floatgs.ui.meshes import (
    box_mesh,
    cylinder_mesh,
    polyline_segments,
    prism_mesh,
    segment_tubes,
    tube_faces,
    without_collinear,
)

MODEL_FILE = "float_drone.glb"
ROOT = "float_drone"
RIM_RADIUS_M = 0.002
VANE_CHORD_M, VANE_SPAN_M, VANE_THICKNESS_M = 0.035, 0.14, 0.004
BLADE_WIDTH_M, BLADE_THICKNESS_M = 0.022, 0.004
HUB_RADIUS_M, HUB_HEIGHT_M = 0.014, 0.025
# (part, actuator index in u, hinge yaw (deg), sign of the hinge rotation, pair)
VANES = (("vane_theta1", 2, 45.0, -1.0, "upper"), ("vane_delta1", 4, 135.0, 1.0, "upper"),
         ("vane_theta2", 3, 45.0, -1.0, "lower"), ("vane_delta2", 5, 135.0, 1.0, "lower"))
ROTORS = ("rotor_upper", "rotor_lower")
HULL_RGB, RIM_RGB, HUB_RGB = (120, 150, 180), (40, 60, 80), (200, 200, 200)
BLADE_RGB = {"rotor_upper": (30, 30, 30), "rotor_lower": (80, 80, 80)}
THETA_RGB, DELTA_RGB = (214, 72, 15), (25, 113, 194)
HULL_OPACITY = 0.28


def rotor_heights_m(params: AirframeParams) -> dict[str, float]:
    """The rotor discs' heights: the upper one just inside the hull's top, the lower one between the
    two pairs of vanes."""
    b, s = params.body, params.surfaces
    return {"rotor_upper": 0.5 * b.hull_height_m - 0.03, "rotor_lower": 0.5 * (s.l1_m - s.l2_m) + 0.01}


def drone_parts(params: AirframeParams) -> list[Part]:
    """The model's parts in their rest pose (vanes undeflected)."""
    b, s, r = params.body, params.surfaces, params.rotors
    hz = 0.5 * b.hull_height_m
    outline = without_collinear(hull_outline(params))
    rims = np.concatenate([polyline_segments(np.array([(x, y, z) for x, y in outline]), closed=True)
                           for z in (-hz, hz)])
    parts = [Part("hull", (Piece(*prism_mesh(outline, -hz, hz), HULL_RGB, HULL_OPACITY),)),
             Part("hull_rims", (Piece(segment_tubes(rims, RIM_RADIUS_M), tube_faces(len(rims)), RIM_RGB),))]
    for name, z in rotor_heights_m(params).items():
        parts.append(Part(name, (Piece(*box_mesh((2 * r.radius_m, BLADE_WIDTH_M, BLADE_THICKNESS_M)), BLADE_RGB[name]),
                                 Piece(*cylinder_mesh(HUB_RADIUS_M, HUB_HEIGHT_M), HUB_RGB)), (0.0, 0.0, z)))
    for name, _idx, yaw_deg, _sign, pair in VANES:
        theta = name.startswith("vane_theta")
        z = s.l1_m if pair == "upper" else -s.l2_m
        z += 0.5 * VANE_CHORD_M + 0.003 if theta else -0.5 * VANE_CHORD_M - 0.003
        vane = box_mesh((VANE_SPAN_M, VANE_THICKNESS_M, VANE_CHORD_M), (0.0, 0.0, -0.5 * VANE_CHORD_M))
        parts.append(Part(name, (Piece(*vane, THETA_RGB if theta else DELTA_RGB),), (0.0, 0.0, z),
                          quat_axis_angle((0.0, 0.0, 1.0), math.radians(yaw_deg))))
    return parts


def build_drone_glb(params: AirframeParams | None = None) -> bytes:
    """The GLB of the drone (the default airframe unless `params`)."""
    return write_glb(ROOT, drone_parts(params or load_airframe()))


def model_path() -> Path:
    return data_dir("web_assets") / MODEL_FILE


def main(argv: list[str] | None = None) -> int:
    args = sys.argv[1:] if argv is None else argv
    path = Path(args[0]) if args else model_path()
    data = build_drone_glb()
    path.write_bytes(data)
    print(f"{path}: {len(data)} bytes")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
