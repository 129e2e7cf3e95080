"""Rotor wakes as round turbulent jets, and the airflow they put on the environment (docs/design.md).

A jet of thrust T (its momentum flux), exit radius R, origin o and unit flow axis e: with
s = (x − o)·e the distance along the axis and r the distance from it,

    b(s) = R + k s,                 k = 0.094 / √ln2 ≈ 0.113   (spreading rate of a round turbulent
                                    jet: velocity half-width grows 0.094 per unit length)
    U_c(s) = √(2T / (ρπ)) / b(s),   u(x) = U_c exp(−(r/b)²) e   for s > 0, else 0.

The momentum flux ∫ρu² dA = ρ (2T/(ρπ b²)) · πb²/2 = T at every s (conserved), and at the exit
U_c = √(2T/(ρA)) is twice the hover induced velocity of momentum theory.

Vehicles (all of the same mass m making the same lateral force F_lat):
- FLOAT: one jet of f1 + f2 from the bottom of the airframe along −z_B, deflected by
  tan β = κ F_lat / T opposite to the lateral force (κ = 1 from momentum balance: the air leaving
  the control surfaces carries the lateral momentum the drone gains) — e ∝ −(T z_B + κ F_lat).
- tilted quadrotor: tilt atan(F_lat / mg), four jets of |F|/4 along −z_B from its hubs.
- fixed-tilt hexarotor: upright, six rotors canted ±γ about their arms, thrusts from non-negative
  least squares on the 6-D wrench (plain least squares gives negative thrusts).

Curtain-plane metrics (as in the CFD study): ṁ+ = ∫ ρ max(v_n, 0) dA, Π+ = ∫ ρ max(v_n, 0)² dA.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from floatgs.constants import GRAVITY_M_S2

SPREAD_RATE = 0.094 / math.sqrt(math.log(2.0))  # k: Gaussian width growth of a round turbulent jet
KAPPA = 1.0  # jet deflection per unit lateral-to-thrust ratio, from momentum balance


@dataclass(frozen=True)
class Jet:
    origin_m: tuple[float, float, float]
    axis: tuple[float, float, float]  # unit flow direction
    thrust_n: float
    radius_m: float


def jet_velocity(points: np.ndarray, jets: list[Jet], rho: float = 1.225) -> np.ndarray:
    """Wake velocity (N, 3) at `points` (N, 3): the sum of the jets' Gaussian profiles."""
    pts = np.asarray(points, dtype=float).reshape(-1, 3)
    out = np.zeros_like(pts)
    for jet in jets:
        if jet.thrust_n <= 0.0:
            continue
        e = np.asarray(jet.axis, dtype=float)
        d = pts - np.asarray(jet.origin_m, dtype=float)
        s = d @ e
        r2 = np.einsum("ij,ij->i", d, d) - s * s
        b = jet.radius_m + SPREAD_RATE * np.maximum(s, 0.0)
        uc = math.sqrt(2.0 * jet.thrust_n / (rho * math.pi)) / b
        mag = np.where(s > 0.0, uc * np.exp(-np.maximum(r2, 0.0) / (b * b)), 0.0)
        out += mag[:, None] * e
    return out


def centerline_speed(thrust_n: float, radius_m: float, s_m: float, rho: float = 1.225) -> float:
    """U_c(s) = √(2T/(ρπ)) / (R + k s)."""
    return math.sqrt(2.0 * thrust_n / (rho * math.pi)) / (radius_m + SPREAD_RATE * max(s_m, 0.0))


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def float_jet(position_m, z_body, thrust_n: float, lateral_force_n, exit_z_m: float, radius_m: float,
              kappa: float = KAPPA) -> Jet:
    """FLOAT's single jet: from p + exit_z z_B along e ∝ −(T z_B + κ F_lat⊥), F_lat⊥ ⊥ z_B."""
    z = _unit(np.asarray(z_body, dtype=float))
    f = np.asarray(lateral_force_n, dtype=float)
    f_perp = f - (f @ z) * z
    e = _unit(-(thrust_n * z + kappa * f_perp))
    origin = np.asarray(position_m, dtype=float) + exit_z_m * z
    return Jet(tuple(origin), tuple(e), float(thrust_n), radius_m)


def rotation_to(z_axis: np.ndarray) -> np.ndarray:
    """The smallest rotation taking world z to `z_axis` (3×3, columns = body axes in world)."""
    z = _unit(np.asarray(z_axis, dtype=float))
    c = z[2]
    v = np.array([-z[1], z[0], 0.0])  # ez × z
    if np.linalg.norm(v) < 1e-12:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def tilted_quad_jets(center_m, mass_kg: float, lateral_force_n, arm_m: float, radius_m: float,
                     yaw_rad: float = 0.0) -> list[Jet]:
    """A quadrotor holding (F_lat, mg) by tilting: z_B ∥ F, four jets of |F|/4 from X-configuration hubs."""
    F = np.asarray(lateral_force_n, dtype=float) + np.array([0.0, 0.0, mass_kg * GRAVITY_M_S2])
    R = rotation_to(F)
    zb = R[:, 2]
    c = np.asarray(center_m, dtype=float)
    jets = []
    for k in range(4):
        a = yaw_rad + math.pi / 4 + k * math.pi / 2
        hub = c + R @ np.array([arm_m * math.cos(a), arm_m * math.sin(a), 0.0])
        jets.append(Jet(tuple(hub), tuple(-zb), float(np.linalg.norm(F)) / 4.0, radius_m))
    return jets


