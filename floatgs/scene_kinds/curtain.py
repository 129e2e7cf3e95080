"""The curtain (paper §V): a cloth hanging from a rail, hooked, pulled 30 cm and pushed back."""

from __future__ import annotations

from dataclasses import dataclass

from floatgs.config import require_positive, require_within
from floatgs.scene_parts import WORLD_LIMIT_M, BenchCase, Box, SceneKind, Vec3, check_color

MAX_CLOTH_NODES = 100  # per side: the cloth's cost grows with nodes_y × nodes_z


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
    cloth_color_rgb: Vec3  # the cloth as drawn (3-D view)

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
        check_color(self.rail_color_rgb, "rail_color_rgb")
        check_color(self.cloth_color_rgb, "cloth_color_rgb")


@dataclass(frozen=True)
class CurtainCriteria:
    min_pull_m: float
    require_hooked: bool


def curtain_rail_box(c: CurtainParams) -> list[Box]:
    """The rail the cloth hangs from, just above its top row."""
    return [Box("rail", (c.plane_x_m, c.center_y_m, c.rail_z_m + 0.01), (0.03, c.width_m + 0.2, 0.02),
                (0.0, 0.0, 0.0), c.rail_color_rgb)]


KIND = SceneKind(
    name="curtain", params=CurtainParams, criteria=CurtainCriteria, geometry=curtain_rail_box,
    world="floatgs.sim.scenes.curtain:CurtainWorld",
    runner="floatgs.experiments.scene_curtain:run_curtain",
    config="floatgs.experiments.scene_curtain:CurtainConfig",
    plot="floatgs.experiments.scene_plots:plot_curtain",
    metrics="floatgs.sim.scenes.curtain:curtain_metrics",
    modes=("fa",), vehicles=("float", "quad", "hex"),
    compare="floatgs.experiments.scene_curtain:compare_curtain",
    bench=BenchCase("curtain", {"station": False}, "mission_sim_s", "mission_flight_wall_s", "mission_flight_cpu_s"),
)
