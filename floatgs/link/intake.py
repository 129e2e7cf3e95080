"""Load shedding on a UDP receive path: a storm of any message cannot starve heartbeat handling.

Parsing a MAVLink packet in Python costs tens of microseconds; reading a datagram and looking at its
header costs about one. So a receiver parses every datagram while it keeps up; when it falls behind
(a read ran out of time with datagrams still coming, until one finds the socket empty) or past a budget
of `PARSE_RATE_HZ` messages a second (with a burst of `PARSE_BURST`, more than a full parameter list)
it reads datagrams without parsing them, counting them as shed — except a lone HEARTBEAT or
COMMAND_ACK of the vehicle followed, which is always parsed. The socket is thus drained faster than
a flood fills it, the kernel does not drop the heartbeats among the flood, and the link-loss check
keeps seeing them (or their absence). Datagrams from other senders than the one a port talks to
have a budget of their own (`STRAY_RATE_HZ`), so a storm from elsewhere cannot shed the vehicle's.
"""

from __future__ import annotations

PARSE_RATE_HZ = 5000.0  # messages a second parsed beyond the priority ones (our SITL sends ~300)
PARSE_BURST = 5000.0
STRAY_RATE_HZ = 500.0  # the same from senders a one-peer port ignores: their storm spends their own budget
PRIORITY_MESSAGES = frozenset({0, 77})  # HEARTBEAT (link-loss detection), COMMAND_ACK (commands)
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

    `priority_source`: the (system, component) whose HEARTBEAT / COMMAND_ACK pass when the bucket is
    empty (None: anyone's, before a vehicle is found)."""

    def __init__(self, rate_hz: float = PARSE_RATE_HZ, burst: float = PARSE_BURST) -> None:
        if not (rate_hz > 0 and burst >= 1):
            raise ValueError(f"intake: rate_hz must be positive and burst ≥ 1, got {rate_hz}, {burst}")
        self.rate_hz, self.burst = rate_hz, burst
        self.tokens = burst
        self._last_s: float | None = None
        self.priority_source: tuple[int, int] | None = None
        self.shed = 0  # datagrams read and dropped unparsed

    def admit(self, data: bytes, from_peer: bool, now_s: float, behind: bool = False) -> bool:
        """Parse this datagram (True), or drop it unread (False, counted in `shed`); `behind`: the
        receiver is not keeping up (only priority messages are parsed then)."""
        if self._last_s is not None:
            self.tokens = min(self.burst, self.tokens + (now_s - self._last_s) * self.rate_hz)
        self._last_s = now_s
        if self.tokens > 0 and not behind:
            return True
        head = lone_packet_header(data)
        if (from_peer and head is not None and head[2] in PRIORITY_MESSAGES
                and (self.priority_source is None or head[:2] == self.priority_source)):
            return True
        self.shed += 1
        return False

    def charge(self, messages: int) -> None:
        """`messages` were parsed out of an admitted datagram."""
        self.tokens -= messages
