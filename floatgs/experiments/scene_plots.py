"""PNG summaries of the scene missions: top and side view of the path with the scene, plus each
scene's own plot (gap: the hull in the slot; curtain: cloth profiles and displacement; watering: where
the water landed and the mass change)."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.patches import Circle, Polygon, Rectangle  # noqa: E402
from scipy.spatial import ConvexHull  # noqa: E402

from floatgs.airframe.params import load_airframe  # noqa: E402
from floatgs.control.so3 import rpy_to_mat  # noqa: E402
from floatgs.experiments.tracking import TrackingLog  # noqa: E402
from floatgs.scene import Box, Cylinder, SceneSpec  # noqa: E402
from floatgs.sim.drone_body import hull_vertices  # noqa: E402


def _hull_patch(points2d: np.ndarray, **kw: Any) -> Polygon:
    h = ConvexHull(points2d)
    return Polygon(points2d[h.vertices], closed=True, **kw)


def draw_geometry(ax, geometry, axes: tuple[int, int]) -> None:
    """Project boxes and cylinders onto the plane of world axes `axes` (0 x, 1 y, 2 z)."""
    for g in geometry:
        if isinstance(g, Box):
            corners = np.array([[sx, sy, sz] for sx in (-0.5, 0.5) for sy in (-0.5, 0.5) for sz in (-0.5, 0.5)])
            R = np.array(rpy_to_mat(*g.rpy_rad)).reshape(3, 3)
            pts = (corners * np.asarray(g.size_m)) @ R.T + np.asarray(g.center_m)
            ax.add_patch(_hull_patch(pts[:, list(axes)], fc=g.color_rgb, ec="k", lw=0.4, alpha=0.8))
        elif isinstance(g, Cylinder):
            c = g.center_m
            if axes == (0, 1):
                ax.add_patch(Circle((c[0], c[1]), g.radius_m, fc=g.color_rgb, ec="k", lw=0.4, alpha=0.8))
            else:
                a = axes[0]
                ax.add_patch(Rectangle((c[a] - g.radius_m, c[2] - 0.5 * g.height_m), 2 * g.radius_m, g.height_m,
                                       fc=g.color_rgb, ec="k", lw=0.4, alpha=0.8))


def path_views(fig, slots, spec: SceneSpec, log: TrackingLog, extra_geometry=(), bounds=None) -> None:
    """Top (x-y) and side (x-z) views of reference and flown path over the scene (default bounds: the workspace)."""
    geometry = tuple(spec.geometry) + tuple(extra_geometry)
    for ax, axes, title in ((fig.add_subplot(slots[0]), (0, 1), "top view"),
                            (fig.add_subplot(slots[1]), (0, 2), "side view")):
        draw_geometry(ax, geometry, axes)
        ax.plot(log.p_ref[:, axes[0]], log.p_ref[:, axes[1]], "k--", lw=0.8, label="reference")
        ax.plot(log.p[:, axes[0]], log.p[:, axes[1]], color="#1f77b4", lw=1.2, label="flown")
        ax.plot(*log.p[0, list(axes)], "go", ms=4)
        ax.plot(*log.p[-1, list(axes)], "rs", ms=4)
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]" if axes[1] == 1 else "z [m]")
        ax.set_title(title)
        ax.set_aspect("equal")
        lo, hi = (np.asarray(spec.workspace_min_m), np.asarray(spec.workspace_max_m)) if bounds is None else (
            np.asarray(bounds[0]), np.asarray(bounds[1]))
        ax.set_xlim(min(lo[axes[0]], log.p[:, axes[0]].min()) - 0.1, max(hi[axes[0]], log.p[:, axes[0]].max()) + 0.1)
        ax.set_ylim(min(lo[axes[1]], log.p[:, axes[1]].min()) - 0.1, max(hi[axes[1]], log.p[:, axes[1]].max()) + 0.1)
        ax.legend(fontsize=7, loc="best")


def _save(fig, path: str | Path) -> Path:
    path = Path(path)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_gap(spec: SceneSpec, log: TrackingLog, metrics: dict[str, Any], path: str | Path) -> Path:
    g = spec.params
    fig = plt.figure(figsize=(13, 8))
    gs = fig.add_gridspec(2, 2)
    path_views(fig, (gs[0, 0], gs[0, 1]), spec, log)
    # the hull in the slot's plane when the CoM crosses the wall
    ax = fig.add_subplot(gs[1, 0])
    draw_geometry(ax, [b for b in spec.geometry if b.name.startswith("wall_")], (1, 2))
    entering = np.flatnonzero(log.p[:, 0] >= g.wall_x_m - 0.15)  # the hull's front at the wall face
    i = int(entering[0]) if len(entering) else len(log.t) - 1
    verts = np.asarray(hull_vertices(load_airframe())) @ log.R[i].reshape(3, 3).T + log.p[i]
    ax.add_patch(_hull_patch(verts[:, [1, 2]], fc="#1f77b4", ec="k", alpha=0.6, label="hull at the wall"))
    ax.set_aspect("equal")
    ax.set_xlim(g.slot_center_m[1] - 0.5, g.slot_center_m[1] + 0.5)
    ax.set_ylim(g.slot_center_m[2] - 0.45, g.slot_center_m[2] + 0.45)
    ax.set_xlabel("y [m]")
    ax.set_ylabel("z [m]")
    ax.set_title(f"hull entering the slot, x = {log.p[i, 0]:.2f} m (mode {metrics['mode']})")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(gs[1, 1])
    roll = np.degrees(np.arctan2(log.R[:, 7], log.R[:, 8]))
    ax.plot(log.t, roll, label="roll [deg]")
    ax.axhline(g.slot_angle_deg, color="k", ls=":", lw=0.8, label="slot angle")
    ax2 = ax.twinx()
    ax2.plot(log.t, log.p[:, 0], color="#ff7f0e", lw=0.8, label="x [m]")
    ax2.axhline(g.wall_x_m, color="#ff7f0e", ls=":", lw=0.8)
    ax2.set_ylabel("x [m]")
    ax.set_xlabel("t [s]")
    ax.set_title(f"traversed {metrics['traversed']}, penetrations {metrics['penetrations']}, "
                 f"min clearance {100 * metrics['min_clearance_m']:.1f} cm")
    ax.legend(fontsize=8, loc="upper left")
    ax2.legend(fontsize=8, loc="lower right")
    return _save(fig, path)


def _cloth_column(P: np.ndarray, c: Any) -> np.ndarray:
    return P.reshape(c.nodes_z, c.nodes_y, 3)[:, c.nodes_y // 2, :]


def plot_curtain(spec: SceneSpec, mission: dict[str, Any], station: dict[str, Any], metrics: dict[str, Any],
                 path: str | Path) -> Path:
    c = spec.params
    fig = plt.figure(figsize=(13, 8))
    gs = fig.add_gridspec(2, 2)
    if mission:
        half = 0.5 * c.width_m + 0.1
        path_views(fig, (gs[0, 0], gs[0, 1]), spec, mission["_log"],
                   bounds=((-0.1, c.center_y_m - half, 0.0),
                           (c.plane_x_m + 0.2, c.center_y_m + half, c.rail_z_m + 0.1)))
        ax = fig.get_axes()[1]
        fr = mission["_frames"]
        for key, style in (("rest", "k-"), ("pulled", "r-")):
            if key in fr:
                col = _cloth_column(fr[key], c)
                ax.plot(col[:, 0], col[:, 2], style, lw=1, label=f"cloth ({key})")
        ax.legend(fontsize=7)
    ax = fig.add_subplot(gs[1, 0])
    if station:
        P = station["_station_cloth"]
        col = _cloth_column(P, c)
        ax.plot(np.full(c.nodes_z, c.plane_x_m), col[:, 2], "k--", lw=0.8, label="cloth at rest")
        ax.plot(col[:, 0], col[:, 2], "r-", lw=1.2, label="cloth in the wake (middle column)")
        for jet in station["_jets"]:
            o, e = np.asarray(jet.origin_m), np.asarray(jet.axis)
            s = np.linspace(0, 1.0, 2)
            ax.plot(o[0] + s * e[0], o[2] + s * e[2], color="#1f77b4", lw=0.8)
        ax.set_xlim(c.plane_x_m - 0.6, c.plane_x_m + 0.5)
        ax.set_ylim(0.0, c.rail_z_m + 0.1)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("z [m]")
        ax.set_title(f"station ({metrics['vehicle']}): Π+ {metrics['pi_plus_n']:.2f} N, "
                     f"deflection {100 * metrics['wake_deflection_m']:.1f} cm")
        ax.legend(fontsize=7)
        ax = fig.add_subplot(gs[1, 1])
        dx = (P[:, 0] - c.plane_x_m).reshape(c.nodes_z, c.nodes_y) * 100.0
        im = ax.imshow(dx, origin="upper", cmap="viridis", aspect="auto",
                       extent=(c.center_y_m - 0.5 * c.width_m, c.center_y_m + 0.5 * c.width_m,
                               c.rail_z_m - c.height_m, c.rail_z_m))
        fig.colorbar(im, ax=ax, label="displacement along the normal [cm]")
        ax.set_xlabel("y [m]")
        ax.set_ylabel("z [m]")
        ax.set_title("cloth displacement by the wake alone")
    if mission:
        fig.suptitle(f"curtain: hooked {metrics.get('hooked')}, pull {100 * metrics.get('pull_m', 0):.1f} cm")
    return _save(fig, path)


def plot_curtain_compare(rows: dict[str, dict[str, Any]], path: str | Path) -> Path:
    names = {"float": "FLOAT", "quad": "tilted quad", "hex": "hexarotor"}
    colors = ["#1f77b4", "#d62728", "#ff7f0e"]
    fig, axes = plt.subplots(1, 3, figsize=(12, 4))
    for ax, key, label, scale in ((axes[0], "pi_plus_n", "Π+ [N]", 1.0), (axes[1], "mdot_plus_kg_s", "ṁ+ [kg/s]", 1.0),
                                  (axes[2], "wake_deflection_m", "wake deflection [cm]", 100.0)):
        vals = [rows[v][key] * scale for v in rows]
        ax.bar([names[v] for v in rows], vals, color=colors)
        for i, v in enumerate(vals):
            ax.text(i, v, f"{v:.2f}", ha="center", va="bottom", fontsize=8)
        ax.set_title(label)
    fig.suptitle("airflow on the curtain at F/mg = 0.2, 5 cm clearance")
    return _save(fig, path)


def plot_watering(spec: SceneSpec, log: TrackingLog, world: Any, drops: np.ndarray | None, metrics: dict[str, Any],
                  path: str | Path) -> Path:
    w = spec.params
    fig = plt.figure(figsize=(13, 8))
    gs = fig.add_gridspec(2, 2)
    path_views(fig, (gs[0, 0], gs[0, 1]), spec, log)
    if drops is not None and len(drops):
        fig.get_axes()[1].scatter(drops[:, 0], drops[:, 2], s=2, c="#17becf", label="water in flight (mid-pour)")
    ax = fig.add_subplot(gs[1, 0])
    ax.add_patch(Circle(w.pot_center_m[:2], w.pot_radius_m, fc="#b85c33", alpha=0.4, ec="k"))
    if world.landings:
        L = np.array(world.landings)
        inside = L[:, 3] > 0.5
        ax.scatter(L[inside, 0], L[inside, 1], s=3, c="#1f77b4", label="in the pot")
        ax.scatter(L[~inside, 0], L[~inside, 1], s=3, c="#d62728", label="outside")
    ax.set_aspect("equal")
    cx, cy = w.pot_center_m[0], w.pot_center_m[1]
    ax.set_xlim(cx - 0.4, cx + 0.4)
    ax.set_ylim(cy - 0.3, cy + 0.3)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"landings: {100 * metrics['in_pot_fraction']:.1f} % in the pot")
    ax.legend(fontsize=8)
    ax = fig.add_subplot(gs[1, 1])
    flow = log.extra
    mass = metrics["mass_start_kg"] - np.cumsum(flow) * (log.t[1] - log.t[0])
    ax.plot(log.t, 1000 * flow, label="spout flow [g/s]")
    ax.plot(log.t, 100 * np.linalg.norm(log.pos_error, axis=1), label="position error [cm]")
    ax.plot(log.t, np.degrees(np.arcsin(np.clip(-log.R[:, 6], -1, 1))), label="pitch [deg]")
    ax2 = ax.twinx()
    ax2.plot(log.t, mass, "k", lw=1, label="drone mass [kg]")
    ax2.set_ylabel("mass [kg]")
    ax.set_xlabel("t [s]")
    ax.set_title(f"poured {1000 * metrics['poured_kg']:.0f} g, RMSE while pouring "
                 f"{100 * metrics['pos_err_rmse_m']:.2f} cm")
    ax.legend(fontsize=8, loc="upper left")
    ax2.legend(fontsize=8, loc="upper right")
    if not math.isfinite(metrics["in_pot_fraction"]):
        ax.text(0.5, 0.5, "no water landed", transform=ax.transAxes)
    return _save(fig, path)


def plot_static(spec: SceneSpec, log: TrackingLog, metrics: dict[str, Any], path: str | Path) -> Path:
    """An obstacle course: top and side view of the path among the obstacles, tracking error and tilt."""
    fig = plt.figure(figsize=(13, 8))
    gs = fig.add_gridspec(2, 2)
    path_views(fig, (gs[0, 0], gs[0, 1]), spec, log)
    ax = fig.add_subplot(gs[1, :])
    ax.plot(log.t, 100 * np.linalg.norm(log.pos_error, axis=1), label="position error [cm]")
    ax.plot(log.t, log.tilt_deg, label="tilt [deg]")
    ax.set_xlabel("t [s]")
    ax.set_title(f"{spec.title}: passed {metrics['passed']}, penetrations {metrics['penetrations']}, "
                 f"min clearance {100 * metrics['min_clearance_m']:.1f} cm ({metrics['closest_obstacle']}), "
                 f"final error {100 * metrics['final_error_m']:.1f} cm")
    ax.legend(fontsize=8)
    return _save(fig, path)
