"""The parts every scene file is made of (pure data, no PyBullet): drawable boxes and cylinders, the
mission's waypoints, the bounds that keep a scene finite, and `SceneKind`, what a kind of scene
declares to the registry (`floatgs.scene_kinds`)."""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

from floatgs.config import require_positive, require_within

Vec3 = tuple[float, float, float]
# Bounds that keep a scene's simulation finite and its meshes small (far beyond the packaged scenes).
WORLD_LIMIT_M = 100.0  # every coordinate within ±this
MAX_SIZE_M = 100.0
MAX_DURATION_S = 3600.0
MAX_SPEED_M_S = 5.0  # a waypoint reached faster than this on average is not a flight
MODES = ("fa", "ua")
ACTIONS = ("", "engage", "release", "pour", "stop_pour")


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
class BoxEntry:
    """A `[[box]]` of a scene file: centre, full edge lengths, roll-pitch-yaw in degrees, colour 0..1."""

    name: str
    center_m: Vec3
    size_m: Vec3
    color_rgb: Vec3
    rpy_deg: Vec3 = (0.0, 0.0, 0.0)

    def validate(self) -> None:
        for i, v in enumerate(self.size_m):
            if not v > 0:
                raise ValueError(f"size_m[{i}]: must be positive, got {v}")
        check_color(self.color_rgb)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, center_m=self.center_m)
        require_within(0.0, MAX_SIZE_M, size_m=self.size_m)
        require_within(-360.0, 360.0, rpy_deg=self.rpy_deg)

    def part(self) -> Box:
        return Box(self.name, self.center_m, self.size_m, rad3(self.rpy_deg), self.color_rgb)


@dataclass(frozen=True)
class CylinderEntry:
    """A `[[cylinder]]` of a scene file: upright, centre, radius, height, colour 0..1."""

    name: str
    center_m: Vec3
    radius_m: float
    height_m: float
    color_rgb: Vec3

    def validate(self) -> None:
        require_positive(radius_m=self.radius_m, height_m=self.height_m)
        check_color(self.color_rgb)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, center_m=self.center_m)
        require_within(0.0, MAX_SIZE_M, radius_m=self.radius_m, height_m=self.height_m)

    def part(self) -> Cylinder:
        return Cylinder(self.name, self.center_m, self.radius_m, self.height_m, self.color_rgb)


# --- mission --------------------------------------------------------------------------------------

@dataclass(frozen=True)
class Waypoint:
    """Reach `position_m` / `rpy_deg` in `move_s` (smooth, rest to rest), then hold `hold_s`, in flight
    mode `mode` ("fa" fully actuated, "ua" underactuated: roll and pitch from the acceleration).

    `action` is done on arrival: "engage" (hooks take the curtain), "release", "pour", "stop_pour",
    or "" (nothing).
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
        if self.action not in ACTIONS:
            raise ValueError(f"action: unknown action {self.action!r}")
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, position_m=self.position_m)
        require_within(-90.0, 90.0, rpy_deg=self.rpy_deg[:2])
        require_within(-360.0, 360.0, **{"rpy_deg[2]": self.rpy_deg[2]})
        require_within(0.0, MAX_DURATION_S, move_s=self.move_s, hold_s=self.hold_s)

    @property
    def rpy_rad(self) -> Vec3:
        return rad3(self.rpy_deg)


def rad3(deg: Vec3) -> Vec3:
    return (math.radians(deg[0]), math.radians(deg[1]), math.radians(deg[2]))


def check_color(rgb: Vec3, key: str = "color_rgb") -> None:
    for i, v in enumerate(rgb):
        if not 0.0 <= v <= 1.0:
            raise ValueError(f"{key}[{i}]: must be in [0, 1], got {v}")


# --- what a kind of scene declares ----------------------------------------------------------------

def no_geometry(params: Any) -> list[Box | Cylinder]:
    return []


@dataclass(frozen=True)
class BenchCase:
    """How `floatgs bench` times a kind: the scene file it flies, config fields set for the bench, and
    the result keys of the simulated time, the flight's wall time and its CPU time; `with_setup`: also
    the figure with the world's set-up timed (`<kind>_with_setup_rtf`)."""

    scene: str
    overrides: dict[str, Any] = field(default_factory=dict)
    sim_key: str = "sim_s"
    wall_key: str = "flight_wall_s"
    cpu_key: str = "flight_cpu_s"
    with_setup: bool = False


@dataclass(frozen=True)
class SceneKind:
    """One kind of scene, declared in one place (a module of `floatgs.scene_kinds`).

    `params` is the dataclass of the scene file's `[<name>]` table (None: the kind has none),
    `criteria` that of `[criteria]`; `geometry(params)` the drawable parts made from the parameters
    (the gap's wall, the curtain's rail), put before the file's own boxes and cylinders;
    `payload(params, airframe)` the airframe with what the scene carries on board (the watering can).
    The rest are "module:attribute" names, imported only when used (the scene data stays free of the
    simulation): `world` the class building it into a `Simulation` (`floatgs.sim.scenes`), `runner`
    the headless mission run(config) -> metrics with `config` its dataclass (fields scene, seed,
    realism, out_dir, progress; `mode` when the kind has several `modes`, `vehicle` when it has several
    `vehicles`), `plot` its PNG summary, `compare` an optional comparison of vehicles. `metrics` (empty:
    none) is the runner's own pass / fail computation, metrics(spec, log, world, plant, mode) -> dict,
    which the simulated vehicle applies to a scene mission flown live (the ground station shows what
    `floatgs scene NAME --json` would). `bench` is how `floatgs bench` times it (None: not benched).
    """

    name: str
    params: type | None
    criteria: type
    world: str
    runner: str
    config: str
    plot: str
    geometry: Callable[[Any], Sequence[Box | Cylinder]] = no_geometry
    payload: Callable[[Any, Any], Any] | None = None
    modes: tuple[str, ...] = MODES
    vehicles: tuple[str, ...] = ("float",)
    compare: str = ""
    metrics: str = ""
    bench: BenchCase | None = None


def resolve(path: str) -> Any:
    """The attribute named by "module:attribute"."""
    module, _, attr = path.partition(":")
    return getattr(importlib.import_module(module), attr)
