"""The ground station's side of the MAVLink mission protocol: upload, download and clear a plan of one
mission type (MISSION, FENCE, RALLY), with the protocol's time-outs and retries.

- Upload: MISSION_COUNT; the vehicle asks for each item (MISSION_REQUEST_INT, or the older
  MISSION_REQUEST) and we send that MISSION_ITEM_INT; its MISSION_ACK ends it. Silence for
  `timeout_s` (the protocol's default 1.5 s) resends what was last sent (the count, or the item last
  asked for), `retries` (5) times in a row at most.
- Download: MISSION_REQUEST_LIST → MISSION_COUNT; then MISSION_REQUEST_INT per seq, re-asked on silence;
  our MISSION_ACK (ACCEPTED) ends it.
- Clear: MISSION_CLEAR_ALL → MISSION_ACK, resent on silence.

Calls run in the caller's thread, one at a time; the I/O thread only hands messages over (`on_message`),
so a transfer never blocks the command path or the setpoint stream.
"""

from __future__ import annotations

import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from floatgs.link import mission_items as mi
from floatgs.link.codec import mavlink

TIMEOUT_S = 1.5
RETRIES = 5
HANDLED = frozenset({"MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ACK",
                     "MISSION_CURRENT", "MISSION_ITEM_REACHED"})


@dataclass
class MissionTransfer:
    """What one upload, download or clear came to."""

    ok: bool
    message: str
    items: list[mi.PlanItem] = field(default_factory=list)
    duration_s: float = 0.0
    resent: int = 0  # messages sent again after a silence


