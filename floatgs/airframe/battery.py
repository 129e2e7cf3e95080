"""The one battery model: a LiPo pack's open-circuit voltage, its sag under load, its state of charge,
and the thrust it lets the rotors make (plain floats; every pack in the project is a `Pack`).

    V_oc = n · v_cell(SoC)            v_cell piecewise linear between points: the realism profile's
                                      measured-shape discharge curve, or the airframe's linear
                                      [power] cell_empty_v … cell_full_v (two points)
    P = (V_oc − I R) I  ⇒  I = (V_oc − √(V_oc² − 4 R P)) / 2R,   V = V_oc − I R
    SoC ← SoC − I dt / (3.6 C_mAh)
    time left at the present draw t = 3.6 C_mAh SoC / I   (the charge left over the present current)

Thrust at equal command follows the voltage, T = T_ref (V / V_ref)²: an ESC maps its command to a
duty cycle, rotor speed follows the voltage and thrust Ω², so a 4S pack sagging from 16.4 V to 14.4 V
loses ≈ 23 % thrust (px4ctrl's thrust model).
"""

from __future__ import annotations

import bisect
import math


def cell_voltage(charge: float, charge_points: tuple[float, ...], volts: tuple[float, ...]) -> float:
    """Open-circuit voltage of one cell at state of charge `charge` (0..1), linear between points."""
    c = 0.0 if charge < 0.0 else 1.0 if charge > 1.0 else charge
    i = min(max(bisect.bisect_right(charge_points, c), 1), len(charge_points) - 1)
    c0, c1 = charge_points[i - 1], charge_points[i]
    return volts[i - 1] + (volts[i] - volts[i - 1]) * (c - c0) / (c1 - c0)


def thrust_scale(voltage_v: float, reference_voltage_v: float) -> float:
    """Thrust at equal command relative to the thrust map's: (V / V_ref)²."""
    r = voltage_v / reference_voltage_v
    return r * r


def battery_current_a(power_w: float, v_oc: float, internal_resistance_ohm: float) -> float:
    """Current drawing `power_w` at the terminals: P = (V_oc − I R) I, I = (V_oc − √(V_oc² − 4RP)) / 2R.

    A load beyond the pack's maximum power V_oc² / 4R draws the current of that maximum, V_oc / 2R."""
    power = power_w if power_w > 0.0 else 0.0
    if internal_resistance_ohm == 0.0:
        return power / v_oc
    disc = v_oc * v_oc - 4.0 * internal_resistance_ohm * power
    return (v_oc - math.sqrt(disc if disc > 0.0 else 0.0)) / (2.0 * internal_resistance_ohm)


def time_remaining_s(charge: float, capacity_mah: float, current_a: float) -> float:
    """Seconds until the pack is empty at the present current, 3.6 C_mAh SoC / I (NaN while it draws none)."""
    if not current_a > 0.0:
        return math.nan
    return 3.6 * capacity_mah * max(charge, 0.0) / current_a


class Pack:
    """A pack of `cells` cells in series: `step(power_w, dt_s)` drains it; `charge` (0..1),
    `voltage_v` (terminal, under the last load), `current_a`, `used_mah` and `energy_j` follow."""

    def __init__(self, cells: int, capacity_mah: float, internal_resistance_ohm: float,
                 charge_points: tuple[float, ...], cell_voltage_points_v: tuple[float, ...],
                 charge: float = 1.0) -> None:
        self.cells, self.capacity_mah, self.resistance_ohm = cells, capacity_mah, internal_resistance_ohm
        self.points, self.volts = charge_points, cell_voltage_points_v
        self.start_charge = self.charge = charge
        self.current_a = 0.0
        self.energy_j = 0.0
        self.voltage_v = self.open_circuit_v()

    @property
    def time_remaining_s(self) -> float:
        """Seconds to empty at the last current (NaN before any load)."""
        return time_remaining_s(self.charge, self.capacity_mah, self.current_a)

    def recharge(self, charge: float = 1.0) -> None:
        """A freshly charged pack (Reset): at `charge`, nothing drawn yet."""
        self.start_charge = self.charge = charge
        self.current_a = 0.0
        self.energy_j = 0.0
        self.voltage_v = self.open_circuit_v()

    @property
    def used_mah(self) -> float:
        return (self.start_charge - self.charge) * self.capacity_mah

    def open_circuit_v(self) -> float:
        return self.cells * cell_voltage(self.charge, self.points, self.volts)

    def step(self, power_w: float, dt_s: float) -> None:
        """Draw `power_w` for `dt_s`: the current and terminal voltage at the present charge, then
        the charge it takes (never below empty)."""
        ocv = self.open_circuit_v()
        current = battery_current_a(power_w, ocv, self.resistance_ohm)
        self.current_a = current
        self.voltage_v = ocv - current * self.resistance_ohm
        self.energy_j += self.voltage_v * current * dt_s
        c = self.charge - current * dt_s / (3.6 * self.capacity_mah)
        self.charge = c if c > 0.0 else 0.0
