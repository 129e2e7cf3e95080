"""The watering can: spout flow from tilt and water level, the water's mass leaving the drone, and the
water as ballistic particles with wake drag that land where a ray test finds them.

Spout (Torricelli with a discharge coefficient): Q = Cd A √(2 g h), A = π d²/4, with the head
    h = z(c + H_w ẑ_B) − z(spout)        (world heights; c the can's bottom centre, H_w = V / (π r²)
                                          the water depth along the can's axis),
so an upright can with its outlet above the water does not pour and a tilt toward the spout does.
The water leaves at √(2 g h) along the spout (body +x from the can's axis to the outlet), plus
the drone's velocity. Each control tick the mass ρ_w Q dt leaves the can and the drone's mass is set
to airframe + can + water (the controller is not told). Drops are `drops_per_s` numerical particles,
each carrying its share of the flow, integrated at `particle_rate_hz`:
    v̇ = g + 3ρ Cd |u_wake − v| (u_wake − v) / (4 ρ_w d)      (sphere drag, Cd = 0.47)
and landed by `rayTestBatch` from the old to the new position (the drone's own body is skipped; drops
above the highest static thing are not ray-tested).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pybullet as p

from floatgs.airframe.params import AirframeParams
from floatgs.airframe.wake import jet_velocity, sphere_drag_accel
from floatgs.constants import GRAVITY_M_S2, WATER_DENSITY_KG_M3
from floatgs.scene import Cylinder, SceneSpec
from floatgs.sim.flight_log import TrackingLog, rmse, with_power
from floatgs.sim.scenes.base import SceneWorld, add_static_geometry, float_jets

G_WORLD_M_S2 = np.array([0.0, 0.0, -GRAVITY_M_S2])
POT_BODIES = ("pot", "stem", "flower_a", "flower_b")


def spout_head_m(R: tuple[float, ...], can_center_body, spout_body, water_depth_m: float) -> float:
    """h = z(c + H_w ẑ_B) − z(spout), from the body→world rotation R (row-major; only its third row matters)."""
    r20, r21, r22 = R[6], R[7], R[8]
    c, s = can_center_body, spout_body
    surface = r20 * c[0] + r21 * c[1] + r22 * (c[2] + water_depth_m)
    outlet = r20 * s[0] + r21 * s[1] + r22 * s[2]
    return surface - outlet


def spout_flow_m3_s(head_m: float, diameter_m: float, cd: float) -> float:
    """Q = Cd (π d²/4) √(2 g h) for h > 0, else 0."""
    if head_m <= 0.0:
        return 0.0
    return cd * math.pi * diameter_m**2 / 4.0 * math.sqrt(2.0 * GRAVITY_M_S2 * head_m)


class WateringWorld(SceneWorld):
    def __init__(self, sim: Any, spec: SceneSpec, wake: bool = True, concurrent: bool = False) -> None:
        super().__init__(sim, spec, concurrent)
        w = self.w = spec.params
        self.bodies = add_static_geometry(sim.client, spec.geometry)
        self.pot_ids = {self.bodies[n] for n in POT_BODIES if n in self.bodies}
        self._pot = self.bodies.get("pot", -2)
        self._pot_top = w.pot_center_m[2]
        self.dry_mass_kg = sim.plant.body.mass_kg - w.water_kg  # the plant was built with can and water
        self.wake_on = wake
        self.rho = sim.plant.rotors.air_density_kg_m3
        self.every = max(1, int(round(1.0 / (w.particle_rate_hz * sim.control_dt))))
        # drops above everything static can only hit the drone (skipped): no ray test up there
        tops = [g.center_m[2] + 0.5 * (g.height_m if isinstance(g, Cylinder) else max(g.size_m))
                for g in spec.geometry]
        self.ray_below_z = max(tops, default=0.0) + 0.05
        self._tick = 0
        self.reset()

    def reset(self) -> None:
        self.water_kg = self.w.water_kg
        self.poured_kg = 0.0
        self.landed_kg = 0.0
        self.in_pot_kg = 0.0
        self.pot_contacts = 0  # penetration points of the drone with the pot and its flowers
        self.flow_kg_s = 0.0
        self._emit_acc = 0.0
        self._mass_acc = 0.0
        self.pos = np.zeros((0, 3))
        self.vel = np.zeros((0, 3))
        self.mass = np.zeros(0)
        self.landings: list[tuple[float, float, float, bool]] = []  # x, y, z, in pot
        self.sim.set_plant_mass(self.dry_mass_kg + self.water_kg)

    @property
    def pouring(self) -> bool:
        return self.flow_kg_s > 0.0

    def log_value(self) -> float:
        """The spout's flow this tick, kg/s (> 0: pouring)."""
        return self.flow_kg_s

    def contacts(self) -> dict[str, int]:
        return {"the pot": self.pot_contacts} if self.pot_contacts else {}

    def update(self, sim: Any, mission: Any, t_mission: float | None) -> None:
        self.pot_contacts += sum(1 for pt in p.getContactPoints(bodyA=sim.body, physicsClientId=sim.client)
                                 if pt[2] in self.pot_ids and pt[8] < 0.0)
        dt = sim.control_dt
        st = sim.last_state
        w = self.w
        depth = self.water_kg / (WATER_DENSITY_KG_M3 * math.pi * w.can_radius_m**2)
        h = spout_head_m(st.R, w.can_center_body_m, w.spout_body_m, depth) if self.water_kg > 0 else 0.0
        q = spout_flow_m3_s(h, w.spout_diameter_m, w.discharge_coefficient)
        dm = min(self.water_kg, WATER_DENSITY_KG_M3 * q * dt)
        self.flow_kg_s = dm / dt
        if dm > 0.0:
            self.water_kg -= dm
            self.poured_kg += dm
            sim.set_plant_mass(self.dry_mass_kg + self.water_kg)
            self._emit(st, h, dm, dt)
        self._tick += 1
        if len(self.pos) and self._tick % self.every == 0:
            self._advance(sim, dt * self.every)

    def _emit(self, st: Any, head_m: float, dm: float, dt: float) -> None:
        w, R = self.w, st.R
        self._emit_acc += w.drops_per_s * dt
        self._mass_acc += dm
        n = int(self._emit_acc)
        if n == 0:
            return
        self._emit_acc -= n
        s = w.spout_body_m
        axis_b = np.array([s[0] - w.can_center_body_m[0], s[1] - w.can_center_body_m[1], 0.0])
        axis_b /= max(np.linalg.norm(axis_b), 1e-9)
        Rm = np.asarray(R).reshape(3, 3)
        outlet = np.asarray(st.position) + Rm @ np.asarray(s)
        v0 = math.sqrt(2.0 * GRAVITY_M_S2 * head_m) * (Rm @ axis_b) + np.asarray(st.velocity)
        new_pos = np.repeat(outlet[None, :], n, axis=0)
        new_vel = np.repeat(v0[None, :], n, axis=0)
        self.pos = np.vstack([self.pos, new_pos])
        self.vel = np.vstack([self.vel, new_vel])
        self.mass = np.concatenate([self.mass, np.full(n, self._mass_acc / n)])
        self._mass_acc = 0.0

    def _advance(self, sim: Any, dt: float) -> None:
        acc = G_WORLD_M_S2
        if self.wake_on and sim.armed:
            u = jet_velocity(self.pos, float_jets(sim), self.rho)
            acc = G_WORLD_M_S2 + sphere_drag_accel(u - self.vel, self.w.drop_diameter_m, WATER_DENSITY_KG_M3, self.rho)
        vel = self.vel + acc * dt
        new = self.pos + vel * dt
        low = np.flatnonzero(new[:, 2] < self.ray_below_z)
        hits = p.rayTestBatch(self.pos[low].tolist(), new[low].tolist(), physicsClientId=sim.client) if len(low) else ()
        keep = np.ones(len(new), dtype=bool)
        for i, hit in zip(low.tolist(), hits, strict=True):
            body = hit[0]
            if body < 0 or body == sim.body:
                continue
            keep[i] = False
            # in the pot: on the flowers, or on the pot's top (the soil), not down its outer wall
            inside = body in self.pot_ids and (body != self._pot or hit[3][2] >= self._pot_top - 0.005)
            self.landed_kg += self.mass[i]
            if inside:
                self.in_pot_kg += self.mass[i]
            x, y, z = hit[3]
            self.landings.append((float(x), float(y), float(z), bool(inside)))
        keep &= new[:, 2] > -0.5  # fell off the world (no floor)
        self.pos, self.vel, self.mass = new[keep], vel[keep], self.mass[keep]

    @property
    def in_pot_fraction(self) -> float:
        return self.in_pot_kg / self.landed_kg if self.landed_kg > 0 else math.nan

    def snapshot(self) -> dict[str, np.ndarray]:
        return {"water_drops": self.pos.copy()}


