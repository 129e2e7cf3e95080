"""Actuators as the hardware has them: motors lagging on rotor speed, servos with PWM frames,
deadband, zero offset and backlash. Stepped at the physics rate; plain floats.

Motors (`motors` on):   Ω̇ = (Ω_cmd − Ω)/τ (exact discretisation), Ω_cmd = √(f_cmd / kF), f = kF Ω².
Motors (`motors` off):  ḟ = (f_cmd − f)/τ as in the model; Ω = √(f / kF) only for what needs a speed.
Servos:  once per PWM frame the command (plus the servo's zero offset) passes the deadband into the
         servo's target; the shaft follows θ̇ = clamp((target − θ)/τ_s, ±rate_max); the vane follows
         the shaft through the backlash.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from floatgs.airframe.params import AirframeParams
from floatgs.airframe.servo_effects import backlash, deadband, frame_ticks


@dataclass(frozen=True)
class ServoSpec:
    backlash_rad: float = 0.0
    deadband_rad: float = 0.0
    zero_offsets_rad: tuple[float, float, float, float] = (0.0, 0.0, 0.0, 0.0)
    frame_period_s: float = 0.0
    frame_phase: int = 0  # physics steps into the first frame (random per seed)


@dataclass(frozen=True)
class MotorSpec:
    speed_lag: bool = False  # lag on Ω (thrust ∝ Ω²) instead of on thrust
    thrust_coefficient_n_s2: float = 3.2e-6
    time_constant_s: float | None = None  # None: the airframe's motor_time_constant_s


class HardwareActuators:
    """Same contract as `ActuatorModel` (set_command, step → live state list, reset, state), plus the
    rotor speeds `omega` (rad/s) and their rates `omega_dot` (rad/s²) of the last step."""

    def __init__(self, params: AirframeParams, dt_s: float, motors: MotorSpec, servos: ServoSpec) -> None:
        r, s = params.rotors, params.surfaces
        self.dt_s = dt_s
        tau = motors.time_constant_s if motors.time_constant_s is not None else r.motor_time_constant_s
        self.motor_alpha = 1.0 - math.exp(-dt_s / tau)
        self.speed_lag = motors.speed_lag
        self.kf = motors.thrust_coefficient_n_s2
        self.fmax = r.thrust_max_n
        self.limit = s.servo_limit_rad
        self.servo_gain = dt_s / s.servo_time_constant_s
        self.servo_step_max = math.radians(s.servo_rate_limit_deg_s) * dt_s
        self.play, self.band = servos.backlash_rad, servos.deadband_rad
        self.offsets = servos.zero_offsets_rad
        self.frame = frame_ticks(servos.frame_period_s, dt_s) if servos.frame_period_s > 0 else 1
        self.frame_phase = servos.frame_phase % self.frame
        self.reset()

    def reset(self, u: tuple[float, ...] | None = None) -> None:
        values = list(u) if u is not None else [0.0] * 6
        self.state = list(values)
        self.command = list(values)
        self.omega = [math.sqrt(max(values[0], 0.0) / self.kf), math.sqrt(max(values[1], 0.0) / self.kf)]
        self.omega_dot = [0.0, 0.0]
        # servo internals: target (after frame and deadband), shaft angle; the vane angle is state[2:]
        self.target = [values[i + 2] + self.offsets[i] for i in range(4)]
        self.shaft = list(self.target)
        for i in range(4):
            self.state[i + 2] = self.shaft[i]
        self.ticks = self.frame_phase

    def set_command(self, u: tuple[float, ...]) -> None:
        fmax, lim = self.fmax, self.limit
        f1, f2, a, b, c, d = u
        self.command = [fmax if f1 > fmax else 0.0 if f1 < 0.0 else f1,
                        fmax if f2 > fmax else 0.0 if f2 < 0.0 else f2,
                        lim if a > lim else -lim if a < -lim else a,
                        lim if b > lim else -lim if b < -lim else b,
                        lim if c > lim else -lim if c < -lim else c,
                        lim if d > lim else -lim if d < -lim else d]

    def step(self) -> list[float]:
        x, cmd, al, dt = self.state, self.command, self.motor_alpha, self.dt_s
        w, wd, kf = self.omega, self.omega_dot, self.kf
        if self.speed_lag:
            for i in (0, 1):
                d = (math.sqrt(cmd[i] / kf) - w[i]) * al
                w[i] += d
                wd[i] = d / dt
                x[i] = kf * w[i] * w[i]
        else:
            for i in (0, 1):
                x[i] += (cmd[i] - x[i]) * al
                new = math.sqrt(x[i] / kf) if x[i] > 0.0 else 0.0
                wd[i] = (new - w[i]) / dt
                w[i] = new
        self.ticks += 1
        tgt, sh, off = self.target, self.shaft, self.offsets
        if self.ticks >= self.frame:
            self.ticks = 0
            band = self.band
            for i in range(4):
                tgt[i] = deadband(tgt[i], cmd[i + 2] + off[i], band)
        g, mx, play = self.servo_gain, self.servo_step_max, self.play
        for i in range(4):
            d = (tgt[i] - sh[i]) * g
            sh[i] += mx if d > mx else -mx if d < -mx else d
            x[i + 2] = backlash(x[i + 2], sh[i], play) if play > 0.0 else sh[i]
        return x
