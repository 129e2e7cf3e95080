"""The FLOAT drone in the 3-D view, loaded from its model (`web_assets/float_drone.glb`, built by
`floatgs.ui.drone_model` from the airframe geometry) and posed from a `VehicleState`.

Body frame FLU, origin at the CoM. Every part of the model is a frame of its own at its rest pose:
the rotors spin about body z, and a vane's frame is its hinge. A θ-surface pushes along
n_θ = (−1, 1, 0)/√2, so it hinges about (1, 1, 0)/√2; a δ-surface pushes along n_δ = (1, 1, 0)/√2 and
hinges about (−1, 1, 0)/√2. A surface deflected by angle a turns the jet towards −n, which pushes
the body along +n.
"""

from __future__ import annotations

import math

import numpy as np
import viser

from floatgs.airframe.params import AirframeParams
from floatgs.constants import GRAVITY_M_S2
from floatgs.control.so3 import quat_axis_angle, quat_mul
from floatgs.ui.drone_model import ROTORS, VANES, model_path
from floatgs.ui.glb import read_glb
from floatgs.ui.meshes import cone_mesh
from floatgs.vehicle import VehicleState

THRUST_ARROW_M_PER_N = 0.02
LATERAL_ARROW_M_PER_N = 0.08
ROTOR_VISUAL_REV_S = 2.3  # at hover thrust; displayed spin (a real 150 rev/s would alias at 30-60 Hz)
UNSHADOWED = ("hull_rims",)  # thin lines: a shadow of them is only cost for software WebGL


class DroneView:
    """Scene nodes under `root` for one drone; `update(state, dt)` moves them."""

    def __init__(self, scene: viser.SceneApi, params: AirframeParams, root: str = "/drone") -> None:
        self.params = params
        self.root = root
        b, r = params.body, params.rotors
        self.hover_n = 0.5 * b.mass_kg * GRAVITY_M_S2
        self.frame = scene.add_frame(root, show_axes=False)
        _, parts = read_glb(model_path().read_bytes())
        self.parts: dict[str, tuple[viser.FrameHandle, tuple[float, float, float, float]]] = {}
        for part in parts:  # a frame per part at its rest pose; its pieces drawn in the part's frame
            node = f"{root}/{part.name}"
            handle = scene.add_frame(node, show_axes=False, position=part.translation_m, wxyz=part.wxyz)
            shadow = part.name not in UNSHADOWED
            for k, piece in enumerate(part.pieces):
                # Front faces only: a see-through double-sided mesh is drawn twice (back, then front).
                scene.add_mesh_simple(f"{node}/{k}", piece.vertices, piece.faces, color=piece.color_rgb,
                                      opacity=piece.opacity if piece.opacity < 1.0 else None, side="front",
                                      cast_shadow=shadow, receive_shadow=shadow)
            self.parts[part.name] = (handle, part.wxyz)
        missing = [n for n in (*ROTORS, *(v[0] for v in VANES)) if n not in self.parts]
        if missing:
            raise ValueError(f"{model_path()}: the drone model has no part {', '.join(missing)}")
        self.axes = scene.add_frame(f"{root}/axes", axes_length=0.09, axes_radius=0.004)
        self.rotor_angle = dict.fromkeys(ROTORS, 0.0)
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
        for name, f, direction in ((ROTORS[0], f1, 1.0), (ROTORS[1], f2, -1.0)):
            if state.armed:
                rate = 2.0 * math.pi * ROTOR_VISUAL_REV_S * math.sqrt(max(f, 0.0) / self.hover_n)
                self.rotor_angle[name] = (self.rotor_angle[name] + direction * rate * dt) % (2.0 * math.pi)
            handle, rest = self.parts[name]
            handle.wxyz = quat_mul(rest, quat_axis_angle((0.0, 0.0, 1.0), self.rotor_angle[name]))
        for name, idx, _yaw, sign, _pair in VANES:
            handle, rest = self.parts[name]
            handle.wxyz = quat_mul(rest, quat_axis_angle((1.0, 0.0, 0.0), sign * u[idx]))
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