def watering_metrics(spec: SceneSpec, log: TrackingLog, world: WateringWorld, plant: AirframeParams,
                     mode: str) -> dict[str, Any]:
    """The watering mission's figures and its pass / fail from the flight's log (its `extra` column the
    spout's flow, kg/s) and the world's water: `passed` when some water was poured, at least
    `min_in_pot_fraction` of what landed is in the pot, and the position error's RMSE while pouring
    is at most `max_pos_err_rmse_m`. (`mode` does not change the verdict.)"""
    pouring = log.extra > 0.0
    crit = spec.criteria
    out: dict[str, Any] = {
        "poured_kg": float(world.poured_kg),
        "landed_kg": float(world.landed_kg),
        "in_pot_fraction": float(world.in_pot_fraction),
        "pos_err_rmse_m": rmse(log.pos_error[pouring]),
        "pos_err_max_pour_m": float(np.max(np.linalg.norm(log.pos_error[pouring], axis=1))) if pouring.any()
        else float("nan"),
        "pour_s": float(pouring.sum() * world.sim.control_dt),
        "pot_contacts": int(world.pot_contacts),
        "mass_start_kg": float(world.dry_mass_kg + spec.params.water_kg),
        "mass_end_kg": float(world.dry_mass_kg + world.water_kg),
        "drops_in_flight_end": int(len(world.pos)),
        **with_power(log, plant).power,
    }
    out["passed"] = bool(out["in_pot_fraction"] >= crit.min_in_pot_fraction
                         and out["pos_err_rmse_m"] <= crit.max_pos_err_rmse_m and out["poured_kg"] > 0)
    return out
