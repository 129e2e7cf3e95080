"""SITL parameters (floatgs/link/sitl.toml) as typed, validated dataclasses."""

from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

from floatgs.config import load_section, read_toml, require_non_negative, require_positive
from floatgs.resources import package_file

DEFAULT_PATH = package_file("floatgs.link", "sitl.toml")


@dataclass(frozen=True)
class TelemetryRates:
    heartbeat_hz: float
    attitude_quaternion_hz: float
    attitude_hz: float
    local_position_ned_hz: float
    position_target_local_ned_hz: float
    attitude_target_hz: float
    actuator_output_status_hz: float
    servo_output_raw_hz: float
    named_values_hz: float
    battery_status_hz: float
    sys_status_hz: float
    extended_sys_state_hz: float

    def validate(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not 0.0 < v <= 500.0:
                raise ValueError(f"{f.name}: rate must be in (0, 500] Hz, got {v}")


@dataclass(frozen=True)
class FailsafeParams:
    link_timeout_s: float
    land_after_s: float
    landed_height_m: float
    landed_speed_m_s: float

    def validate(self) -> None:
        require_positive(link_timeout_s=self.link_timeout_s)
        require_non_negative(land_after_s=self.land_after_s, landed_height_m=self.landed_height_m,
                             landed_speed_m_s=self.landed_speed_m_s)


@dataclass(frozen=True)
class SitlConfig:
    telemetry: TelemetryRates
    failsafe: FailsafeParams


def load_sitl_config(path: str | Path | None = None) -> SitlConfig:
    """Load and validate the SITL parameters; ConfigError names the file and key on a bad one."""
    p = Path(path) if path is not None else DEFAULT_PATH
    return load_section(SitlConfig, read_toml(p), str(p))
