"""A sweep's figures: one histogram per metric (the paper's value marked) and parameter-vs-metric scatter."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

MAX_PANELS = 12  # metrics shown per figure (those with a paper value first)


def _grid(n: int) -> tuple[int, int]:
    cols = min(4, n)
    return math.ceil(n / cols), cols


def chosen_metrics(summary: dict[str, Any]) -> list[str]:
    names = list(summary["metrics"])
    return sorted(names, key=lambda m: "paper" not in summary["metrics"][m])[:MAX_PANELS]


def plot_histograms(rows: list[dict[str, Any]], summary: dict[str, Any], path: Path) -> Path | None:
    names = chosen_metrics(summary)
    if not names:
        return None
    ok = [r for r in rows if r["status"] == "ok"]
    nr, nc = _grid(len(names))
    fig, axes = plt.subplots(nr, nc, figsize=(3.6 * nc, 2.8 * nr), squeeze=False)
    for ax, name in zip(axes.flat, names, strict=False):
        m = summary["metrics"][name]
        ax.hist([r[name] for r in ok if name in r], bins=min(30, max(5, len(ok) // 3)), color="#9ecae1",
                edgecolor="#3182bd", lw=0.5)
        ax.axvspan(m["p5"], m["p95"], color="#3182bd", alpha=0.08, lw=0)
        ax.axvline(m["median"], color="#3182bd", lw=1.0, label="median")
        if "paper" in m:
            ax.axvline(m["paper"], color="#d62728", lw=1.5, label=f"paper {m['paper']:.4g}")
            ax.legend(fontsize=7)
        ax.set_title(name, fontsize=9)
        ax.tick_params(labelsize=7)
    for ax in list(axes.flat)[len(names):]:
        ax.axis("off")
    fig.suptitle(f"{summary['flights']} flights, {summary.get('flights_ok', 0)} finished (band: 5–95 %)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path


def plot_scatter(rows: list[dict[str, Any]], summary: dict[str, Any], sens: dict[str, dict[str, float]],
                 path: Path) -> Path | None:
    params = list(sens)
    names = chosen_metrics(summary)[:4]
    if not params or not names:
        return None
    ok = [r for r in rows if r["status"] == "ok"]
    fig, axes = plt.subplots(len(names), len(params), figsize=(3.4 * len(params), 2.6 * len(names)),
                             squeeze=False)
    for i, m in enumerate(names):
        for j, p in enumerate(params):
            ax = axes[i, j]
            x = np.array([r[p] for r in ok if m in r and p in r], dtype=float)
            y = np.array([r[m] for r in ok if m in r and p in r], dtype=float)
            ax.scatter(x, y, s=6, color="#3182bd")
            rho = sens[p].get(m)
            ax.set_title(f"ρ = {rho:+.2f}" if rho is not None else "", fontsize=8)
            ax.tick_params(labelsize=7)
            if i == len(names) - 1:
                ax.set_xlabel(p, fontsize=8)
            if j == 0:
                ax.set_ylabel(m, fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return path
