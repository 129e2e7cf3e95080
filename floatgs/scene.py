"""Scene descriptions: pure data loaded from the TOML files in `scenes/` (no PyBullet here).

A scene file has a `[scene]` table (name, kind, title, start position, workspace), the table of the
kind's own parameters named after it (`[gap]`, `[curtain]`, `[watering]`; the `static` kind has
none), a `[criteria]` table (what a run must achieve), the mission as `[[waypoint]]` entries and
static things as `[[box]]` / `[[cylinder]]` entries. What each kind reads is declared in the
registry `floatgs.scene_kinds`. The UI draws `SceneSpec.geometry`; the simulation's scene builders
read the same spec. Every file goes through `floatgs.config`, so a missing key, a wrong type or a
non-finite number is reported with the file and the dotted key.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from floatgs.config import ConfigError, load_section, read_toml, require_within
from floatgs.resources import data_dir
from floatgs.scene_kinds import KINDS
from floatgs.scene_parts import (
    MAX_DURATION_S,
    MAX_SPEED_M_S,
    WORLD_LIMIT_M,
    Box,
    BoxEntry,
    Cylinder,
    CylinderEntry,
    Vec3,
    Waypoint,
)

SCENES_DIR = data_dir("scenes")
EMPTY_SCENE = "empty"  # the name of the world with a floor only (no scene file)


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
    geometry: tuple[Box | Cylinder, ...]  # static things, drawn and collided with (the kind's parts first)
    kind: str = ""
    params: Any = None  # the kind's parameters (`floatgs.scene_kinds`), None for a kind without any
    criteria: Any = None  # the kind's criteria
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
    kind = KINDS[header.kind]
    params: Any = None
    if kind.params is not None:
        if header.kind not in table:
            raise ConfigError(src, header.kind, "missing table")
        params = load_section(kind.params, _table(table, header.kind, src), src, header.kind)
    criteria: Any = load_section(kind.criteria, _table(table, "criteria", src), src, "criteria")
    waypoints = tuple(load_section(Waypoint, w, src, f"waypoint[{i}]")
                      for i, w in enumerate(_array(table, "waypoint", src, required=True)))
    check_waypoints(waypoints, header, src)
    geometry: list[Box | Cylinder] = list(kind.geometry(params))
    entries: tuple[tuple[str, type[BoxEntry] | type[CylinderEntry]], ...] = (
        ("box", BoxEntry), ("cylinder", CylinderEntry))
    for key, entry in entries:
        for i, item in enumerate(_array(table, key, src)):
            part = load_section(entry, item, src, f"{key}[{i}]").part()
            if any(g.name == part.name for g in geometry):
                raise ConfigError(src, f"{key}[{i}].name", f"{part.name!r} names another part of the scene")
            geometry.append(part)
    own = ("scene", "criteria", "waypoint", "box", "cylinder", *((header.kind,) if kind.params else ()))
    for key in table:
        if key not in own:
            raise ConfigError(src, key, "unknown table")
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
