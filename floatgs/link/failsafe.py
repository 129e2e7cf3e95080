"""Link-loss failsafe of a FLOAT vehicle (docs/mavlink.md, "Failsafe"), as a small state machine.

armed and no ground-station HEARTBEAT for `link_timeout_s` → HOLD (hold the position where the link
was lost); `land_after_s` in HOLD → LAND (descend where it is, then disarm once landed). Only a
setpoint arriving over a live link ends HOLD / LAND (`resume`); disarming resets it.
"""

from __future__ import annotations

import math

from floatgs.link.protocol import GUIDANCE_HOLD, GUIDANCE_LAND, GUIDANCE_SETPOINT


class Failsafe:
    def __init__(self, link_timeout_s: float = 2.0, land_after_s: float = 5.0) -> None:
        if not link_timeout_s > 0:
            raise ValueError(f"link_timeout_s: must be positive, got {link_timeout_s}")
        if not land_after_s >= 0:
            raise ValueError(f"land_after_s: must not be negative, got {land_after_s}")
        self.link_timeout_s = link_timeout_s
        self.land_after_s = land_after_s
        self.state = GUIDANCE_SETPOINT
        self._since_s = math.nan
        self.triggered = 0

    def link_ok(self, now_s: float, last_gcs_heartbeat_s: float) -> bool:
        return now_s - last_gcs_heartbeat_s < self.link_timeout_s

    def update(self, now_s: float, last_gcs_heartbeat_s: float, armed: bool) -> str | None:
        """Advance; returns "hold" or "land" on the tick that enters that state, else None."""
        if not armed:
            self.state = GUIDANCE_SETPOINT
            return None
        if self.state == GUIDANCE_SETPOINT and not self.link_ok(now_s, last_gcs_heartbeat_s):
            self.state, self._since_s = GUIDANCE_HOLD, now_s
            self.triggered += 1
            return "hold"
        if self.state == GUIDANCE_HOLD and now_s - self._since_s >= self.land_after_s:
            self.state, self._since_s = GUIDANCE_LAND, now_s
            return "land"
        return None

    def resume(self) -> bool:
        """A setpoint came over a live link: back to following setpoints. True if a failsafe ended."""
        ended = self.state != GUIDANCE_SETPOINT
        self.state = GUIDANCE_SETPOINT
        return ended

    @property
    def active(self) -> bool:
        return self.state != GUIDANCE_SETPOINT
