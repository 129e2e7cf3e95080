"""pymavlink set-up and one MAVLink endpoint: open a connection string, send (thread-safe), receive.

MAVLink 2 with the `ardupilotmega` dialect (a superset of common.xml, so ArduPilot and PX4 telemetry
decode too). Every message received and sent goes to the session's .tlog when one is open.
"""

from __future__ import annotations

import logging
import os
import re
import socket
import threading
import time
from typing import Any

os.environ["MAVLINK20"] = "1"  # before pymavlink picks its wire protocol

from pymavlink import mavutil  # noqa: E402

from floatgs.link.intake import STRAY_RATE_HZ, UDP_RCVBUF_BYTES, Intake  # noqa: E402
from floatgs.link.signing import SigningStore, apply_signing  # noqa: E402
from floatgs.link.tlog import TlogWriter  # noqa: E402

log = logging.getLogger("floatgs.link")
DIALECT = "ardupilotmega"
mavutil.set_dialect(DIALECT)

_NET_PREFIXES = ("udpin:", "udpout:", "udp:", "udpbcast:", "tcp:", "tcpin:")
_HOSTPORT = re.compile(r"^[^:\s]+:(\d+)$")
RECEIVE_BUDGET_S = 0.02  # one receive() reads at most this long: the I/O loop's heartbeat and checks still run
URL_HELP = ("expected udpin:HOST:PORT, udpout:HOST:PORT, tcp:HOST:PORT, tcpin:HOST:PORT "
            "or a serial device such as /dev/ttyUSB0,57600")


def mavlink() -> Any:
    """The generated dialect module (message classes, enums, constants)."""
    return mavutil.mavlink


def parse_url(url: str) -> tuple[str, int | None]:
    """Validate a connection string; return (device for pymavlink, baud or None). Raises ValueError naming it."""
    if not isinstance(url, str) or not url.strip():
        raise ValueError(f"url: empty connection string ({URL_HELP})")
    url = url.strip()
    for prefix in _NET_PREFIXES:
        if url.startswith(prefix):
            rest = url[len(prefix):]
            m = _HOSTPORT.match(rest)
            if not m or not 0 < int(m.group(1)) < 65536:
                raise ValueError(f"url: {url!r}: bad HOST:PORT after {prefix!r} ({URL_HELP})")
            return url, None
    if url.startswith("/dev/") or url.upper().startswith("COM"):
        device, _, baud = _split_baud(url)
        if baud is not None and baud <= 0:
            raise ValueError(f"url: {url!r}: baud rate must be positive")
        return device, baud
    raise ValueError(f"url: {url!r}: unknown connection string ({URL_HELP})")


def _split_baud(url: str) -> tuple[str, str, int | None]:
    for sep in (",", ":"):
        if sep in url:
            device, _, baud = url.rpartition(sep)
            try:
                return device, sep, int(baud)
            except ValueError as exc:
                raise ValueError(f"url: {url!r}: baud rate {baud!r} is not an integer") from exc
    return url, "", None


def open_connection(url: str, source_system: int, source_component: int) -> Any:
    """A pymavlink mavfile for `url`; OSError if it cannot be opened (port in use, no device, refused)."""
    device, baud = parse_url(url)
    kwargs: dict[str, Any] = {"source_system": source_system, "source_component": source_component,
                              "dialect": DIALECT}
    if device.startswith("tcp:"):
        kwargs["retries"] = 0
    if baud is not None:
        kwargs["baud"] = baud
    conn = mavutil.mavlink_connection(device, **kwargs)
    conn.mav.robust_parsing = True
    return conn


