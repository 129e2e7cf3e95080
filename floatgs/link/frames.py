"""The one place where floatgs frames meet MAVLink frames.

floatgs: world ENU (x east, y north, z up), body FLU (x forward, y left, z up), quaternions
(w, x, y, z) body → world. MAVLink: local NED (x north, y east, z down), body FRD (x forward,
y right, z down), quaternions (w, x, y, z) FRD → NED.

Both changes of frame are proper 180° rotations, so each map is its own inverse:

    v_NED = M v_ENU,  M = [[0,1,0],[1,0,0],[0,0,-1]]  (180° about (1,1,0)/√2),  q_M = (0, 1/√2, 1/√2, 0)
    v_FRD = F v_FLU,  F = diag(1,-1,-1)                 (180° about x),          q_F = (0, 1, 0, 0)
    R_NED←FRD = M R_ENU←FLU F          ⇔   q_NED = q_M ⊗ q_ENU ⊗ q_F

With M = Rz(π/2) F and F Rz(ψ) Ry(θ) Rx(φ) F = Rz(-ψ) Ry(-θ) Rx(φ), ZYX Euler angles map as
(φ, θ, ψ)_NED = (φ, -θ, π/2 - ψ)_ENU.
"""

from __future__ import annotations

import math

from floatgs.control.so3 import Quat, Vec3, quat4, quat_mul

_S = math.sqrt(0.5)
_Q_M: Quat = (0.0, _S, _S, 0.0)  # ENU ↔ NED
_Q_F: Quat = (0.0, 1.0, 0.0, 0.0)  # FLU ↔ FRD


def enu_to_ned(v: Vec3) -> Vec3:
    """World vector ENU → NED: (e, n, u) → (n, e, -u). Positions and velocities alike."""
    return (float(v[1]), float(v[0]), -float(v[2]))


def ned_to_enu(v: Vec3) -> Vec3:
    """World vector NED → ENU: (n, e, d) → (e, n, -d)."""
    return (float(v[1]), float(v[0]), -float(v[2]))


def flu_to_frd(v: Vec3) -> Vec3:
    """Body vector FLU → FRD: (f, l, u) → (f, -l, -u). Body rates, forces, torques."""
    return (float(v[0]), -float(v[1]), -float(v[2]))


def frd_to_flu(v: Vec3) -> Vec3:
    """Body vector FRD → FLU: (f, r, d) → (f, -r, -d)."""
    return (float(v[0]), -float(v[1]), -float(v[2]))


def _canonical(q: Quat) -> Quat:
    """Unit quaternion with w ≥ 0 (q and -q are the same rotation). Raises ValueError on a zero or non-finite q."""
    n = math.sqrt(sum(c * c for c in q))
    if not math.isfinite(n) or n < 1e-9:
        raise ValueError(f"quaternion: expected a finite, non-zero quaternion, got {tuple(q)}")
    s = 1.0 / n if q[0] >= 0.0 else -1.0 / n
    return (q[0] * s, q[1] * s, q[2] * s, q[3] * s)


def quat_enu_flu_to_ned_frd(q: Quat) -> Quat:
    """Attitude FLU → ENU (w, x, y, z) → attitude FRD → NED: q_M ⊗ q ⊗ q_F."""
    return _canonical(quat_mul(quat_mul(_Q_M, _canonical(quat4(q))), _Q_F))


def quat_ned_frd_to_enu_flu(q: Quat) -> Quat:
    """Attitude FRD → NED (w, x, y, z) → attitude FLU → ENU (the same map: both rotations are 180°)."""
    return quat_enu_flu_to_ned_frd(q)


def yaw_enu_to_ned(yaw_rad: float) -> float:
    """Heading ENU (from east, counter-clockwise) → NED (from north, clockwise): π/2 - ψ, wrapped to (-π, π]."""
    return _wrap(math.pi / 2.0 - yaw_rad)


def yaw_ned_to_enu(yaw_rad: float) -> float:
    """Heading NED → ENU: π/2 - ψ, wrapped to (-π, π]."""
    return _wrap(math.pi / 2.0 - yaw_rad)


def rpy_enu_to_ned(rpy: Vec3) -> Vec3:
    """ZYX roll, pitch, yaw of FLU in ENU → of FRD in NED: (φ, -θ, π/2 - ψ)."""
    return (float(rpy[0]), -float(rpy[1]), yaw_enu_to_ned(rpy[2]))


def rpy_ned_to_enu(rpy: Vec3) -> Vec3:
    """ZYX roll, pitch, yaw of FRD in NED → of FLU in ENU: (φ, -θ, π/2 - ψ)."""
    return (float(rpy[0]), -float(rpy[1]), yaw_ned_to_enu(rpy[2]))


def _wrap(angle: float) -> float:
    a = math.remainder(angle, 2.0 * math.pi)
    return math.pi if a == -math.pi else a