def hexarotor_geometry(arm_m: float, cant_rad: float, yaw_rad: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """Hubs (6, 3) and thrust directions (6, 3): rotor i at azimuth 60° i, canted (−1)^i γ about its arm."""
    hubs, dirs = [], []
    for i in range(6):
        psi = yaw_rad + i * math.pi / 3
        arm = np.array([math.cos(psi), math.sin(psi), 0.0])
        g = cant_rad if i % 2 == 0 else -cant_rad
        d = np.array([0.0, 0.0, 1.0]) * math.cos(g) + np.cross(arm, [0.0, 0.0, 1.0]) * math.sin(g)
        hubs.append(arm_m * arm)
        dirs.append(d)
    return np.array(hubs), np.array(dirs)


def hexarotor_thrusts(mass_kg: float, lateral_force_n, arm_m: float, cant_rad: float,
                      km_over_kf_m: float = 0.012) -> tuple[np.ndarray, float]:
    """Non-negative thrusts f (6,) of an upright fixed-tilt hexarotor for force (F_lat, mg), zero torque.

    Wrench rows: Σ f_i d_i = F and Σ f_i (h_i × d_i + σ_i kM/kF d_i) = 0 (σ_i = ±1 spin). Returns
    (f, residual norm) from scipy's NNLS.
    """
    from scipy.optimize import nnls

    hubs, dirs = hexarotor_geometry(arm_m, cant_rad)
    sigma = np.array([1.0 if i % 2 == 0 else -1.0 for i in range(6)])
    A = np.zeros((6, 6))
    A[:3] = dirs.T
    A[3:] = (np.cross(hubs, dirs) + (sigma * km_over_kf_m)[:, None] * dirs).T
    b = np.concatenate([np.asarray(lateral_force_n, dtype=float), [0.0, 0.0, 0.0]])
    b[2] += mass_kg * GRAVITY_M_S2
    f, res = nnls(A, b)
    return f, float(res)


def hexarotor_jets(center_m, mass_kg: float, lateral_force_n, arm_m: float, cant_rad: float,
                   radius_m: float, km_over_kf_m: float = 0.012) -> list[Jet]:
    f, _ = hexarotor_thrusts(mass_kg, lateral_force_n, arm_m, cant_rad, km_over_kf_m)
    hubs, dirs = hexarotor_geometry(arm_m, cant_rad)
    c = np.asarray(center_m, dtype=float)
    return [Jet(tuple(c + h), tuple(-d), float(fi), radius_m) for h, d, fi in zip(hubs, dirs, f, strict=True)]


@dataclass(frozen=True)
class PlaneFlux:
    mdot_plus_kg_s: float
    pi_plus_n: float


def plane_flux(jets: list[Jet], point_m, normal, u_axis, u_range: tuple[float, float], v_range: tuple[float, float],
               rho: float = 1.225, spacing_m: float = 0.01) -> PlaneFlux:
    """ṁ+ = ∫ρ max(v_n,0) dA and Π+ = ∫ρ max(v_n,0)² dA over a rectangle of the plane.

    The rectangle: point + u·u_axis + v·(normal × u_axis), u, v in the given ranges (midpoint rule).
    """
    n = _unit(np.asarray(normal, dtype=float))
    ua = _unit(np.asarray(u_axis, dtype=float))
    va = np.cross(n, ua)
    nu = max(1, int(math.ceil((u_range[1] - u_range[0]) / spacing_m)))
    nv = max(1, int(math.ceil((v_range[1] - v_range[0]) / spacing_m)))
    du, dv = (u_range[1] - u_range[0]) / nu, (v_range[1] - v_range[0]) / nv
    us = u_range[0] + du * (np.arange(nu) + 0.5)
    vs = v_range[0] + dv * (np.arange(nv) + 0.5)
    U, V = np.meshgrid(us, vs, indexing="ij")
    pts = np.asarray(point_m, dtype=float) + U.reshape(-1, 1) * ua + V.reshape(-1, 1) * va
    vn = np.maximum(jet_velocity(pts, jets, rho) @ n, 0.0)
    dA = du * dv
    return PlaneFlux(float(rho * vn.sum() * dA), float(rho * (vn * vn).sum() * dA))


def normal_drag(u_rel: np.ndarray, normals: np.ndarray, areas: np.ndarray, rho: float, cd: float) -> np.ndarray:
    """Drag on plate elements: F_i = ½ ρ Cd A_i (u_rel·n_i)|u_rel·n_i| n_i  (N, 3)."""
    un = np.einsum("ij,ij->i", u_rel, normals)
    return (0.5 * rho * cd * areas * un * np.abs(un))[:, None] * normals


def sphere_drag_accel(u_rel: np.ndarray, diameter_m: float, density_kg_m3: float, rho: float = 1.225,
                      cd: float = 0.47) -> np.ndarray:
    """Acceleration of drops from drag: a = ½ρ Cd (πd²/4) |u_rel| u_rel / (ρ_w πd³/6) = 3ρCd|u|u/(4ρ_w d)."""
    speed = np.linalg.norm(u_rel, axis=-1, keepdims=True)
    return (0.75 * rho * cd / (density_kg_m3 * diameter_m)) * speed * u_rel
