"""The mission protocol on each persona, driven by a plain pymavlink client written from the MAVLink
mission protocol page (upload: MISSION_COUNT → MISSION_REQUEST_INT per seq → MISSION_ITEM_INT →
MISSION_ACK; download: MISSION_REQUEST_LIST → MISSION_COUNT → MISSION_REQUEST_INT → MISSION_ITEM_INT →
our MISSION_ACK; clear: MISSION_CLEAR_ALL → MISSION_ACK), not from our ground station."""

from __future__ import annotations

import os
import time

os.environ["MAVLINK20"] = "1"  # before pymavlink picks its wire protocol

import pytest  # noqa: E402
from link_support import free_udp_port, running_sitl  # noqa: E402
from pymavlink import mavutil  # noqa: E402

from floatgs.link import mission_items as mi  # noqa: E402

MISSION, FENCE = mi.MAV_MISSION_TYPE_MISSION, mi.MAV_MISSION_TYPE_FENCE


class Gcs:
    def __init__(self, port: int) -> None:
        self.conn = mavutil.mavlink_connection(f"udpin:127.0.0.1:{port}", source_system=255, source_component=190)
        self.mav = self.conn.mav
        hb = self.wait("HEARTBEAT", 20, lambda m: m.get_srcComponent() == 1)
        assert hb is not None, "no heartbeat from the flight controller"
        self.target = (hb.get_srcSystem(), 1)

    def wait(self, mtype: str, timeout_s: float, pred=lambda m: True):
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            m = self.conn.recv_match(blocking=True, timeout=max(0.01, deadline - time.monotonic()))
            if m is not None and m.get_type() == mtype and pred(m):
                return m
        return None

    def item(self, seq: int, it: mi.PlanItem, kind: int = MISSION) -> None:
        self.mav.send(it.to_message(mavutil.mavlink, self.target, seq, kind))

    def upload(self, items: list[mi.PlanItem], kind: int = MISSION) -> int | None:
        self.mav.mission_count_send(*self.target, len(items), kind)
        while True:
            m = self.wait("MISSION_REQUEST_INT", 3) if items else None
            ack = None
            if m is None:
                ack = self.wait("MISSION_ACK", 3)
                return None if ack is None else ack.type
            self.item(m.seq, items[m.seq], kind)
            if m.seq == len(items) - 1:
                ack = self.wait("MISSION_ACK", 3)
                return None if ack is None else ack.type

    def download(self, kind: int = MISSION) -> list[mi.PlanItem]:
        self.mav.mission_request_list_send(*self.target, kind)
        count = self.wait("MISSION_COUNT", 3, lambda m: m.mission_type == kind)
        assert count is not None, "no MISSION_COUNT"
        items = []
        for seq in range(count.count):
            self.mav.mission_request_int_send(*self.target, seq, kind)
            m = self.wait("MISSION_ITEM_INT", 3, lambda m, s=seq: m.seq == s)
            assert m is not None, f"item {seq} never came"
            items.append(mi.PlanItem.from_message(m))
        self.mav.mission_ack_send(*self.target, mi.MAV_MISSION_ACCEPTED, kind)
        return items


@pytest.fixture(params=["px4", "ardupilot", "float"])
def gcs(request):
    port = free_udp_port()
    with running_sitl(f"udpout:127.0.0.1:{port}", autopilot=request.param) as (sim, server):
        g = Gcs(port)
        try:
            yield g, server, request.param
        finally:
            g.conn.close()


def _mission() -> list[mi.PlanItem]:
    return [mi.at(mi.MAV_CMD_NAV_TAKEOFF, 0, 0, 1.0), mi.at(mi.MAV_CMD_NAV_WAYPOINT, 0.5, 0.2, 1.0),
            mi.plain(mi.MAV_CMD_DO_CHANGE_SPEED, (1, 0.5, -1, 0)), mi.at(mi.MAV_CMD_NAV_WAYPOINT, -0.3, 0.4, 1.2),
            mi.plain(mi.MAV_CMD_NAV_LAND)]


def test_upload_download_round_trip_and_clear_on_each_persona(gcs):
    g, server, _ = gcs
    items = _mission()
    assert g.upload(items) == mi.MAV_MISSION_ACCEPTED
    assert g.download() == items
    fence = [mi.at(mi.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, 0, 0, 0, (2.0,))]
    assert g.upload(fence, FENCE) == mi.MAV_MISSION_ACCEPTED
    assert g.download(FENCE) == fence and g.download() == items  # stored per type
    g.mav.mission_clear_all_send(*g.target, MISSION)
    ack = g.wait("MISSION_ACK", 3)
    assert ack is not None and ack.type == mi.MAV_MISSION_ACCEPTED and ack.mission_type == MISSION
    assert g.download() == [] and g.download(FENCE) == fence


def test_a_lost_item_is_asked_for_again_and_a_wrong_seq_is_an_invalid_sequence(gcs):
    g, server, _ = gcs
    items = _mission()[:2]
    g.mav.mission_count_send(*g.target, 2, MISSION)
    first = g.wait("MISSION_REQUEST_INT", 3)
    assert first is not None and first.seq == 0
    t0 = time.monotonic()  # our item 0 "is lost": say nothing
    again = g.wait("MISSION_REQUEST_INT", 4)
    assert again is not None and again.seq == 0 and time.monotonic() - t0 > 1.0  # re-asked after its time-out
    g.item(1, items[1])  # out of order
    ack = g.wait("MISSION_ACK", 3)
    assert ack is not None and ack.type == mi.MAV_MISSION_INVALID_SEQUENCE
    g.item(0, items[0])  # the transfer goes on
    nxt = g.wait("MISSION_REQUEST_INT", 3)
    assert nxt is not None and nxt.seq == 1
    g.item(1, items[1])
    ack = g.wait("MISSION_ACK", 3)
    assert ack is not None and ack.type == mi.MAV_MISSION_ACCEPTED
    assert g.download() == items


def test_an_item_the_autopilot_does_not_take_is_refused(gcs):
    g, server, autopilot = gcs
    fa_ua = [mi.at(mi.MAV_CMD_NAV_TAKEOFF, 0, 0, 1.0), mi.plain(mi.MAV_CMD_FLOAT_SET_CONTROL_MODE, (2,))]
    expected = mi.MAV_MISSION_ACCEPTED if autopilot == "float" else mi.MAV_MISSION_UNSUPPORTED
    assert g.upload(fa_ua) == expected
    local = [mi.PlanItem(mi.MAV_CMD_NAV_WAYPOINT, frame=1)]  # MAV_FRAME_LOCAL_NED: PX4 refuses it
    assert g.upload(local) == mi.MAV_MISSION_UNSUPPORTED_FRAME
