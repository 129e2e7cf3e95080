"""A judged scene mission (`SceneResults.scene_result()`) in words: the verdict and every figure, as
`floatgs scene NAME --json` prints them (same keys, units in the names), for the Missions panel and
its notification."""

from __future__ import annotations

import math
from typing import Any

from floatgs.ui.text import plain

SHOWN_FIRST = ("traversed", "reached", "hooked", "pull_m", "in_pot_fraction", "poured_kg", "penetrations", "touched",
               "cloth_contacts", "pot_contacts", "min_clearance_m", "pos_err_rmse_m")
NOT_FIGURES = ("passed", "scene", "mode", "kind", "png")


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return plain(str(v)) or "–"


def verdict(result: dict[str, Any]) -> str:
    return "PASSED" if result.get("passed") else "FAILED"


def summary(result: dict[str, Any]) -> str:
    """One line for the notification: the verdict and the first figures."""
    figures = [f"{k} {_value(result[k])}" for k in SHOWN_FIRST if k in result][:4]
    return f"{plain(str(result.get('scene', 'scene')))} mission {verdict(result)}: " + ", ".join(figures)


def result_markdown(result: dict[str, Any]) -> str:
    """The verdict and a table of every figure (the headless command's keys), the telling ones first."""
    keys = [k for k in SHOWN_FIRST if k in result]
    keys += sorted(k for k in result if k not in keys and k not in NOT_FIGURES)
    rows = "\n".join(f"| {k} | {_value(result[k])} |" for k in keys)
    return (f"**Last scene mission: {verdict(result)}** ({plain(str(result.get('scene', '')))}, "
            f"{plain(str(result.get('mode', '')))}), the figures `floatgs scene --json` prints:\n\n"
            f"| figure | value |\n|---|---|\n{rows}")
