"""The simulated FLOAT's own battery monitor: the pack's level from its state of charge against the
airframe's [power] `low_charge` and `critical_charge`, rising only during a flight (a charged pack, at
a Reset, starts it again), and what the FLOAT says and does on reaching each level: low is a warning
with the time left, critical lands an armed drone."""

from __future__ import annotations

from floatgs.airframe.battery import Pack
from floatgs.airframe.power import PowerParams
from floatgs.vehicle import BATTERY_CRITICAL, BATTERY_LOW, BATTERY_OK, battery_severity, battery_time_text


class BatteryWatch:
    """The level the FLOAT has reached (`level`, one of BATTERY_LEVELS) and what it does about it."""

    def __init__(self, power: PowerParams) -> None:
        self.power = power
        self.level = BATTERY_OK

    def recharge(self) -> None:
        self.level = BATTERY_OK

    def update(self, pack: Pack, armed: bool) -> tuple[str, bool] | None:
        """On reaching a new level: (the status text, whether to land now); None while it stays."""
        p, soc = self.power, pack.charge
        level = BATTERY_CRITICAL if soc < p.critical_charge else BATTERY_LOW if soc < p.low_charge else BATTERY_OK
        if battery_severity(level) <= battery_severity(self.level):
            return None
        self.level = level
        left = battery_time_text(pack.time_remaining_s)
        if level == BATTERY_LOW:
            return f"battery low: {soc:.0%} left, {left}", False
        if armed:
            return f"failsafe: battery critical ({soc:.0%}, {left}), landing", True
        return f"battery critical: {soc:.0%} left", False
