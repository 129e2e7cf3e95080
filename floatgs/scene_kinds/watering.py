"""Watering (paper §V): a can on top of the drone pours into a pot of flowers in tilted hover."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from floatgs.airframe.params import AirframeParams
from floatgs.config import require_positive, require_within
from floatgs.scene_parts import MAX_SIZE_M, WORLD_LIMIT_M, BenchCase, Cylinder, SceneKind, Vec3, check_color


@dataclass(frozen=True)
class WateringParams:
    """A can on top of the drone (body frame), its spout along body +x; a pot of flowers below."""

    can_mass_kg: float  # empty
    water_kg: float
    can_radius_m: float
    can_center_body_m: Vec3  # centre of the can's bottom
    spout_body_m: Vec3  # spout outlet (its height over the can's bottom sets the head of water)
    spout_diameter_m: float
    discharge_coefficient: float
    drop_diameter_m: float
    drops_per_s: float
    particle_rate_hz: float  # drops are integrated at this rate (a divisor of the control rate)
    pot_center_m: Vec3  # centre of the pot's top (soil)
    pot_radius_m: float
    pot_height_m: float
    pot_color_rgb: Vec3

    def validate(self) -> None:
        require_positive(can_mass_kg=self.can_mass_kg, water_kg=self.water_kg, can_radius_m=self.can_radius_m,
                         spout_diameter_m=self.spout_diameter_m, discharge_coefficient=self.discharge_coefficient,
                         drop_diameter_m=self.drop_diameter_m, drops_per_s=self.drops_per_s,
                         particle_rate_hz=self.particle_rate_hz,
                         pot_radius_m=self.pot_radius_m, pot_height_m=self.pot_height_m)
        require_within(0.0, 10.0, can_mass_kg=self.can_mass_kg, water_kg=self.water_kg)
        require_within(0.0, 1.0, can_radius_m=self.can_radius_m,
                       spout_diameter_m=self.spout_diameter_m, discharge_coefficient=self.discharge_coefficient)
        require_within(0.0, 0.05, drop_diameter_m=self.drop_diameter_m)
        require_within(0.0, 2000.0, drops_per_s=self.drops_per_s, particle_rate_hz=self.particle_rate_hz)
        require_within(-1.0, 1.0, can_center_body_m=self.can_center_body_m, spout_body_m=self.spout_body_m)
        require_within(-WORLD_LIMIT_M, WORLD_LIMIT_M, pot_center_m=self.pot_center_m)
        require_within(0.0, MAX_SIZE_M, pot_radius_m=self.pot_radius_m, pot_height_m=self.pot_height_m)
        check_color(self.pot_color_rgb, "pot_color_rgb")


@dataclass(frozen=True)
class WateringCriteria:
    min_in_pot_fraction: float
    max_pos_err_rmse_m: float


def watering_pot(w: WateringParams) -> list[Cylinder]:
    """The pot: an upright cylinder `pot_height_m` tall below its top (the soil) at `pot_center_m`."""
    top = w.pot_center_m
    return [Cylinder("pot", (top[0], top[1], top[2] - 0.5 * w.pot_height_m), w.pot_radius_m, w.pot_height_m,
                     w.pot_color_rgb)]


def with_can(w: WateringParams, params: AirframeParams) -> AirframeParams:
    """The airframe with the can and its water on board: m = m_airframe + m_can + m_water."""
    body = dataclasses.replace(params.body, mass_kg=params.body.mass_kg + w.can_mass_kg + w.water_kg)
    return dataclasses.replace(params, body=body)


KIND = SceneKind(
    name="watering", params=WateringParams, criteria=WateringCriteria, geometry=watering_pot, payload=with_can,
    world="floatgs.sim.scenes.watering:WateringWorld",
    runner="floatgs.experiments.scene_watering:run_watering",
    config="floatgs.experiments.scene_watering:WateringConfig",
    plot="floatgs.experiments.scene_plots:plot_watering",
    metrics="floatgs.sim.scenes.watering:watering_metrics",
    bench=BenchCase("watering"),
)
