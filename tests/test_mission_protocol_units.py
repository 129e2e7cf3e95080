"""The mission protocol's time-outs and give-ups on both sides, and the geofence's geometry, without a link."""

from __future__ import annotations

from floatgs.link import mission_items as mi
from floatgs.link.codec import mavlink
from floatgs.link.geofence import Geofence
from floatgs.link.mission_client import MissionClient
from floatgs.link.mission_server import MissionServer


def test_a_silent_vehicle_gets_the_count_again_then_the_upload_gives_up():
    sent = []
    client = MissionClient(sent.append, lambda: (1, 1), timeout_s=0.02, retries=3)
    r = client.upload([mi.at(mi.MAV_CMD_NAV_WAYPOINT, 0, 0, 1)])
    assert not r.ok and "3 retries" in r.message
    assert [m.get_type() for m in sent] == ["MISSION_COUNT"] * 4 and r.resent == 3


def test_no_target_is_said_before_anything_is_sent():
    sent = []
    r = MissionClient(sent.append, lambda: None).download()
    assert not r.ok and "no vehicle" in r.message and sent == []


def test_the_vehicle_re_asks_then_cancels_a_stalled_upload():
    mav = mavlink()
    sent = []
    server = MissionServer(mav, sent.append, lambda item, kind: mi.MAV_MISSION_ACCEPTED, lambda kind: None,
                           timeout_s=1.0, retries=2)
    msg = mav.MAVLink_mission_count_message(1, 1, 3, mi.MAV_MISSION_TYPE_MISSION)
    msg._header.srcSystem, msg._header.srcComponent = 255, 190
    server.handle(msg)
    asked = sent[-1].seq if sent else None
    t = server._upload.asked_s if server._upload else 0.0
    server.pump(t + 0.5)  # not yet
    server.pump(t + 1.1)
    server.pump(t + 2.2)
    server.pump(t + 3.3)  # the third silence: given up
    kinds = [m.get_type() for m in sent]
    assert asked == 0 and kinds == ["MISSION_REQUEST_INT"] * 3 + ["MISSION_ACK"]
    assert sent[-1].type == mi.MAV_MISSION_OPERATION_CANCELLED and sent[-1].target_system == 255
    assert server.plans[mi.MAV_MISSION_TYPE_MISSION] == []


def test_polygon_circle_and_ceiling():
    square = [mi.at(mi.MAV_CMD_NAV_FENCE_POLYGON_VERTEX_INCLUSION, e, n, 0, (4,))
              for e, n in ((0, 0), (2, 0), (2, 2), (0, 2))]
    circle = [mi.at(mi.MAV_CMD_NAV_FENCE_CIRCLE_INCLUSION, -3, 0, 0, (1.0,))]
    fence = Geofence.from_plan(square + circle)
    assert len(fence.polygons) == 1 and len(fence.circles) == 1
    assert fence.inside(1.0, 1.0) and fence.inside(-3.5, 0.2) and not fence.inside(-1.0, 1.0)
    assert fence.breach((1.0, 1.0, 3.0), 2.0, 0.5) == "altitude"
    assert fence.breach((3.0, 1.0, 1.0), 2.0, 0.5) == "area"
    assert fence.breach((3.0, 1.0, 1.0), None, 0.5, use_area=False) == ""
    assert Geofence().inside(100.0, 100.0)  # no area: nowhere is outside


def test_local_metres_survive_the_wire_to_a_centimetre():
    for e, n in ((0.0, 0.0), (3.21, -4.56), (-25.0, 12.5)):
        back = mi.wire_to_local(*mi.local_to_wire(e, n))
        assert abs(back[0] - e) < 0.01 and abs(back[1] - n) < 0.01
