"""Actuator dynamics: rotors as first-order lags, servos rate-limited plus first order, all saturating."""

from __future__ import annotations

import math
from typing import Protocol

from floatgs.airframe.params import AirframeParams


class ActuatorDynamics(Protocol):
    """What the simulation steps: six actuators (f1, f2, θ1, θ2, δ1, δ2) with a state and a command."""

    state: list[float]
    command: list[float]

    def reset(self, u: tuple[float, ...] | None = None) -> None: ...

    def set_command(self, u: tuple[float, ...]) -> None: ...

    def step(self) -> list[float]: ...


def clamp_command(u: tuple[float, ...], thrust_max_n: float, servo_limit_rad: float) -> list[float]:
    """The command the actuators take: rotor thrusts clamped to [0, f_max], vane angles to ±limit."""
    fmax, lim = thrust_max_n, servo_limit_rad
    f1, f2, a, b, c, d = u
    return [fmax if f1 > fmax else 0.0 if f1 < 0.0 else f1,
            fmax if f2 > fmax else 0.0 if f2 < 0.0 else f2,
            lim if a > lim else -lim if a < -lim else a,
            lim if b > lim else -lim if b < -lim else b,
            lim if c > lim else -lim if c < -lim else c,
            lim if d > lim else -lim if d < -lim else d]


class ActuatorModel:
    """Stateful actuator dynamics of the six FLOAT actuators, stepped at the physics rate.

    Rotors:  ḟ = (f_cmd − f)/τ_m, discretised exactly, f_cmd clamped to [0, f_max].
    Servos:  θ̇ = clamp((θ_cmd − θ)/τ_s, ±rate_max), θ_cmd clamped to ±limit.
    """

    def __init__(self, params: AirframeParams, dt_s: float) -> None:
        r, s = params.rotors, params.surfaces
        self.dt_s = dt_s
        self.motor_alpha = 1.0 - math.exp(-dt_s / r.motor_time_constant_s)
        self.fmax = r.thrust_max_n
        self.limit = s.servo_limit_rad
        self.servo_gain = dt_s / s.servo_time_constant_s
        self.servo_step_max = math.radians(s.servo_rate_limit_deg_s) * dt_s
        self.state = [0.0] * 6
        self.command = [0.0] * 6

    def reset(self, u: tuple[float, ...] | None = None) -> None:
        """Set both the actuators and their command, e.g. to a hover trim."""
        values = list(u) if u is not None else [0.0] * 6
        self.state = list(values)
        self.command = list(values)

    def set_command(self, u: tuple[float, ...]) -> None:
        self.command = clamp_command(u, self.fmax, self.limit)

    def step(self) -> list[float]:
        """Advance one physics step; returns the actuator state (the live list)."""
        x, cmd = self.state, self.command
        al = self.motor_alpha
        x[0] += (cmd[0] - x[0]) * al
        x[1] += (cmd[1] - x[1]) * al
        g, mx = self.servo_gain, self.servo_step_max
        d2, d3, d4, d5 = (cmd[2] - x[2]) * g, (cmd[3] - x[3]) * g, (cmd[4] - x[4]) * g, (cmd[5] - x[5]) * g
        x[2] += mx if d2 > mx else -mx if d2 < -mx else d2
        x[3] += mx if d3 > mx else -mx if d3 < -mx else d3
        x[4] += mx if d4 > mx else -mx if d4 < -mx else d4
        x[5] += mx if d5 > mx else -mx if d5 < -mx else d5
        return x
