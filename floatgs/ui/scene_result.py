"""A judged scene mission (`SceneResults.scene_result()`) in words: the verdict and every figure, as
`floatgs scene NAME --json` prints them (same keys, units in the names), for the Missions panel (HTML)
and its notification (plain text)."""

from __future__ import annotations

import math
from typing import Any

from floatgs.ui.text import html_text, inert, table_html, text_block

SHOWN_FIRST = ("traversed", "reached", "hooked", "pull_m", "in_pot_fraction", "poured_kg", "penetrations", "touched",
               "cloth_contacts", "pot_contacts", "min_clearance_m", "pos_err_rmse_m")
NOT_FIGURES = ("passed", "scene", "mode", "kind", "png")


def _value(v: Any) -> str:
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return "–" if not math.isfinite(v) else f"{v:.4g}"
    return inert(v, 200) or "–"


def verdict(result: dict[str, Any]) -> str:
    return "PASSED" if result.get("passed") else "FAILED"


def summary(result: dict[str, Any]) -> str:
    """One line for the notification: the verdict and the first figures."""
    figures = [f"{k} {_value(result[k])}" for k in SHOWN_FIRST if k in result][:4]
    return f"{inert(result.get('scene', 'scene'), 80)} mission {verdict(result)}: " + ", ".join(figures)


def result_html(result: dict[str, Any]) -> str:
    """The verdict and a table of every figure (the headless command's keys), the telling ones first."""
    keys = [k for k in SHOWN_FIRST if k in result]
    keys += sorted(k for k in result if k not in keys and k not in NOT_FIGURES)
    return text_block(f"<b>Last scene mission: {verdict(result)}</b> ({html_text(result.get('scene', ''))}, "
                      f"{html_text(result.get('mode', ''))}), the figures <code>floatgs scene --json</code> prints:"
                      + table_html(("figure", "value"), ((k, _value(result[k])) for k in keys)))
