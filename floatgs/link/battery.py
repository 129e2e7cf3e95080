"""A LiPo pack drained by the rotors, for SITL battery telemetry.

Rotor power from momentum theory with a figure of merit M and drive (motor + ESC) efficiency η:
P_i = T_i^{3/2} / (M η √(2 ρ A)). Current I = ΣP_i / V + I_avionics; open-circuit voltage falls
linearly with the charge used, V = n (v_full - (v_full - v_empty) · used/capacity) - I R.
"""

from __future__ import annotations

from floatgs.airframe.power import rotor_power_w
from floatgs.link.config import BatteryParams

__all__ = ["Battery", "rotor_power_w"]


class Battery:
    """State of charge, voltage and current of the pack."""

    def __init__(self, params: BatteryParams, rotor_radius_m: float, air_density_kg_m3: float) -> None:
        self.p = params
        self.rotor_radius_m = rotor_radius_m
        self.air_density = air_density_kg_m3
        self.used_mah = 0.0
        self.energy_j = 0.0
        self.current_a = params.avionics_current_a
        self.voltage_v = params.cells * params.cell_full_v

    @property
    def remaining(self) -> float:
        """Fraction of capacity left, 0..1."""
        return max(0.0, 1.0 - self.used_mah / self.p.capacity_mah)

    def step(self, dt_s: float, thrusts_n: tuple[float, ...], armed: bool) -> None:
        p = self.p
        power = sum(float(rotor_power_w(t, self.rotor_radius_m, self.air_density, p.figure_of_merit,
                                  p.drive_efficiency)) for t in thrusts_n) if armed else 0.0
        ocv = p.cells * (p.cell_full_v - (p.cell_full_v - p.cell_empty_v) * (1.0 - self.remaining))
        current = power / max(ocv, 1e-3) + p.avionics_current_a
        self.current_a = current
        self.voltage_v = max(0.0, ocv - current * p.internal_resistance_ohm)
        self.used_mah += current * dt_s / 3.6
        self.energy_j += self.voltage_v * current * dt_s

    def cell_voltages_mv(self) -> list[int]:
        """Ten BATTERY_STATUS cell slots: the pack's cells (mV), then UINT16_MAX for unused slots."""
        cell = int(round(1000.0 * self.voltage_v / self.p.cells))
        return [cell] * self.p.cells + [65535] * (10 - self.p.cells)