class MissionClient:
    def __init__(self, send: Callable[[Any], None], target: Callable[[], tuple[int, int] | None],
                 timeout_s: float = TIMEOUT_S, retries: int = RETRIES) -> None:
        self._send, self._target = send, target
        self.timeout_s, self.retries = timeout_s, retries
        self._cond = threading.Condition()
        self._inbox: deque[Any] = deque(maxlen=1000)
        self._call = threading.Lock()
        self.current_seq: int | None = None  # MISSION_CURRENT
        self.reached: list[int] = []  # MISSION_ITEM_REACHED, in order (the last 100)

    # -- from the I/O thread -------------------------------------------------------------------------
    def on_message(self, msg: Any) -> None:
        mtype = msg.get_type()
        if mtype == "MISSION_CURRENT":
            self.current_seq = int(msg.seq)
            return
        if mtype == "MISSION_ITEM_REACHED":
            self.reached = [*self.reached[-99:], int(msg.seq)]
            return
        with self._cond:
            self._inbox.append(msg)
            self._cond.notify_all()

    # -- callers ---------------------------------------------------------------------------------------
    def upload(self, items: list[mi.PlanItem], mission_type: int = mi.MAV_MISSION_TYPE_MISSION) -> MissionTransfer:
        mav = mavlink()
        with self._call:
            target = self._target()
            if target is None:
                return MissionTransfer(False, "upload: no vehicle detected")
            t0 = time.monotonic()
            self._drain()
            last: Any = mav.MAVLink_mission_count_message(target[0], target[1], len(items), mission_type)
            self._send(last)
            silent = resent = 0
            while True:
                msg = self._next(lambda m: m.get_type() in ("MISSION_REQUEST", "MISSION_REQUEST_INT", "MISSION_ACK")
                                 and _type_of(m) == mission_type)
                if msg is None:
                    silent += 1
                    if silent > self.retries:
                        return MissionTransfer(False, f"upload: no answer after {self.retries} retries", [],
                                               time.monotonic() - t0, resent)
                    self._send(last)
                    resent += 1
                    continue
                silent = 0
                if msg.get_type() == "MISSION_ACK":
                    ok = msg.type == mi.MAV_MISSION_ACCEPTED
                    text = f"uploaded {len(items)} items" if ok else f"upload: vehicle says {mi.result_name(msg.type)}"
                    return MissionTransfer(ok, text, list(items) if ok else [], time.monotonic() - t0, resent)
                if 0 <= msg.seq < len(items):
                    last = items[msg.seq].to_message(mav, target, msg.seq, mission_type, current=msg.seq == 0)
                    self._send(last)

    def download(self, mission_type: int = mi.MAV_MISSION_TYPE_MISSION) -> MissionTransfer:
        mav = mavlink()
        with self._call:
            target = self._target()
            if target is None:
                return MissionTransfer(False, "download: no vehicle detected")
            t0 = time.monotonic()
            self._drain()
            ask: Any = mav.MAVLink_mission_request_list_message(target[0], target[1], mission_type)
            count, resent = None, 0
            for _ in range(self.retries + 1):
                self._send(ask)
                msg = self._next(lambda m: m.get_type() == "MISSION_COUNT" and _type_of(m) == mission_type)
                if msg is not None:
                    count = int(msg.count)
                    break
                resent += 1
            if count is None:
                return MissionTransfer(False, f"download: no MISSION_COUNT after {self.retries} retries", [],
                                       time.monotonic() - t0, resent)
            items: list[mi.PlanItem] = []
            while len(items) < count:
                seq = len(items)
                ask = mav.MAVLink_mission_request_int_message(target[0], target[1], seq, mission_type)
                for _ in range(self.retries + 1):
                    self._send(ask)
                    msg = self._next(_item_of(seq, mission_type))
                    if msg is not None:
                        items.append(mi.PlanItem.from_message(msg))
                        break
                    resent += 1
                else:
                    return MissionTransfer(False, f"download: item {seq} never came", items,
                                           time.monotonic() - t0, resent)
            self._send(mav.MAVLink_mission_ack_message(target[0], target[1], mi.MAV_MISSION_ACCEPTED, mission_type))
            return MissionTransfer(True, f"downloaded {count} items", items, time.monotonic() - t0, resent)

    def clear(self, mission_type: int = mi.MAV_MISSION_TYPE_MISSION) -> MissionTransfer:
        mav = mavlink()
        with self._call:
            target = self._target()
            if target is None:
                return MissionTransfer(False, "clear: no vehicle detected")
            t0 = time.monotonic()
            self._drain()
            for attempt in range(self.retries + 1):
                self._send(mav.MAVLink_mission_clear_all_message(target[0], target[1], mission_type))
                msg = self._next(lambda m: m.get_type() == "MISSION_ACK" and _type_of(m) == mission_type)
                if msg is not None:
                    ok = msg.type == mi.MAV_MISSION_ACCEPTED
                    return MissionTransfer(ok, "cleared" if ok else f"clear: vehicle says {mi.result_name(msg.type)}",
                                           [], time.monotonic() - t0, attempt)
            return MissionTransfer(False, f"clear: no MISSION_ACK after {self.retries} retries", [],
                                   time.monotonic() - t0, self.retries)

    def _drain(self) -> None:
        with self._cond:
            self._inbox.clear()

    def _next(self, pred: Callable[[Any], bool]) -> Any | None:
        """The next message `pred` takes within `timeout_s` (others are dropped), else None."""
        deadline = time.monotonic() + self.timeout_s
        with self._cond:
            while True:
                while self._inbox:
                    msg = self._inbox.popleft()
                    if pred(msg):
                        return msg
                left = deadline - time.monotonic()
                if left <= 0:
                    return None
                self._cond.wait(left)


def _item_of(seq: int, mission_type: int) -> Callable[[Any], bool]:
    return lambda m: m.get_type() == "MISSION_ITEM_INT" and m.seq == seq and _type_of(m) == mission_type


def _type_of(msg: Any) -> int:
    """mission_type of a message (MAVLink 2 extension; pymavlink decodes a MAVLink 1 packet's as 0, MISSION)."""
    return int(msg.mission_type)
