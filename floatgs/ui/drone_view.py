"""The FLOAT drone in the 3-D view, built from primitives and posed from a `VehicleState`.

Body frame FLU, origin at the CoM. The hull (depth 230 mm along x ∩ Ø 250 mm circle, width 180 mm
along y, height 290 mm) is drawn see-through so the parts inside show: the upper rotor at the top,
the lower rotor below it on the same axis, the upper control surfaces `l1` above the CoM (in the
upper rotor's flow) and the lower ones `l2` below it (in the combined flow). A θ-surface pushes along
n_θ = (−1, 1, 0)/√2, so it hinges about (1, 1, 0)/√2; a δ-surface pushes along n_δ = (1, 1, 0)/√2 and
hinges about (−1, 1, 0)/√2. A surface deflected by angle a turns the jet towards −n, which pushes
the body along +n.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from floatgs.airframe.geometry import hull_outline
from floatgs.airframe.params import AirframeParams
from floatgs.constants import GRAVITY_M_S2
from floatgs.control.so3 import quat_axis_angle, quat_mul
from floatgs.ui.meshes import cone_mesh, polyline_segments, prism_mesh, segment_tubes, tube_faces, without_collinear
from floatgs.vehicle import VehicleState

THRUST_ARROW_M_PER_N = 0.02
RIM_RADIUS_M = 0.002
LATERAL_ARROW_M_PER_N = 0.08
ROTOR_VISUAL_REV_S = 2.3  # at hover thrust; displayed spin (a real 150 rev/s would alias at 30-60 Hz)


# (name, actuator index in u, hinge yaw (deg), sign of the hinge rotation, which pair)
SURFACES = (("theta1", 2, 45.0, -1.0, "upper"), ("delta1", 4, 135.0, 1.0, "upper"),
            ("theta2", 3, 45.0, -1.0, "lower"), ("delta2", 5, 135.0, 1.0, "lower"))


class DroneView:
    """Scene nodes under `root` for one drone; `update(state, dt)` moves them."""

    def __init__(self, scene: viser.SceneApi, params: AirframeParams, root: str = "/drone") -> None:
        self.params = params
        self.root = root
        b, s, r = params.body, params.surfaces, params.rotors
        hz = 0.5 * b.hull_height_m
        self.hover_n = 0.5 * b.mass_kg * GRAVITY_M_S2
        self.frame = scene.add_frame(root, show_axes=False)
        outline = without_collinear(hull_outline(params))
        verts, faces = prism_mesh(outline, -hz, hz)
        # Front faces only: a see-through double-sided mesh is drawn twice (back, then front).
        self.hull = scene.add_mesh_simple(f"{root}/hull", verts, faces, color=(120, 150, 180), opacity=0.28,
                                          side="front", cast_shadow=True)
        rims = np.concatenate([polyline_segments([(x, y, z) for x, y in outline], closed=True) for z in (-hz, hz)])
        scene.add_mesh_simple(f"{root}/rims", segment_tubes(rims, RIM_RADIUS_M), tube_faces(len(rims)),
                              color=(40, 60, 80), cast_shadow=False, receive_shadow=False)  # make the outline readable
        self.axes = scene.add_frame(f"{root}/axes", axes_length=0.09, axes_radius=0.004)
        # Rotors: two-blade props on a hub, upper at the top, lower between the surface pairs.
        self.rotor_z = {"upper": hz - 0.03, "lower": 0.5 * (s.l1_m - s.l2_m) + 0.01}
        self.rotors = {}
        for name, color in (("upper", (30, 30, 30)), ("lower", (80, 80, 80))):
            frame = scene.add_frame(f"{root}/rotor_{name}", show_axes=False, position=(0, 0, self.rotor_z[name]))
            scene.add_box(f"{root}/rotor_{name}/blades", color, (2 * r.radius_m, 0.022, 0.004))
            scene.add_cylinder(f"{root}/rotor_{name}/hub", 0.014, 0.025, (200, 200, 200))
            self.rotors[name] = frame
        self.rotor_angle = {"upper": 0.0, "lower": 0.0}
        # Control surfaces: a hinge frame per surface (yaw to the hinge axis), the vane below it.
        chord, span = 0.035, 0.14
        self.surfaces = {}
        for name, _idx, yaw_deg, _sign, pair in SURFACES:
            z = s.l1_m if pair == "upper" else -s.l2_m
            z += 0.5 * chord + 0.003 if name.startswith("theta") else -0.5 * chord - 0.003
            base = quat_axis_angle((0.0, 0.0, 1.0), math.radians(yaw_deg))
            hinge = scene.add_frame(f"{root}/surf_{name}", show_axes=False, position=(0.0, 0.0, z), wxyz=base)
            color = (214, 72, 15) if name.startswith("theta") else (25, 113, 194)
            scene.add_box(f"{root}/surf_{name}/vane", color, (span, 0.004, chord), position=(0, 0, -0.5 * chord))
            self.surfaces[name] = (hinge, base)
        self.arrows = scene.add_arrows(f"{root}/arrows", np.zeros((2, 2, 3), np.float32),
                                       np.array([[240, 140, 0], [200, 0, 160]], np.uint8),
                                       shaft_radius=0.006, head_radius=0.016, head_length=0.04)
        self.jet_z = r.jet_exit_z_m
        wv, wf = cone_mesh(0.8 * r.radius_m, 1.6 * r.radius_m, 0.6)
        self.wake = scene.add_mesh_simple(f"{root}/wake", wv, wf, color=(120, 180, 255), opacity=0.18,
                                          side="double", cast_shadow=False, receive_shadow=False,
                                          position=(0.0, 0.0, self.jet_z), visible=False)
        self.show_wake = False

    def update(self, state: VehicleState, dt: float) -> bool:
        """Pose everything from `state`. False (nothing moved) when the snapshot holds NaN."""
        u = state.actuators.as_tuple()
        vals = (*state.position_m, *state.quaternion_wxyz, *u, *state.body_force_n)
        if not all(math.isfinite(v) for v in vals):
            return False
        self.frame.position = state.position_m
        self.frame.wxyz = state.quaternion_wxyz
        f1, f2 = u[0], u[1]
        for name, f, direction in (("upper", f1, 1.0), ("lower", f2, -1.0)):
            if state.armed:
                rate = 2.0 * math.pi * ROTOR_VISUAL_REV_S * math.sqrt(max(f, 0.0) / self.hover_n)
                self.rotor_angle[name] = (self.rotor_angle[name] + direction * rate * dt) % (2.0 * math.pi)
            self.rotors[name].wxyz = quat_axis_angle((0.0, 0.0, 1.0), self.rotor_angle[name])
        for name, idx, _yaw, sign, _pair in SURFACES:
            hinge, base = self.surfaces[name]
            hinge.wxyz = quat_mul(base, quat_axis_angle((1.0, 0.0, 0.0), sign * u[idx]))
        top = 0.5 * self.params.body.hull_height_m
        thrust = max(f1 + f2, 0.0) * THRUST_ARROW_M_PER_N
        tx, ty, _ = state.body_force_n
        lateral = (tx * LATERAL_ARROW_M_PER_N, ty * LATERAL_ARROW_M_PER_N)
        pts = np.array([[[0, 0, top], [0, 0, top + max(thrust, 1e-3)]],
                        [[0, 0, 0], [lateral[0] or 1e-4, lateral[1], 0]]], np.float32)
        self.arrows.points = pts
        want_wake = self.show_wake and state.armed
        if self.wake.visible != want_wake:
            self.wake.visible = want_wake
        if want_wake:
            self.wake.scale = (1.0, 1.0, max(0.05, math.sqrt(max(f1 + f2, 0.0) / (2 * self.hover_n))))
        return True