class Endpoint:
    """One open MAVLink connection: thread-safe `send`, `receive` for the one I/O thread, .tlog, signing."""

    def __init__(self, url: str, source_system: int, source_component: int,
                 signing_key: bytes | None = None, tlog_path: str | None = None, *,
                 one_peer: bool = False, signing_state: str | None = None) -> None:
        """`one_peer`: a UDP port talks to one peer only — `lock_peer` names it (a udpin port) or it is
        the destination (udpout); datagrams from anyone else are parsed, counted as `stray` and dropped,
        and nothing is sent to them. `signing_state`: a file that keeps the signing timestamps across
        restarts (floatgs.link.signing)."""
        self.url = url
        self.conn = open_connection(url, source_system, source_component)
        self.mav = self.conn.mav
        self._send_lock = threading.Lock()
        self._component_seq: dict[int, int] = {}  # the next sequence number of each other component we send as
        self.tlog: TlogWriter | None = None
        self.tlog_error = ""
        if tlog_path:
            try:
                self.tlog = TlogWriter(tlog_path)
            except OSError as exc:
                self.tlog_error = f"tlog disabled: cannot open {tlog_path}: {exc.strerror or exc}"
                log.warning(self.tlog_error)
        self.signed = signing_key is not None
        self.signing_store: SigningStore | None = None
        if signing_key is not None:
            apply_signing(self.conn, signing_key)
            if signing_state:
                self.signing_store = SigningStore(signing_state, self.conn)
        self.bad_packets = 0  # BAD_DATA, and datagrams ending in a partial packet
        self.received = 0
        self.datagrams = 0
        self._udp = isinstance(self.conn, mavutil.mavudp)
        self.intake = Intake()  # what to parse of our peer's datagrams (all of them on a port of many peers)
        self.stray_intake = Intake(STRAY_RATE_HZ, STRAY_RATE_HZ)  # ... of anyone else's
        self.behind = False  # the last receive() ran out of time with datagrams still coming
        if self._udp:
            self.conn.port.setsockopt(socket.SOL_SOCKET, socket.SO_RCVBUF, UDP_RCVBUF_BYTES)
        self._tcp_client = isinstance(self.conn, mavutil.mavtcp)
        self._readable = False
        self.one_peer = one_peer and self._udp
        self.peer: tuple[str, int] | None = None
        self.stray = 0  # messages from a sender that is not our peer (dropped)
        self.stray_vehicles: dict[int, tuple[int, int]] = {}  # system id → (autopilot, type): stray vehicles heard
        self._senders: dict[int, tuple[str, int]] = {}  # id of a message of the last receive() → its UDP sender
        if self.one_peer and not self.conn.udp_server:
            host, port = self.conn.destination_addr
            self.peer = (socket.gethostbyname(host), int(port))

    def send(self, msg: Any, component_id: int | None = None) -> None:
        """Pack and send one message (any thread), as `component_id` when given (a second component
        of this system)."""
        with self._send_lock:
            if component_id is None or component_id == self.mav.srcComponent:
                self.mav.send(msg)
            else:  # its own sequence, as a separate process on a real vehicle has (receivers count loss by it)
                mav = self.mav
                own = mav.srcComponent, mav.seq
                mav.srcComponent, mav.seq = component_id, self._component_seq.get(component_id, 0)
                try:
                    mav.send(msg)
                finally:
                    self._component_seq[component_id] = mav.seq
                    mav.srcComponent, mav.seq = own
            if self.tlog is not None:
                self.tlog.write(msg.get_msgbuf())

    @property
    def shed(self) -> int:
        """Datagrams read and dropped unparsed (floatgs.link.intake)."""
        return self.intake.shed + self.stray_intake.shed

    def sender_of(self, msg: Any) -> tuple[str, int] | None:
        """The UDP address a message of the latest `receive()` came from (None off UDP)."""
        return self._senders.get(id(msg))

    def lock_peer(self, addr: tuple[str, int] | None) -> None:
        """A one-peer udpin port: talk to `addr` only from now on (None: nobody until the next lock)."""
        if not (self.one_peer and self.conn.udp_server):
            return
        self.peer = addr
        self.conn.clients = {addr} if addr is not None else set()
        self.conn.clients_last_alive = {addr: time.time()} if addr is not None else {}

    def wait(self, timeout_s: float) -> None:
        """Block until data may be readable or `timeout_s` passed."""
        self._readable = bool(self.conn.select(timeout_s)) if timeout_s > 0 else False

    def receive(self) -> list[Any]:
        """The messages that can be read now, for at most `RECEIVE_BUDGET_S` (BAD_DATA counted and dropped).

        On UDP each datagram is parsed on its own and a partial packet at its end is dropped: a packet
        never spans datagrams, so a truncated datagram cannot splice into the next one. Behind, or past
        the intake's budget, datagrams are read and dropped unparsed (floatgs.link.intake).
        """
        out: list[Any] = []
        self._senders = {}
        deadline = time.monotonic() + RECEIVE_BUDGET_S
        if self._udp:
            behind, self.behind = self.behind, True
            while (now := time.monotonic()) < deadline:
                got = self._recv_datagram()
                if got is None:
                    self.behind = False  # caught up
                    break
                data, addr = got
                self.datagrams += 1
                from_peer = not (self.one_peer and self.peer is not None and addr != self.peer)
                if (self.intake if from_peer else self.stray_intake).admit(data, from_peer, now, behind):
                    self._parse_datagram(data, addr, from_peer, out)
            return out
        before = self.mav.total_bytes_received
        while time.monotonic() < deadline:
            msg = self.conn.recv_msg()
            if msg is None:
                break
            self._accept(msg, out)
        if self._tcp_client and self._readable and self.mav.total_bytes_received == before:
            raise ConnectionResetError(f"{self.url}: the peer closed the connection")  # readable, yet EOF
        return out

    def _parse_datagram(self, data: bytes, addr: tuple[str, int], from_peer: bool, out: list[Any]) -> None:
        try:
            msgs = self.mav.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - whatever the bytes, a bad datagram is only counted
            msgs = []
            self.bad_packets += 1
            self._reset_parser()
        if self.mav.buf_len() > 0:
            self.bad_packets += 1
            self._reset_parser()
        (self.intake if from_peer else self.stray_intake).charge(len(msgs))
        for msg in msgs:
            if not from_peer:
                self.stray += 1
                if (msg.get_type() == "HEARTBEAT" and msg.autopilot != 8 and msg.type not in (6, 18, 26, 27)
                        and len(self.stray_vehicles) < 32):  # a flight controller (not GCS, companion, ...)
                    self.stray_vehicles[msg.get_srcSystem()] = (msg.autopilot, msg.type)
                continue
            self._senders[id(msg)] = addr
            self._accept(msg, out)

    def _recv_datagram(self) -> tuple[bytes, tuple[str, int]] | None:
        """One datagram (possibly empty) and its sender, or None when none is waiting; keeps mavudp's
        peer bookkeeping (a one-peer port learns its peer from `lock_peer` only)."""
        c = self.conn
        try:
            data, addr = c.port.recvfrom(65535)
        except (BlockingIOError, InterruptedError, ConnectionRefusedError):
            return None
        if c.udp_server and not self.one_peer:
            c.clients.add(addr)
            c.clients_last_alive[addr] = time.time()
        elif c.broadcast:
            c.last_address = addr
        return data, addr

    def _accept(self, msg: Any, out: list[Any]) -> None:
        if msg.get_type() == "BAD_DATA":
            self.bad_packets += 1
            return
        if self._udp:
            self.conn.post_message(msg)  # sequence / loss accounting, as recv_msg does
        self.received += 1
        if self.tlog is not None:
            self.tlog.write(msg.get_msgbuf())
        out.append(msg)

    def _reset_parser(self) -> None:
        self.mav.buf = bytearray()
        self.mav.buf_index = 0
        self.mav.expected_length = mavlink().HEADER_LEN_V1 + 2

    def packet_loss_pct(self) -> float:
        return float(self.conn.packet_loss())

    def local_address(self) -> tuple[str, int] | None:
        port = getattr(self.conn, "port", None)
        try:
            return port.getsockname() if port is not None else None
        except OSError:
            return None

    def close(self) -> None:
        if self.signing_store is not None:
            self.signing_store.save()
        try:
            self.conn.close()
        except Exception:  # noqa: BLE001 - closing a dead port must not raise
            pass
        if self.tlog is not None:
            self.tlog.close()
