"""Load shedding on a UDP receive path: a storm of any message cannot starve heartbeat handling.

Parsing a MAVLink packet in Python costs tens of microseconds; reading a datagram and looking at its
header costs about one. So a receiver parses every datagram while it keeps up. Past a budget of
`PARSE_RATE_HZ` messages a second (a burst of `PARSE_BURST`, more than a full parameter list), or
when it falls behind (a read ran out of time with datagrams still coming, until a read finds the
socket empty; then only `BEHIND_RATE_HZ` of its peer's are parsed), it reads datagrams without
parsing them, counting them as shed — except a lone HEARTBEAT or COMMAND_ACK of the vehicle
followed (on a vehicle: a lone HEARTBEAT or command), which is always parsed. The socket is thus
drained faster than a flood fills it, the kernel does not drop the heartbeats among the flood, and
the link-loss check keeps seeing them (or their absence). Datagrams from other senders than the one
a port talks to have a budget of their own (`STRAY_RATE_HZ`), so a storm from elsewhere cannot shed
the vehicle's.
"""

from __future__ import annotations

PARSE_RATE_HZ = 5000.0  # messages a second parsed beyond the priority ones (our SITL sends ~300)
PARSE_BURST = 5000.0
STRAY_RATE_HZ = 500.0  # the same from senders a one-peer port ignores: their storm spends their own budget
BEHIND_RATE_HZ = 300.0  # behind, the peer's messages are still parsed at this rate (and others' not at all),
#                         so the vehicle's telemetry (~300 messages/s) goes on through a storm from elsewhere
PRIORITY_MESSAGES = frozenset({0, 77})  # HEARTBEAT (link-loss detection), COMMAND_ACK (commands)
VEHICLE_PRIORITY_MESSAGES = frozenset({0, 75, 76})  # on a vehicle: HEARTBEAT (failsafe), COMMAND_INT / _LONG
UDP_RCVBUF_BYTES = 4 << 20  # asked of the kernel (capped by net.core.rmem_max): bursts wait, not dropped
_V2, _V1 = 0xFD, 0xFE


def lone_packet_header(data: bytes) -> tuple[int, int, int] | None:
    """(system, component, message id) of a datagram that is exactly one MAVLink packet, else None
    (several packets, a fragment, not MAVLink)."""
    if len(data) >= 12 and data[0] == _V2:
        signature = 13 if data[2] & 1 else 0
        if len(data) == 12 + data[1] + signature:
            return data[5], data[6], data[7] | data[8] << 8 | data[9] << 16
    elif len(data) >= 8 and data[0] == _V1 and len(data) == 8 + data[1]:
        return data[3], data[4], data[5]
    return None


class Intake:
    """Which datagrams to parse: a token bucket of messages, and priority messages past it.

    `priority_source`: the (system, component) whose `priority_messages` pass when the bucket is empty
    (None: anyone's, before a vehicle is found)."""

    def __init__(self, rate_hz: float = PARSE_RATE_HZ, burst: float = PARSE_BURST) -> None:
        if not (rate_hz > 0 and burst >= 1):
            raise ValueError(f"intake: rate_hz must be positive and burst ≥ 1, got {rate_hz}, {burst}")
        self.rate_hz, self.burst = rate_hz, burst
        self.tokens = burst
        self.behind_tokens = BEHIND_RATE_HZ
        self._last_s: float | None = None
        self.priority_source: tuple[int, int] | None = None
        self.priority_messages = PRIORITY_MESSAGES
        self.shed = 0  # datagrams read and dropped unparsed

    def admit(self, data: bytes, from_peer: bool, now_s: float, behind: bool = False) -> bool:
        """Parse this datagram (True), or drop it unread (False, counted in `shed`); `behind`: the
        receiver is not keeping up (priority messages are parsed then, and the peer's within
        `BEHIND_RATE_HZ`)."""
        if self._last_s is not None:
            dt = now_s - self._last_s
            self.tokens = min(self.burst, self.tokens + dt * self.rate_hz)
            self.behind_tokens = min(BEHIND_RATE_HZ, self.behind_tokens + dt * BEHIND_RATE_HZ)
        self._last_s = now_s
        if self.tokens > 0 and (not behind or (from_peer and self.behind_tokens > 0)):
            return True
        head = lone_packet_header(data)
        if (from_peer and head is not None and head[2] in self.priority_messages
                and (self.priority_source is None or head[:2] == self.priority_source)):
            return True
        self.shed += 1
        return False

    def charge(self, messages: int) -> None:
        """`messages` were parsed out of an admitted datagram."""
        self.tokens -= messages
        self.behind_tokens -= messages
