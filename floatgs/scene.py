"""Scene descriptions: pure data loaded from the TOML files in `scenes/` (no PyBullet here).

A scene file has a `[scene]` table (name, title, source, start position, workspace), one table of
the scene's own parameters named after its kind (`[gap]`, `[curtain]` or `[watering]`), a
`[criteria]` table (what a run must achieve), the mission as `[[waypoint]]` entries and static
things to draw as `[[box]]` / `[[cylinder]]` entries. The UI draws `SceneSpec.geometry`; the
simulation's scene builders read the same spec. Every file goes through `floatgs.config`, so a
missing key, a wrong type or a non-finite number is reported with the file and the dotted key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from floatgs.config import ConfigError, load_section, read_toml, require_positive, require_within
from floatgs.resources import data_dir

SCENES_DIR = data_dir("scenes")

Vec3 = tuple[float, float, float]
# Bounds that keep a scene's simulation finite and its meshes small (far beyond the packaged scenes).
WORLD_LIMIT_M = 100.0  # every coordinate within ±this
MAX_SIZE_M = 100.0
MAX_DURATION_S = 3600.0
MAX_SPEED_M_S = 5.0  # a waypoint reached faster than this on average is not a flight
MAX_CLOTH_NODES = 100  # per side: the cloth's cost grows with nodes_y × nodes_z
MODES = ("fa", "ua")
EMPTY_SCENE = "empty"  # the name of the world with a floor only (no scene file)


# --- drawable geometry -----------------------------------------------------------------------------

@dataclass(frozen=True)
class Box:
    name: str
    center_m: Vec3
    size_m: Vec3  # full edge lengths
    rpy_rad: Vec3
    color_rgb: Vec3  # 0..1


@dataclass(frozen=True)
class Cylinder:
    name: str
    center_m: Vec3
    radius_m: float
    height_m: float  # along world z
    color_rgb: Vec3


@dataclass(frozen=True)
class _BoxEntry:
    name: str
    center_m: Vec3
    size_m: Vec3
    color_rgb: Vec3
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)

    def validate(self) -> None:
        for i, v in enumerate(self.size_m):
            if not v > 0:
                raise ValueError(f"size_m[{i}]: must be positive, got {v}")
        _check_color(self.color_rgb)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, center_m=self.center_m)
        require_within(0.0, MAX_SIZE_M, size_m=self.size_m)
        require_within(-360.0, 360.0, rpy_deg=self.rpy_deg)


@dataclass(frozen=True)
class _CylinderEntry:
    name: str
    center_m: Vec3
    radius_m: float
    height_m: float
    color_rgb: Vec3

    def validate(self) -> None:
        require_positive(radius_m=self.radius_m, height_m=self.height_m)
        _check_color(self.color_rgb)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, center_m=self.center_m)
        require_within(0.0, MAX_SIZE_M, radius_m=self.radius_m, height_m=self.height_m)


# --- mission --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Waypoint:
    """Reach `position_m` / `rpy_deg` in `move_s` (smooth, rest to rest), then hold `hold_s`.

    `action` is done on arrival: "engage" (hooks take the curtain), "release", or "" (nothing).
    """

    position_m: Vec3
    rpy_deg: Vec3
    move_s: float
    hold_s: float
    mode: str = "fa"
    action: str = ""

    def validate(self) -> None:
        for key in ("move_s", "hold_s"):
            if getattr(self, key) < 0:
                raise ValueError(f"{key}: must not be negative, got {getattr(self, key)}")
        if self.mode not in MODES:
            raise ValueError(f"mode: must be one of {', '.join(MODES)}, got {self.mode!r}")
        if self.action not in ("", "engage", "release", "pour", "stop_pour"):
            raise ValueError(f"action: unknown action {self.action!r}")
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, position_m=self.position_m)
        require_within(-90.0, 90.0, rpy_deg=self.rpy_deg[:2])
        require_within(-360.0, 360.0, **{"rpy_deg[2]": self.rpy_deg[2]})
        require_within(0.0, MAX_DURATION_S, move_s=self.move_s, hold_s=self.hold_s)

    @property
    def rpy_rad(self) -> Vec3:
        roll, pitch, yaw = self.rpy_deg
        return (math.radians(roll), math.radians(pitch), math.radians(yaw))


# --- per-scene parameters -------------------------------------------------------------------------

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
        _check_color(self.color_rgb)


@dataclass(frozen=True)
class GapCriteria:
    max_penetrations: int  # FA must not exceed this
    traverse_margin_m: float  # "traversed": CoM this far beyond the wall's far face, near the slot's line


@dataclass(frozen=True)
class CurtainParams:
    """A cloth in the plane x = `plane_x_m` hanging from a rail at `rail_z_m`; the drone is in x < plane."""

    plane_x_m: float
    center_y_m: float
    rail_z_m: float
    width_m: float
    height_m: float
    nodes_y: int
    nodes_z: int
    mass_kg: float
    drag_cd: float  # per-node wake drag, flat plate normal to the flow
    cloth_rate_hz: float  # the cloth's own world steps at this rate (a divisor of the control rate)
    shared_world: bool  # true: the cloth in the drone's world at the physics rate (slower, see CurtainWorld)
    hooks_body_m: tuple[Vec3, ...]  # hook tips in the body frame
    hook_engage_m: float  # a hook takes the nodes within this distance of its tip
    station_clearance_m: float  # hull front to the curtain while the wake is measured
    station_force_over_weight: float  # |F_lat| / (m g) held at the station
    station_z_m: float
    station_settle_s: float
    station_measure_s: float
    quad_arm_m: float  # hub distance from the centre, X configuration
    hex_arm_m: float
    hex_cant_deg: float  # rotors canted ± this about their arms
    rail_color_rgb: Vec3
    cloth_color_rgb: Vec3

    def validate(self) -> None:
        require_positive(width_m=self.width_m, height_m=self.height_m, mass_kg=self.mass_kg,
                  hook_engage_m=self.hook_engage_m,
                  station_clearance_m=self.station_clearance_m, station_measure_s=self.station_measure_s,
                  quad_arm_m=self.quad_arm_m, hex_arm_m=self.hex_arm_m, drag_cd=self.drag_cd,
                  cloth_rate_hz=self.cloth_rate_hz)
        if self.nodes_y < 20 or self.nodes_z < 20:
            raise ValueError(f"nodes_y: the cloth needs at least 20 x 20 nodes, got {self.nodes_y} x {self.nodes_z}")
        if not self.hooks_body_m:
            raise ValueError("hooks_body_m: at least one hook")
        if not 0.0 <= self.station_force_over_weight < 0.5:
            raise ValueError("station_force_over_weight: must be in [0, 0.5)")
        require_within(20, MAX_CLOTH_NODES, nodes_y=self.nodes_y, nodes_z=self.nodes_z)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, plane_x_m=self.plane_x_m, center_y_m=self.center_y_m,
                       rail_z_m=self.rail_z_m, station_z_m=self.station_z_m)
        require_within(0.0, 10.0, width_m=self.width_m, height_m=self.height_m, mass_kg=self.mass_kg,
                       drag_cd=self.drag_cd, station_clearance_m=self.station_clearance_m,
                       hook_engage_m=self.hook_engage_m, quad_arm_m=self.quad_arm_m, hex_arm_m=self.hex_arm_m)
        require_within(1.0, 2000.0, cloth_rate_hz=self.cloth_rate_hz)
        require_within(0.0, 600.0, station_settle_s=self.station_settle_s, station_measure_s=self.station_measure_s)
        require_within(-90.0, 90.0, hex_cant_deg=self.hex_cant_deg)
        if len(self.hooks_body_m) > 16:
            raise ValueError(f"hooks_body_m: at most 16 hooks, got {len(self.hooks_body_m)}")
        for i, hook in enumerate(self.hooks_body_m):
            require_within(-1.0, 1.0, **{f"hooks_body_m[{i}]": hook})
        _check_color(self.rail_color_rgb)
        _check_color(self.cloth_color_rgb)


@dataclass(frozen=True)
class CurtainCriteria:
    min_pull_m: float
    require_hooked: bool


@dataclass(frozen=True)
class WateringParams:
    """A can on top of the drone (body frame), its spout along body +x; a pot of flowers below."""

    can_mass_kg: float  # empty
    water_kg: float
    can_radius_m: float
    can_center_body_m: Vec3  # centre of the can's bottom
    spout_body_m: Vec3  # spout outlet
    spout_height_m: float  # outlet height above the can's bottom (for the head h)
    spout_diameter_m: float
    discharge_coefficient: float
    drop_diameter_m: float
    drops_per_s: float
    particle_rate_hz: float  # drops are integrated at this rate (a divisor of the control rate)
    pot_center_m: Vec3  # centre of the pot's top (soil)
    pot_radius_m: float
    pot_height_m: float

    def validate(self) -> None:
        require_positive(can_mass_kg=self.can_mass_kg, water_kg=self.water_kg, can_radius_m=self.can_radius_m,
                  spout_diameter_m=self.spout_diameter_m, discharge_coefficient=self.discharge_coefficient,
                  drop_diameter_m=self.drop_diameter_m, drops_per_s=self.drops_per_s,
                  particle_rate_hz=self.particle_rate_hz,
                  pot_radius_m=self.pot_radius_m, pot_height_m=self.pot_height_m)
        require_within(0.0, 10.0, can_mass_kg=self.can_mass_kg, water_kg=self.water_kg)
        require_within(0.0, 1.0, can_radius_m=self.can_radius_m, spout_height_m=self.spout_height_m,
                       spout_diameter_m=self.spout_diameter_m, discharge_coefficient=self.discharge_coefficient)
        require_within(0.0, 0.05, drop_diameter_m=self.drop_diameter_m)
        require_within(0.0, 2000.0, drops_per_s=self.drops_per_s, particle_rate_hz=self.particle_rate_hz)
        require_within(-1.0, 1.0, can_center_body_m=self.can_center_body_m, spout_body_m=self.spout_body_m)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, pot_center_m=self.pot_center_m)
        require_within(0.0, MAX_SIZE_M, pot_radius_m=self.pot_radius_m, pot_height_m=self.pot_height_m)


@dataclass(frozen=True)
class WateringCriteria:
    min_in_pot_fraction: float
    max_pos_err_rmse_m: float


KINDS: dict[str, tuple[type, type]] = {
    "gap": (GapParams, GapCriteria),
    "curtain": (CurtainParams, CurtainCriteria),
    "watering": (WateringParams, WateringCriteria),
}


@dataclass(frozen=True)
class _Header:
    name: str
    kind: str
    title: str
    start_position_m: Vec3
    workspace_min_m: Vec3
    workspace_max_m: Vec3

    def validate(self) -> None:
        if self.kind not in KINDS:
            raise ValueError(f"kind: must be one of {', '.join(KINDS)}, got {self.kind!r}")
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, workspace_min_m=self.workspace_min_m,
                       workspace_max_m=self.workspace_max_m, start_position_m=self.start_position_m)
        for i in range(3):
            if self.workspace_min_m[i] >= self.workspace_max_m[i]:
                raise ValueError(f"workspace_min_m[{i}]: must be below workspace_max_m[{i}]")
            if not self.workspace_min_m[i] <= self.start_position_m[i] <= self.workspace_max_m[i]:
                raise ValueError(f"start_position_m[{i}]: must be inside the workspace")


@dataclass(frozen=True)
class SceneSpec:
    name: str
    title: str
    source: str  # the file it was loaded from
    start_position_m: Vec3
    workspace_min_m: Vec3
    workspace_max_m: Vec3
    geometry: tuple[Box | Cylinder, ...]  # static things to draw (and, for the gap wall, to collide with)
    kind: str = ""
    params: Any = None  # GapParams | CurtainParams | WateringParams
    criteria: Any = None  # GapCriteria | CurtainCriteria | WateringCriteria
    waypoints: tuple[Waypoint, ...] = ()


def obstacle_near_path(scene: SceneSpec, points: Any, margin_m: float) -> str | None:
    """The name of the first piece of scene geometry that comes within `margin_m` of a path point
    (N×3, world metres), or None. Boxes are checked in their own frame, cylinders as upright."""
    import numpy as np

    from floatgs.control.so3 import rpy_to_mat

    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    for g in scene.geometry:
        rel = pts - np.asarray(g.center_m)
        if isinstance(g, Box):
            R = np.array(rpy_to_mat(*g.rpy_rad)).reshape(3, 3)
            local = np.abs(rel @ R)  # rows: Rᵀ·rel
            outside = np.maximum(local - 0.5 * np.asarray(g.size_m), 0.0)
            dist = np.linalg.norm(outside, axis=1)
        else:
            radial = np.maximum(np.hypot(rel[:, 0], rel[:, 1]) - g.radius_m, 0.0)
            vertical = np.maximum(np.abs(rel[:, 2]) - 0.5 * g.height_m, 0.0)
            dist = np.hypot(radial, vertical)
        if dist.size and float(dist.min()) < margin_m:
            return g.name
    return None


# --- loading --------------------------------------------------------------------------------------

def list_scenes() -> list[str]:
    """The scene names in `scenes/` (file stems), sorted."""
    return sorted(f.stem for f in SCENES_DIR.glob("*.toml"))


def load_scene(name_or_path: str | Path) -> SceneSpec:
    """Load a scene by name (a file in `scenes/`) or by path to a TOML file."""
    path = Path(name_or_path)
    if path.suffix != ".toml" and not path.exists():
        path = SCENES_DIR / f"{name_or_path}.toml"
        if not path.exists():
            raise ValueError(f"unknown scene {str(name_or_path)!r}; known scenes: {', '.join(list_scenes())}")
    table = read_toml(path)
    src = str(path)
    for key in ("scene", "criteria"):
        if key not in table:
            raise ConfigError(src, key, "missing table")
    header = load_section(_Header, table["scene"], src, "scene")
    pcls, ccls = KINDS[header.kind]
    if header.kind not in table:
        raise ConfigError(src, header.kind, "missing table")
    params: Any = load_section(pcls, _table(table, header.kind, src), src, header.kind)  # the kind's own
    criteria: Any = load_section(ccls, _table(table, "criteria", src), src, "criteria")
    waypoints = tuple(load_section(Waypoint, w, src, f"waypoint[{i}]")
                      for i, w in enumerate(_array(table, "waypoint", src, required=True)))
    check_waypoints(waypoints, header, src)
    geometry: list[Box | Cylinder] = []
    for i, b in enumerate(_array(table, "box", src)):
        box = load_section(_BoxEntry, b, src, f"box[{i}]")
        geometry.append(Box(box.name, box.center_m, box.size_m, _rad3(box.rpy_deg), box.color_rgb))
    for i, c in enumerate(_array(table, "cylinder", src)):
        cyl = load_section(_CylinderEntry, c, src, f"cylinder[{i}]")
        geometry.append(Cylinder(cyl.name, cyl.center_m, cyl.radius_m, cyl.height_m, cyl.color_rgb))
    for key in table:
        if key not in ("scene", "criteria", "waypoint", "box", "cylinder", header.kind):
            raise ConfigError(src, key, "unknown table")
    if header.kind == "gap":
        geometry = [*gap_wall_boxes(params), *geometry]
    elif header.kind == "curtain":
        geometry.append(curtain_rail_box(params))
    return SceneSpec(header.name, header.title, src, header.start_position_m, header.workspace_min_m,
                     header.workspace_max_m, tuple(geometry), header.kind, params, criteria, waypoints)


def check_waypoints(waypoints: tuple[Waypoint, ...], header: Any, src: str) -> None:
    """Every waypoint inside the workspace; after the first, each needs time to get there (move_s > 0,
    at most `MAX_SPEED_M_S` on average); the mission lasts at most `MAX_DURATION_S`."""
    lo, hi = header.workspace_min_m, header.workspace_max_m
    prev = waypoints[0].position_m if waypoints else None
    total = 0.0
    for i, w in enumerate(waypoints):
        for k in range(3):
            if not lo[k] <= w.position_m[k] <= hi[k]:
                raise ConfigError(src, f"waypoint[{i}].position_m[{k}]",
                                  f"{w.position_m[k]:g} is outside the workspace {lo[k]:g}…{hi[k]:g}")
        if i > 0 and not w.move_s > 0:
            raise ConfigError(src, f"waypoint[{i}].move_s", "must be positive after the first waypoint "
                              "(a waypoint cannot be reached in no time)")
        dist = math.dist(prev, w.position_m) if prev is not None else 0.0
        if w.move_s > 0 and dist / w.move_s > MAX_SPEED_M_S:
            raise ConfigError(src, f"waypoint[{i}].move_s", f"{dist:.2f} m in {w.move_s:g} s is faster than "
                              f"{MAX_SPEED_M_S:g} m/s")
        total += w.move_s + w.hold_s
        prev = w.position_m
    if not 0.0 < total <= MAX_DURATION_S:
        raise ConfigError(src, "waypoint", f"the mission lasts {total:g} s; it must last 0…{MAX_DURATION_S:g} s")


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


def curtain_rail_box(c: CurtainParams) -> Box:
    return Box("rail", (c.plane_x_m, c.center_y_m, c.rail_z_m + 0.01), (0.03, c.width_m + 0.2, 0.02),
               (0.0, 0.0, 0.0), c.rail_color_rgb)


def _table(table: dict[str, Any], key: str, src: str) -> dict[str, Any]:
    value = table[key]
    if not isinstance(value, dict):
        raise ConfigError(src, key, f"expected a table, got {type(value).__name__}")
    return value


def _array(table: dict[str, Any], key: str, src: str, required: bool = False) -> list[dict[str, Any]]:
    if key not in table:
        if required:
            raise ConfigError(src, key, "missing array of tables")
        return []
    value = table[key]
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ConfigError(src, key, "expected an array of tables ([[" + key + "]])")
    if required and not value:
        raise ConfigError(src, key, "must not be empty")
    return value


def _rad3(deg: Vec3) -> Vec3:
    return (math.radians(deg[0]), math.radians(deg[1]), math.radians(deg[2]))



def _check_color(rgb: Vec3) -> None:
    for i, v in enumerate(rgb):
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"color_rgb[{i}]: must be in [0, 1], got {v}")
