"""The jet wake model and the airflow comparison (pure functions)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from floatgs.airframe.wake import (
    SPREAD_RATE,
    Jet,
    centerline_speed,
    float_jet,
    hexarotor_geometry,
    hexarotor_thrusts,
    jet_velocity,
    normal_drag,
    plane_flux,
    sphere_drag_accel,
    tilted_quad_jets,
)
from floatgs.constants import GRAVITY_M_S2 as G
from floatgs.experiments.scene_curtain import comparison_jets, curtain_flux, station_position
from floatgs.scene import load_scene
from floatgs.sim.scenes.watering import spout_flow_m3_s, spout_head_m

RHO = 1.225
R = 0.0762
M = 0.952


def test_spreading_rate_is_the_round_jet_value():
    assert SPREAD_RATE == pytest.approx(0.094 / math.sqrt(math.log(2.0)))
    assert SPREAD_RATE == pytest.approx(0.113, abs=5e-4)


@pytest.mark.parametrize("s", [0.001, 0.3, 1.0, 2.5])
def test_momentum_flux_is_conserved_along_the_jet(s):
    jet = Jet((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 9.34, R)
    flux = plane_flux([jet], (0.0, 0.0, -s), (0.0, 0.0, -1.0), (1.0, 0.0, 0.0), (-2.0, 2.0), (-2.0, 2.0),
                      RHO, spacing_m=0.004)
    assert flux.pi_plus_n == pytest.approx(9.34, rel=2e-3)
    # the entrained mass flux grows with the jet's width: ṁ = ρ U_c π b² ∝ b
    b = R + SPREAD_RATE * s
    assert flux.mdot_plus_kg_s == pytest.approx(RHO * centerline_speed(9.34, R, s) * math.pi * b * b, rel=5e-3)


def test_exit_speed_is_twice_the_hover_induced_velocity():
    T = M * G  # FLOAT's combined jet in hover
    v_h = math.sqrt(T / (2 * RHO * math.pi * R * R))
    assert centerline_speed(T, R, 0.0) == pytest.approx(2 * v_h)
    assert centerline_speed(T, R, 0.0) == pytest.approx(28.9, abs=0.3)  # DESIGN: V2 ≈ 28.9 m/s


def test_velocity_field_profile_and_upstream_zero():
    jet = Jet((0.0, 0.0, 0.0), (0.0, 0.0, -1.0), 9.0, R)
    u = jet_velocity(np.array([[0, 0, -0.5], [0.0, 0.2, -0.5], [0, 0, 0.3]]), [jet])
    uc = centerline_speed(9.0, R, 0.5)
    b = R + SPREAD_RATE * 0.5
    assert u[0, 2] == pytest.approx(-uc)
    assert u[1, 2] == pytest.approx(-uc * math.exp(-(0.2 / b) ** 2))
    assert np.all(u[2] == 0.0)  # nothing upstream of the exit


def test_float_jet_deflection_is_momentum_balance():
    T, F = M * G, 0.2 * M * G
    jet = float_jet((0.0, 0.0, 1.0), (0.0, 0.0, 1.0), T, (-F, 0.0, 0.0), -0.145, R)
    e = np.array(jet.axis)
    assert e[0] / -e[2] == pytest.approx(F / T)  # tan β = κ F/T, κ = 1, toward +x (opposite to F)
    assert jet.origin_m == pytest.approx((0.0, 0.0, 1.0 - 0.145))
    # no lateral force: straight down along −z_B whatever the tilt
    tilted = float_jet((0, 0, 1.0), (0.0, -math.sin(0.35), math.cos(0.35)), T, (0, 0, 0), -0.145, R)
    assert np.allclose(tilted.axis, (0.0, math.sin(0.35), -math.cos(0.35)))


def test_tilted_quad_holds_the_force():
    F = 0.2 * M * G
    jets = tilted_quad_jets((0, 0, 1), M, (-F, 0, 0), 0.12, R)
    total = sum(-np.array(j.axis) * j.thrust_n for j in jets)
    assert np.allclose(total, (-F, 0, M * G))
    tilt = math.degrees(math.acos(-jets[0].axis[2]))
    assert tilt == pytest.approx(math.degrees(math.atan(0.2)))


def test_hexarotor_nnls_thrusts_are_nonnegative_and_exact():
    F = (-0.2 * M * G, 0.0, 0.0)
    f, res = hexarotor_thrusts(M, F, 0.16, math.radians(30.0))
    assert np.all(f >= 0.0) and res < 1e-9
    hubs, dirs = hexarotor_geometry(0.16, math.radians(30.0))
    assert np.allclose(dirs.T @ f, (F[0], 0.0, M * G), atol=1e-9)
    # the reason for NNLS: at a large lateral force plain least squares asks some rotor to pull
    big = (-0.45 * M * G, 0.0, 0.0)
    f_nn, _ = hexarotor_thrusts(M, big, 0.16, math.radians(30.0))
    sigma = np.array([1.0 if i % 2 == 0 else -1.0 for i in range(6)])
    A = np.vstack([dirs.T, (np.cross(hubs, dirs) + (sigma * 0.012)[:, None] * dirs).T])
    f_ls = np.linalg.lstsq(A, np.array([big[0], 0, M * G, 0, 0, 0]), rcond=None)[0]
    assert np.all(f_nn >= 0.0)
    assert f_ls.min() < 0.0


def test_curtain_airflow_ordering_float_below_quad_and_hex():
    """At F/mg = 0.2 and 5 cm clearance FLOAT blows less momentum and mass at the curtain."""
    spec = load_scene("curtain")
    c = spec.params
    F = c.station_force_over_weight * M * G
    pos = station_position(spec, M, 0.230)
    fl = float_jet(pos, (0, 0, 1), M * G, (-F, 0, 0), -0.145, R)

    class _Sim:  # what comparison_jets reads from a simulation
        class plant:  # noqa: N801
            class rotors:  # noqa: N801
                radius_m, km_over_kf_m = R, 0.012

            class body:  # noqa: N801
                mass_kg = M

    flux = {"float": curtain_flux(spec, [fl], RHO),
            "quad": curtain_flux(spec, comparison_jets("quad", spec, _Sim), RHO),
            "hex": curtain_flux(spec, comparison_jets("hex", spec, _Sim), RHO)}
    for other in ("quad", "hex"):
        assert flux["float"].pi_plus_n < flux[other].pi_plus_n
        assert flux["float"].mdot_plus_kg_s < flux[other].mdot_plus_kg_s


def test_normal_drag_and_sphere_drag():
    n = np.array([[1.0, 0.0, 0.0], [1.0, 0.0, 0.0]])
    u = np.array([[10.0, 3.0, 0.0], [-10.0, 0.0, 0.0]])
    F = normal_drag(u, n, np.array([0.01, 0.01]), RHO, 1.2)
    assert F[0] == pytest.approx((0.5 * RHO * 1.2 * 0.01 * 100.0, 0.0, 0.0))
    assert F[1] == pytest.approx((-0.5 * RHO * 1.2 * 0.01 * 100.0, 0.0, 0.0))
    d = 0.004
    a = sphere_drag_accel(np.array([[0.0, 0.0, 5.0]]), d, 1000.0, RHO)
    m = 1000.0 * math.pi * d**3 / 6
    assert a[0, 2] == pytest.approx(0.5 * RHO * 0.47 * math.pi * d * d / 4 * 25.0 / m)


def test_spout_head_and_flow():
    can, spout = (0.0, 0.0, 0.15), (0.17, 0.0, 0.19)
    level = (1, 0, 0, 0, 1, 0, 0, 0, 1)
    assert spout_head_m(level, can, spout, 0.02) == pytest.approx(0.02 - 0.04)  # upright: below the outlet
    assert spout_flow_m3_s(-0.02, 0.006, 0.6) == 0.0
    a = math.radians(20.0)  # pitch forward (nose down): body x tips toward −z
    R = (math.cos(a), 0, math.sin(a), 0, 1, 0, -math.sin(a), 0, math.cos(a))
    h = spout_head_m(R, can, spout, 0.02)
    assert h == pytest.approx((0.02 - 0.04) * math.cos(a) + 0.17 * math.sin(a))
    assert spout_flow_m3_s(h, 0.006, 0.6) == pytest.approx(0.6 * math.pi * 0.006**2 / 4 * math.sqrt(2 * 9.81 * h))


def test_cloth_grid_normals_of_a_bent_sheet():
    """The normals of a sheet bent into a cylinder z² + x² = r² (axis along y) point away from its axis,
    and they equal the central-difference normals numpy's own gradient gives."""
    from floatgs.sim.scenes.cloth import grid_neighbours, grid_normals

    ny, nz, r = 7, 9, 0.8
    ang = np.linspace(-0.6, 0.6, nz)[::-1]  # rows go down
    y = np.linspace(-0.5, 0.5, ny)
    A, Y = np.meshgrid(ang, y, indexing="ij")
    P = np.stack([r * np.cos(A), Y, r * np.sin(A)], axis=-1).reshape(-1, 3)
    n = grid_normals(P, grid_neighbours(ny, nz))
    radial = P * np.array([1.0, 0.0, 1.0]) / r
    assert np.allclose(np.linalg.norm(n, axis=1), 1.0)
    assert np.all(np.einsum("ij,ij->i", n, radial) > 0.99)
    G = P.reshape(nz, ny, 3)
    ref = np.cross(np.gradient(G, axis=0), np.gradient(G, axis=1)).reshape(-1, 3)
    assert np.allclose(n, ref / np.linalg.norm(ref, axis=1, keepdims=True), atol=1e-12)
