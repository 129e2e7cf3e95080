"""The vehicle's side of the MAVLink mission protocol, for the SITL: one plan per mission type (MISSION,
FENCE, RALLY), uploaded, downloaded and cleared by any ground station.

- MISSION_COUNT starts an upload: we ask for each seq with MISSION_REQUEST_INT and re-ask after
  `timeout_s` of silence (`retries` times, then MISSION_ACK OPERATION_CANCELLED); an item with another
  seq than the one asked for is answered MISSION_ACK INVALID_SEQUENCE (the transfer goes on, the right
  seq is asked for again); the last item ends it with MISSION_ACK ACCEPTED, or the first item the
  persona does not take (UNSUPPORTED / UNSUPPORTED_FRAME; the plan kept is the old one).
- MISSION_REQUEST_LIST → MISSION_COUNT; MISSION_REQUEST_INT / MISSION_REQUEST → MISSION_ITEM_INT.
- MISSION_CLEAR_ALL → that type emptied, MISSION_ACK ACCEPTED.
- MISSION_SET_CURRENT → the mission's current item (MISSION_CURRENT says it).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from floatgs.link import mission_items as mi

TIMEOUT_S = 1.5
RETRIES = 5
MAX_ITEMS = 500  # per type; more is MAV_MISSION_NO_SPACE
HANDLED = frozenset({"MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT",
                     "MISSION_REQUEST", "MISSION_CLEAR_ALL", "MISSION_ACK", "MISSION_SET_CURRENT"})


@dataclass
class _Upload:
    peer: tuple[int, int]
    mission_type: int
    count: int
    items: list[mi.PlanItem]
    asked_s: float
    silent: int = 0


class MissionServer:
    """`send(msg)` sends from the flight controller; `check(item, mission_type)` is the persona's
    verdict on one item (MAV_MISSION_RESULT, ACCEPTED when it flies it); `changed(mission_type)` is told
    when a plan is replaced or cleared."""

    def __init__(self, mav: Any, send: Callable[[Any], None], check: Callable[[mi.PlanItem, int], int],
                 changed: Callable[[int], None], timeout_s: float = TIMEOUT_S, retries: int = RETRIES) -> None:
        self.mav, self._send, self._check, self._changed = mav, send, check, changed
        self.timeout_s, self.retries = timeout_s, retries
        self.plans: dict[int, list[mi.PlanItem]] = {t: [] for t in mi.MISSION_TYPES.values()}
        self.current = 0  # the mission item being flown (or to fly next)
        self.requests_sent = 0
        self._upload: _Upload | None = None

    def handle(self, msg: Any) -> None:
        mtype = msg.get_type()
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        kind = int(msg.mission_type) if mtype != "MISSION_SET_CURRENT" else mi.MAV_MISSION_TYPE_MISSION
        if kind not in self.plans:
            self._ack(peer, kind, mi.MAV_MISSION_UNSUPPORTED)
            return
        if mtype == "MISSION_COUNT":
            self._start_upload(peer, kind, int(msg.count))
        elif mtype == "MISSION_ITEM_INT":
            self._item(peer, kind, msg)
        elif mtype == "MISSION_REQUEST_LIST":
            self._send(self.mav.MAVLink_mission_count_message(peer[0], peer[1], len(self.plans[kind]), kind))
        elif mtype in ("MISSION_REQUEST_INT", "MISSION_REQUEST"):
            plan = self.plans[kind]
            if 0 <= msg.seq < len(plan):
                self._send(plan[msg.seq].to_message(self.mav, peer, msg.seq, kind, current=msg.seq == self.current))
            else:
                self._ack(peer, kind, mi.MAV_MISSION_INVALID_SEQUENCE)
        elif mtype == "MISSION_CLEAR_ALL":
            self.plans[kind] = []
            if kind == mi.MAV_MISSION_TYPE_MISSION:
                self.current = 0
            self._ack(peer, kind, mi.MAV_MISSION_ACCEPTED)
            self._changed(kind)
        elif mtype == "MISSION_SET_CURRENT" and 0 <= msg.seq < len(self.plans[kind]):
            self.current = int(msg.seq)
            self.send_current()
        # MISSION_ACK from the ground station ends its download: nothing to do

    def pump(self, now: float | None = None) -> None:
        """Re-ask for the awaited item after a silence; give up after `retries`."""
        up = self._upload
        now = time.monotonic() if now is None else now
        if up is None or now - up.asked_s < self.timeout_s:
            return
        up.silent += 1
        if up.silent > self.retries:
            self._upload = None
            self._ack(up.peer, up.mission_type, mi.MAV_MISSION_OPERATION_CANCELLED)
            return
        self._request(up, now)

    def current_message(self) -> Any:
        """MISSION_CURRENT: the current item and the mission's length."""
        return self.mav.MAVLink_mission_current_message(self.current, len(self.plans[mi.MAV_MISSION_TYPE_MISSION]))

    def send_current(self) -> None:
        self._send(self.current_message())

    def reached(self, seq: int) -> None:
        self._send(self.mav.MAVLink_mission_item_reached_message(seq))

    # -- upload ----------------------------------------------------------------------------------------
    def _start_upload(self, peer: tuple[int, int], kind: int, count: int) -> None:
        if count > MAX_ITEMS:
            self._ack(peer, kind, mi.MAV_MISSION_NO_SPACE)
            return
        if count == 0:
            self._upload = None
            self.plans[kind] = []
            self._ack(peer, kind, mi.MAV_MISSION_ACCEPTED)
            self._changed(kind)
            return
        self._upload = _Upload(peer, kind, count, [], 0.0)  # a new COUNT restarts a transfer under way
        self._request(self._upload, time.monotonic())

    def _request(self, up: _Upload, now: float) -> None:
        up.asked_s = now
        self.requests_sent += 1
        self._send(self.mav.MAVLink_mission_request_int_message(up.peer[0], up.peer[1], len(up.items),
                                                                up.mission_type))

    def _item(self, peer: tuple[int, int], kind: int, msg: Any) -> None:
        up = self._upload
        if up is None or up.peer != peer or up.mission_type != kind:
            self._ack(peer, kind, mi.MAV_MISSION_DENIED if up is not None else mi.MAV_MISSION_ERROR)
            return
        if msg.seq != len(up.items):
            if msg.seq != len(up.items) - 1:  # a repeat of the last one is harmless
                self._ack(peer, kind, mi.MAV_MISSION_INVALID_SEQUENCE)
            return
        item = mi.PlanItem.from_message(msg)
        verdict = self._check(item, kind)
        if verdict != mi.MAV_MISSION_ACCEPTED:
            self._upload = None
            self._ack(peer, kind, verdict)
            return
        up.items.append(item)
        up.silent = 0
        if len(up.items) < up.count:
            self._request(up, time.monotonic())
            return
        self._upload = None
        self.plans[kind] = up.items
        if kind == mi.MAV_MISSION_TYPE_MISSION:
            self.current = 0
        self._ack(peer, kind, mi.MAV_MISSION_ACCEPTED)
        self._changed(kind)

    def _ack(self, peer: tuple[int, int], kind: int, result: int) -> None:
        self._send(self.mav.MAVLink_mission_ack_message(peer[0], peer[1], result, kind))
