"""A LiPo pack under load and the thrust it lets the rotors make (pure functions).

Open-circuit voltage from a discharge curve, V_oc = n · v_cell(SoC) (piecewise linear in the state of
charge), terminal voltage V = V_oc − I R (sag), and the thrust of a rotor at equal command
T = T_ref (V / V_ref)²: an ESC maps its command to a duty cycle, rotor speed follows the voltage and
thrust Ω², so a 4S pack sagging from 16.4 V to 14.4 V loses ≈ 23 % thrust (px4ctrl's thrust model).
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


def rotor_power(thrust_n: float, air_density_kg_m3: float, disk_area_m2: float, figure_of_merit: float,
                drive_efficiency: float) -> float:
    """Electrical power of one rotor, momentum theory: P = T^{3/2} / (M η √(2 ρ A))."""
    t = thrust_n if thrust_n > 0.0 else 0.0
    return t * math.sqrt(t) / (figure_of_merit * drive_efficiency * math.sqrt(2.0 * air_density_kg_m3 * disk_area_m2))


def terminal_voltage(open_circuit_v: float, power_w: float, resistance_ohm: float) -> float:
    """Voltage under a load drawing `power_w`: V = V_oc − I R with I = P / V, the larger root of
    V² − V_oc V + P R = 0 (the pack at most halves its voltage: past that P cannot be drawn)."""
    disc = open_circuit_v * open_circuit_v - 4.0 * power_w * resistance_ohm
    return 0.5 * (open_circuit_v + math.sqrt(disc)) if disc > 0.0 else 0.5 * open_circuit_v


def thrust_scale(voltage_v: float, reference_voltage_v: float) -> float:
    """Thrust at equal command relative to the thrust map's: (V / V_ref)²."""
    r = voltage_v / reference_voltage_v
    return r * r
