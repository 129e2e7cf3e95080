"""The simulated FLOAT's parameters: its controller's gains, served by name so that a ground station
(or the SITL's parameter protocol) can read and tune them while it flies. Each setter writes the
controller attribute the control law reads on its next tick."""

from __future__ import annotations

from typing import Any

from floatgs.parameters import ParamSpec, ParamTable

_AXES_XYZ = ("X", "Y", "Z")
_AXES_RPY = ("R", "P", "Y")

# (prefix, controller attribute, axes, min, max, what it is)
_VECTOR_GAINS = (
    ("FLT_POS_KP", "kp", _AXES_XYZ, 0.05, 30.0, "position gain, 1/s: velocity demanded per metre of error"),
    ("FLT_POS_KV", "kv", _AXES_XYZ, 0.05, 50.0, "velocity gain, 1/s: acceleration per m/s of error"),
    ("FLT_POS_KI", "ki", _AXES_XYZ, 0.0, 20.0, "position integral gain, 1/s^2"),
    ("FLT_ATT_KR", "kr", _AXES_RPY, 0.05, 60.0, "attitude gain, 1/s: body rate per radian of error"),
    ("FLT_RATE_KP", "kpw", _AXES_RPY, 0.001, 10.0, "rate gain, N m s/rad"),
    ("FLT_RATE_KI", "kiw", _AXES_RPY, 0.0, 20.0, "rate integral gain, N m/rad"),
)


def _vector_spec(controller: Any, prefix: str, attr: str, axes: tuple[str, ...], i: int,
                 lo: float, hi: float, text: str) -> ParamSpec:
    def get() -> float:
        return float(getattr(controller, attr)[i])

    def put(value: float) -> None:
        v = list(getattr(controller, attr))
        v[i] = float(value)
        setattr(controller, attr, tuple(v))
        if attr == "kiw":  # the integral's limit is a torque: keep it in N m for the new gain
            limit_nm = controller.params.control.rate_integral_limit_nm
            controller.rate_int_limit = tuple(limit_nm / k if k > 0 else 0.0 for k in controller.kiw)

    return ParamSpec(f"{prefix}_{axes[i]}", get, put, lo, hi, f"{text} ({axes[i].lower()} axis)")


def controller_parameters(controller: Any) -> ParamTable:
    """The gains of a `FlightController` as parameters (FLT_POS_KP_X, …, FLT_MODE_BLEND_S)."""
    table = ParamTable()
    for prefix, attr, axes, lo, hi, text in _VECTOR_GAINS:
        table.extend(_vector_spec(controller, prefix, attr, axes, i, lo, hi, text) for i in range(3))
    modes = controller.modes

    def set_blend(value: float) -> None:
        modes.blend_s = float(value)

    table.extend([ParamSpec("FLT_MODE_BLEND_S", lambda: modes.blend_s, set_blend, 0.1, 10.0,
                            "FA <-> UA switch blended over this many seconds")])
    return table
