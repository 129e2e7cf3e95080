"""The inclined gap (paper Fig. 1): a wall across x with a slot inclined from vertical."""

from __future__ import annotations

import math
from dataclasses import dataclass

from floatgs.config import require_positive, require_within
from floatgs.scene_parts import MAX_SIZE_M, WORLD_LIMIT_M, BenchCase, Box, SceneKind, Vec3, check_color


@dataclass(frozen=True)
class GapParams:
    """A wall across x at `wall_x_m` with a slot whose long axis is inclined `slot_angle_deg` from
    vertical (a roll about x); the wall panel is rotated with the slot."""

    wall_x_m: float
    wall_thickness_m: float
    wall_width_m: float
    wall_height_m: float
    slot_center_m: Vec3
    slot_width_m: float
    slot_length_m: float
    slot_angle_deg: float
    color_rgb: Vec3

    def validate(self) -> None:
        require_positive(wall_thickness_m=self.wall_thickness_m, wall_width_m=self.wall_width_m,
                         wall_height_m=self.wall_height_m, slot_width_m=self.slot_width_m,
                         slot_length_m=self.slot_length_m)
        if self.slot_width_m >= self.wall_width_m or self.slot_length_m >= self.wall_height_m:
            raise ValueError("slot_width_m: the slot must fit inside the wall")
        if abs(self.slot_angle_deg) >= 80.0:
            raise ValueError(f"slot_angle_deg: must be within ±80°, got {self.slot_angle_deg}")
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, wall_x_m=self.wall_x_m, slot_center_m=self.slot_center_m)
        require_within(0.0, MAX_SIZE_M, wall_thickness_m=self.wall_thickness_m, wall_width_m=self.wall_width_m,
                       wall_height_m=self.wall_height_m)
        check_color(self.color_rgb)


@dataclass(frozen=True)
class GapCriteria:
    max_penetrations: int  # FA must not exceed this
    traverse_margin_m: float  # "traversed": CoM this far beyond the wall's far face, near the slot's line


def gap_wall_boxes(g: GapParams) -> list[Box]:
    """The wall as four boxes around the slot, all rotated by the slot angle about x.

    In the panel frame (u along its width, v along its height) the slot spans |u| < w/2, |v| < L/2;
    the panel frame's v axis is (0, −sin a, cos a) in the world, u is (0, cos a, sin a).
    """
    a = math.radians(g.slot_angle_deg)
    cx, cy, cz = g.wall_x_m, g.slot_center_m[1], g.slot_center_m[2]
    W, H, w, L, t = g.wall_width_m, g.wall_height_m, g.slot_width_m, g.slot_length_m, g.wall_thickness_m
    side_w = 0.5 * (W - w)
    cap_h = 0.5 * (H - L)
    pieces = [  # name, (u, v) centre, (u, v) size
        ("wall_left", (-0.5 * (w + side_w), 0.0), (side_w, H)),
        ("wall_right", (0.5 * (w + side_w), 0.0), (side_w, H)),
        ("wall_top", (0.0, 0.5 * (L + cap_h)), (w, cap_h)),
        ("wall_bottom", (0.0, -0.5 * (L + cap_h)), (w, cap_h)),
    ]
    out = []
    for name, (u, v), (su, sv) in pieces:
        y = cy + u * math.cos(a) - v * math.sin(a)
        z = cz + u * math.sin(a) + v * math.cos(a)
        out.append(Box(name, (cx, y, z), (t, su, sv), (a, 0.0, 0.0), g.color_rgb))
    return out


KIND = SceneKind(
    name="gap", params=GapParams, criteria=GapCriteria, geometry=gap_wall_boxes,
    world="floatgs.sim.scenes.gap:GapWorld",
    runner="floatgs.experiments.scene_gap:run_gap", config="floatgs.experiments.scene_gap:GapConfig",
    plot="floatgs.experiments.scene_plots:plot_gap", metrics="floatgs.sim.scenes.gap:gap_metrics",
    bench=BenchCase("gap", with_setup=True),
)
