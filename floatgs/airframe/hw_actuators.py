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

from floatgs.airframe.actuators import clamp_command
from floatgs.airframe.params import AirframeParams
from floatgs.airframe.servo_effects import frame_ticks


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
    rotor speeds `omega` (rad/s, one live list) and their rates `omega_dot` (rad/s²) of the last step."""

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
        self.omega = [0.0, 0.0]
        self._step_consts = (self.motor_alpha, dt_s, self.kf, self.servo_gain, self.servo_step_max, 0.5 * self.play,
                             self.band, self.frame)
        self.reset()

    def reset(self, u: tuple[float, ...] | None = None) -> None:
        values = list(u) if u is not None else [0.0] * 6
        self.state = list(values)
        self.command = list(values)
        self.omega_command = (math.sqrt(max(values[0], 0.0) / self.kf), math.sqrt(max(values[1], 0.0) / self.kf))
        # in place: `omega` is a live list its readers keep (the IMU's vibration follows it)
        self.omega[:] = (math.sqrt(max(values[0], 0.0) / self.kf), math.sqrt(max(values[1], 0.0) / self.kf))
        self.omega_dot = [0.0, 0.0]
        # servo internals: target (after frame and deadband), shaft angle; the vane angle is state[2:]
        self.target = [values[i + 2] + self.offsets[i] for i in range(4)]
        self.shaft = list(self.target)
        for i in range(4):
            self.state[i + 2] = self.shaft[i]
        self.ticks = self.frame_phase

    def set_command(self, u: tuple[float, ...]) -> None:
        self.command = clamp_command(u, self.fmax, self.limit)
        if self.speed_lag:  # the rotor speeds the ESCs are asked for, √(f_cmd / kF)
            kf = self.kf
            self.omega_command = (math.sqrt(self.command[0] / kf), math.sqrt(self.command[1] / kf))

    def step(self) -> list[float]:
        """Advance one physics step; returns the actuator state (the live list). Unrolled, its
        constants in one tuple: it runs twice a control tick (the loops and the per-servo calls of
        `backlash`/`deadband` cost more than the arithmetic)."""
        x, cmd, w, wd = self.state, self.command, self.omega, self.omega_dot
        al, dt, kf, g, mx, h, band, frame = self._step_consts
        if self.speed_lag:
            wc = self.omega_command
            d = (wc[0] - w[0]) * al
            w[0] += d
            wd[0] = d / dt
            x[0] = kf * w[0] * w[0]
            d = (wc[1] - w[1]) * al
            w[1] += d
            wd[1] = d / dt
            x[1] = kf * w[1] * w[1]
        else:
            x[0] += (cmd[0] - x[0]) * al
            x[1] += (cmd[1] - x[1]) * al
            n0 = math.sqrt(x[0] / kf) if x[0] > 0.0 else 0.0
            n1 = math.sqrt(x[1] / kf) if x[1] > 0.0 else 0.0
            wd[0], wd[1] = (n0 - w[0]) / dt, (n1 - w[1]) / dt
            w[0], w[1] = n0, n1
        tgt, sh = self.target, self.shaft
        ticks = self.ticks + 1
        if ticks >= frame:  # a PWM frame: the commands (plus zero offsets) through the deadband
            ticks = 0  # (`deadband`, inlined)
            o0, o1, o2, o3 = self.offsets
            c0, c1, c2, c3 = cmd[2] + o0, cmd[3] + o1, cmd[4] + o2, cmd[5] + o3
            t0, t1, t2, t3 = tgt
            tgt[0] = c0 if abs(c0 - t0) > band else t0
            tgt[1] = c1 if abs(c1 - t1) > band else t1
            tgt[2] = c2 if abs(c2 - t2) > band else t2
            tgt[3] = c3 if abs(c3 - t3) > band else t3
        self.ticks = ticks
        t0, t1, t2, t3 = tgt
        s0, s1, s2, s3 = sh
        d0, d1, d2, d3 = (t0 - s0) * g, (t1 - s1) * g, (t2 - s2) * g, (t3 - s3) * g
        s0 += mx if d0 > mx else -mx if d0 < -mx else d0
        s1 += mx if d1 > mx else -mx if d1 < -mx else d1
        s2 += mx if d2 > mx else -mx if d2 < -mx else d2
        s3 += mx if d3 > mx else -mx if d3 < -mx else d3
        sh[0], sh[1], sh[2], sh[3] = s0, s1, s2, s3
        # backlash: the vane follows the shaft only across the play (see `backlash`)
        _, _, v0, v1, v2, v3 = x
        x[2] = s0 - h if v0 < s0 - h else s0 + h if v0 > s0 + h else v0
        x[3] = s1 - h if v1 < s1 - h else s1 + h if v1 > s1 + h else v1
        x[4] = s2 - h if v2 < s2 - h else s2 + h if v2 > s2 + h else v2
        x[5] = s3 - h if v3 < s3 - h else s3 + h if v3 > s3 + h else v3
        return x
