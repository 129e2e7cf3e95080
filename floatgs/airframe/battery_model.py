"""A LiPo pack's discharge curve and the thrust it lets the rotors make (pure functions).

The pack's load and sag are `floatgs.airframe.power`'s (rotor power by momentum theory, I from
P = (V_oc − I R) I); the realism profile replaces its linear open-circuit voltage by a measured-shape
discharge curve, V_oc = n · v_cell(SoC) (piecewise linear between points), and makes the thrust at
equal command follow the voltage, T = T_ref (V / V_ref)²: an ESC maps its command to a duty cycle,
rotor speed follows the voltage and thrust Ω², so a 4S pack sagging from 16.4 V to 14.4 V loses ≈ 23 %
thrust (px4ctrl's thrust model).
"""

from __future__ import annotations

import bisect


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
