"""Figures of the tracking experiments, in the spirit of the paper's Fig. 7 and Fig. 8."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from floatgs.experiments.tracking import TrackingLog  # noqa: E402

FA_COLOR, UA_COLOR = "#1f77b4", "#d62728"


def _shade_modes(ax, log: TrackingLog) -> None:
    ua = log.ua_weight > 0.5
    edges = np.flatnonzero(np.diff(ua.astype(int)))
    bounds = [0, *(int(e) + 1 for e in edges), len(ua)]
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        if b > a and ua[a]:
            ax.axvspan(log.t[a], log.t[b - 1], color=UA_COLOR, alpha=0.08, lw=0)


def plot_figure8(log: TrackingLog, metrics: dict[str, Any], path: str | Path) -> Path:
    fig, axes = plt.subplots(2, 2, figsize=(12, 8))
    ax = axes[0, 0]
    ua = log.ua_weight > 0.5
    ax.plot(log.p_ref[:, 0], log.p_ref[:, 1], "k--", lw=0.8, label="reference")
    ax.scatter(log.p[~ua, 0], log.p[~ua, 1], s=0.3, c=FA_COLOR, label="FA")
    ax.scatter(log.p[ua, 0], log.p[ua, 1], s=0.3, c=UA_COLOR, label="UA")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title(f"path — RMSE {100 * metrics['rmse_m']:.2f} cm "
                 f"(FA {100 * metrics['rmse_fa_m']:.2f}, UA {100 * metrics['rmse_ua_m']:.2f})")
    ax.legend(markerscale=20, loc="upper right", fontsize=8)

    ax = axes[0, 1]
    err = log.pos_error * 100.0
    for i, name in enumerate("xyz"):
        ax.plot(log.t, err[:, i], lw=0.7, label=f"e_{name}")
    ax.plot(log.t, np.linalg.norm(err, axis=1), "k", lw=0.9, label="‖e‖")
    _shade_modes(ax, log)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("position error [cm]")
    ax.set_title("position error (UA shaded)")
    ax.legend(fontsize=8, ncol=4)

    ax = axes[1, 0]
    ax.plot(log.t, np.linalg.norm(log.v_ref, axis=1), label="|v_ref| [m/s]")
    ax.plot(log.t, np.linalg.norm(log.a_ref, axis=1), label="|a_ref| [m/s²]")
    _shade_modes(ax, log)
    ax.set_xlabel("t [s]")
    ax.set_title("reference speed and acceleration")
    ax.legend(fontsize=8)

    ax = axes[1, 1]
    rpy = log.rpy_deg(log.R)
    for i, name in enumerate(("roll", "pitch", "yaw")):
        ax.plot(log.t, rpy[:, i], lw=0.8, label=name)
    _shade_modes(ax, log)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("[deg]")
    ax.set_title(f"attitude — FA max tilt {metrics['max_tilt_fa_deg']:.2f}°")
    ax.legend(fontsize=8)
    fig.suptitle("FLOAT bi-modal figure-8 (simulated)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def plot_attitude(log: TrackingLog, metrics: dict[str, Any], path: str | Path) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(12, 9), sharex=True)
    rpy, rpy_ref = log.rpy_deg(log.R), log.rpy_deg(log.R_ref)
    ax = axes[0]
    for i, (name, c) in enumerate((("roll", "C0"), ("pitch", "C1"))):
        ax.plot(log.t, rpy_ref[:, i], "--", color=c, lw=0.9, label=f"{name} ref")
        ax.plot(log.t, rpy[:, i], color=c, lw=0.7, label=name)
    ax.set_ylabel("[deg]")
    ax.set_title(f"attitude — RMSE {metrics['att_rmse_deg']:.3f}° (max {metrics['att_max_error_deg']:.2f}°)")
    ax.legend(fontsize=8, ncol=4)
    ax = axes[1]
    for i, (name, c) in enumerate((("p", "C0"), ("q", "C1"), ("r", "C2"))):
        ax.plot(log.t, log.omega_cmd[:, i], "--", color=c, lw=0.9, label=f"{name} cmd")
        ax.plot(log.t, log.omega[:, i], color=c, lw=0.5, label=name)
    ax.set_ylabel("[rad/s]")
    ax.set_title("body rates")
    ax.legend(fontsize=8, ncol=6)
    ax = axes[2]
    err = log.pos_error * 100.0
    for i, name in enumerate("xyz"):
        ax.plot(log.t, err[:, i], lw=0.8, label=f"e_{name}")
    ax.set_ylabel("[cm]")
    ax.set_xlabel("t [s]")
    ax.set_title(f"position error — RMSE {100 * metrics['pos_rmse_m']:.3f} cm")
    ax.legend(fontsize=8, ncol=3)
    fig.suptitle("FLOAT hover attitude tracking (simulated)")
    fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
