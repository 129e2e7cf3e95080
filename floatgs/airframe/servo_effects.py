"""Servo imperfections (pure functions): backlash, deadband, and the PWM frame's sample and hold."""

from __future__ import annotations


def backlash(output: float, drive: float, play: float) -> float:
    """Gear-train backlash (play b): the output follows the drive only once the drive has crossed the
    gap, y⁺ = clamp(y, x − b/2, x + b/2). Reversing the drive moves nothing for b; 0.5–1.5° on a
    20 g metal-gear servo."""
    h = 0.5 * play
    lo, hi = drive - h, drive + h
    return lo if output < lo else hi if output > hi else output


def deadband(target: float, command: float, width: float) -> float:
    """Servo deadband: the servo's target changes only when the command leaves it by more than the
    width, x⁺ = u if |u − x| > d else x (0.1–0.4° for this class; the amplifier ignores smaller errors)."""
    return command if abs(command - target) > width else target


def frame_ticks(frame_period_s: float, physics_dt_s: float) -> int:
    """Physics steps per PWM frame (≥ 1): a servo takes a new command once a frame and holds it."""
    return max(1, int(round(frame_period_s / physics_dt_s)))
