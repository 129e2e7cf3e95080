"""The SITL flying its uploaded mission on the simulated FLOAT, item by item, and guarding its geofence.

Flown items: NAV_TAKEOFF (z m above home; airborne already: climb there), NAV_WAYPOINT (param1 hold s,
param2 acceptance radius m, 0: 0.10 m; param4 yaw deg, NaN: keep), NAV_LAND (where it is), NAV_RETURN_TO_LAUNCH,
DO_CHANGE_SPEED (param2 m/s: the FLOAT's FLT_SPEED_MAX) and the FLOAT's FA / UA command
(MAV_CMD_USER_1, param1 1 FA / 2 UA; the FLOAT persona only). Each item done is MISSION_ITEM_REACHED,
each new current item MISSION_CURRENT. Home is where the vehicle was when the mission started. The
runner acts on the vehicle from the failsafe thread (its own clock): a dead ground-station link does
not stop it.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from floatgs.link import mission_items as mi
from floatgs.link import protocol
from floatgs.link.geofence import Geofence
from floatgs.vehicle import Setpoint, VehicleState

if TYPE_CHECKING:
    from floatgs.link.sitl import SitlServer

ACCEPT_RADIUS_M = 0.10  # a waypoint without its own acceptance radius is reached this close
CLIMB_DONE_M = 0.05  # a take-off is done this close below its height
FLOWN = frozenset({mi.MAV_CMD_NAV_TAKEOFF, mi.MAV_CMD_NAV_WAYPOINT, mi.MAV_CMD_NAV_LAND,
                   mi.MAV_CMD_NAV_RETURN_TO_LAUNCH, mi.MAV_CMD_DO_CHANGE_SPEED})
ENDS_DISARMED = frozenset({mi.MAV_CMD_NAV_LAND, mi.MAV_CMD_NAV_RETURN_TO_LAUNCH})


class MissionRunner:
    def __init__(self, server: SitlServer) -> None:
        self.server = server
        self.vehicle = server.vehicle
        self.active = False
        self.home_m = (0.0, 0.0, 0.0)
        self.completed = 0  # missions flown to their end
        self._issued = False
        self._hold_until: float | None = None
        self._target: tuple[float, float, float] | None = None
        self._fence_breach = ""

    @property
    def plan(self) -> list[mi.PlanItem]:
        return self.server.missions.plans[mi.MAV_MISSION_TYPE_MISSION]

    def start(self, st: VehicleState, first_seq: int = 0) -> str:
        """Start at `first_seq` (or the current item, if later); '' when started, else why not."""
        if not self.plan or first_seq >= len(self.plan):
            return "no mission uploaded"
        if not st.armed:
            return "disarmed"
        missions = self.server.missions
        missions.current = max(first_seq, missions.current) if missions.current < len(self.plan) else first_seq
        self.home_m, self.active, self._issued = st.position_m, True, False
        missions.send_current()
        return ""

    def stop(self) -> None:
        self.active = False

    def tick(self, now: float, st: VehicleState) -> None:
        if not self.active:
            return
        missions = self.server.missions
        if missions.current >= len(self.plan):
            self._finish()
            return
        item = self.plan[missions.current]
        if not st.armed:
            if item.command in ENDS_DISARMED:
                missions.reached(missions.current)
                self._finish()
            else:
                self.active = False
                self.server.say("Mission aborted: disarmed", self.server.mav.MAV_SEVERITY_WARNING)
            return
        if not self._issued:
            self._issued, self._hold_until = True, None
            self._issue(item, st)
        if self._done(item, st, now):
            missions.reached(missions.current)
            missions.current += 1
            self._issued = False
            if missions.current >= len(self.plan):
                self._finish()
            else:
                missions.send_current()

    def _finish(self) -> None:
        self.active = False
        self.completed += 1
        self.server.say("Mission finished")
        self.server.persona.mission_finished()

    def _issue(self, item: mi.PlanItem, st: VehicleState) -> None:
        v, hz = self.vehicle, self.home_m[2]
        cmd = item.command
        self._target = None
        if cmd == mi.MAV_CMD_NAV_TAKEOFF:
            height = max(0.1, item.z)
            self._target = (st.position_m[0], st.position_m[1], hz + height)
            if st.position_m[2] > hz + CLIMB_DONE_M:  # already in the air: climb (or descend) there
                v.set_setpoint(Setpoint(self._target, (0.0, 0.0, st.rpy_rad[2])))
            else:
                v.takeoff(height)
        elif cmd == mi.MAV_CMD_NAV_WAYPOINT:
            e, n, up = item.local_m
            self._target = (e, n, hz + up)
            yaw = st.rpy_rad[2] if math.isnan(item.params[3]) else math.pi / 2 - math.radians(item.params[3])
            v.set_setpoint(Setpoint(self._target, (0.0, 0.0, yaw)))
        elif cmd == mi.MAV_CMD_NAV_LAND:
            v.land()
        elif cmd == mi.MAV_CMD_NAV_RETURN_TO_LAUNCH:
            v.return_home()
        elif cmd == mi.MAV_CMD_DO_CHANGE_SPEED and item.params[1] > 0:
            v.set_parameter("FLT_SPEED_MAX", item.params[1])
        elif cmd == mi.MAV_CMD_FLOAT_SET_CONTROL_MODE and int(item.params[0]) in protocol.CONTROL_MODES:
            v.set_control_mode(protocol.CONTROL_MODES[int(item.params[0])])

    def _done(self, item: mi.PlanItem, st: VehicleState, now: float) -> bool:
        if item.command in ENDS_DISARMED:
            return False  # done when it has landed and disarmed (tick)
        if self._target is None:
            return True  # a DO_ command: done once issued
        if item.command == mi.MAV_CMD_NAV_TAKEOFF:
            return st.position_m[2] > self._target[2] - CLIMB_DONE_M
        radius = item.params[1] if item.params[1] > 0 else ACCEPT_RADIUS_M
        if math.dist(st.position_m, self._target) > radius:
            return False
        if self._hold_until is None:
            self._hold_until = now + max(0.0, item.params[0])
        return now >= self._hold_until

    # -- geofence --------------------------------------------------------------------------------------
    def fence_step(self, st: VehicleState) -> None:
        """Armed and outside the fence the persona's parameters enable: its action, once per breach."""
        persona = self.server.persona
        rules = persona.fence_rules()
        fence = Geofence.from_plan(self.server.missions.plans[mi.MAV_MISSION_TYPE_FENCE])
        home_z = self.home_m[2] if self.active else self.server.standing_height_m
        what = fence.breach(st.position_m, rules.alt_max_m, home_z, rules.area) if st.armed and rules.enabled else ""
        if what and not self._fence_breach:
            self.active = False  # the breach action replaces the mission
            self.server.say(f"Geofence breached ({what}): {rules.action}", self.server.mav.MAV_SEVERITY_CRITICAL)
            persona.fence_action(rules.action, st)
        self._fence_breach = what
