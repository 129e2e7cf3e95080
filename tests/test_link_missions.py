"""Missions that switch FA / UA need a FLOAT component: without one they refuse to start."""

from floatgs.ui.limits import Workspace
from floatgs.ui.missions import FIGURE8_BIMODAL, FIGURE8_FA, MissionControl, build_mission, switches_control_mode
from floatgs.vehicle import Capabilities, CommandResult, VehicleState


class _Autopilot:
    """A plain PX4-like vehicle: setpoints and FA / UA commands recorded, no FLOAT component."""

    def __init__(self, float_component):
        self.float_component, self.setpoints, self.modes = float_component, [], []

    def state(self):
        return VehicleState(float_component=self.float_component, autopilot_mode="OFFBOARD")

    def set_setpoint(self, sp):
        self.setpoints.append(sp)
        return CommandResult(True, "setpoint")

    def set_control_mode(self, mode):
        self.modes.append(mode)
        return CommandResult(True, "mode")


def test_a_bimodal_mission_refuses_a_vehicle_without_a_float_component():
    traj = build_mission(FIGURE8_BIMODAL, Workspace())
    assert switches_control_mode(traj)
    mc = MissionControl()
    plain = _Autopilot(float_component=False)
    r = mc.start(Capabilities.of(plain), traj, FIGURE8_BIMODAL)
    assert not r.accepted and "FLOAT" in r.message
    assert plain.setpoints == [] and plain.modes == [] and not mc.running(Capabilities.of(plain))
    floaty = _Autopilot(float_component=True)
    assert mc.start(Capabilities.of(floaty), traj, FIGURE8_BIMODAL).accepted
    mc.stop(Capabilities.of(floaty))
    assert floaty.setpoints and floaty.modes  # streamed, with its FA / UA switches
    # the trajectories carry velocity and acceleration: one setpoint message has them all
    assert floaty.setpoints[-1].velocity_m_s is not None and floaty.setpoints[-1].acceleration_m_s2 is not None


def test_the_fa_figure8_also_sets_the_control_mode():
    assert switches_control_mode(build_mission(FIGURE8_FA, Workspace()))
