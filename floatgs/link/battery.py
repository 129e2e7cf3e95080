"""The battery the SITL reports: the vehicle's own pack (the simulated vehicle's `Pack`,
floatgs.airframe.battery, as its `VehicleState` carries it), in BATTERY_STATUS / SYS_STATUS units.

Current I = P / V (the electrical power drawn at the terminal voltage), charge used
(1 − SoC) × capacity, energy drawn E = ∫ P dt, time to empty at the present draw, and the level the
flight controller judges (BATTERY_STATUS.charge_state, MAV_BATTERY_CHARGE_STATE); a vehicle that
reports no battery (NaN) is sent as "unknown" (UINT16_MAX voltage, −1 current and remaining), as MAVLink defines.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from floatgs.airframe.power import PowerParams
from floatgs.vehicle import BATTERY_LEVELS, VehicleState

UNKNOWN_MV = 65535


class BatteryReport(NamedTuple):
    voltage_v: float  # NaN: unknown
    current_a: float
    remaining: float  # state of charge, 0..1
    used_mah: float
    energy_j: float
    cells: int
    time_remaining_s: float = math.nan  # NaN: unknown
    level: str = ""  # one of BATTERY_LEVELS, "": not judged

    def charge_state(self) -> int:
        """MAV_BATTERY_CHARGE_STATE: OK 1, LOW 2, CRITICAL 3, EMERGENCY 4 (0: undefined)."""
        return BATTERY_LEVELS.index(self.level) + 1 if self.level in BATTERY_LEVELS else 0

    @property
    def known(self) -> bool:
        return math.isfinite(self.voltage_v) and math.isfinite(self.remaining)

    def cell_voltages_mv(self) -> list[int]:
        """Ten BATTERY_STATUS cell slots: the pack's cells (mV; the first ten), then UINT16_MAX for unused slots."""
        cell = int(round(1000.0 * self.voltage_v / self.cells)) if self.known else UNKNOWN_MV
        n = min(self.cells, 10)
        return [cell] * n + [UNKNOWN_MV] * (10 - n)


def battery_report(st: VehicleState, pack: PowerParams, level: str | None = None) -> BatteryReport:
    """The state's battery figures with the pack's cell count and capacity; `level` the flight
    controller's verdict (None: the vehicle's own, `st.battery_level`)."""
    v, p = st.battery_v, st.power_w
    current = p / v if math.isfinite(p) and math.isfinite(v) and v > 0.0 else math.nan
    return BatteryReport(v, current, st.battery_soc, (1.0 - st.battery_soc) * pack.capacity_mah,
                         st.energy_wh * 3600.0, pack.cells, st.battery_time_s,
                         st.battery_level if level is None else level)
