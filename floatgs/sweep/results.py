"""A sweep's rows on disk, and what they add up to.

`RowStore` keeps one CSV row per flight, appended (and fsynced) the moment the flight ends: a sweep
killed at any point keeps every finished flight, and a line cut short by the kill (no newline yet)
is dropped on reopening, so that flight runs again. A row bringing a new column rewrites the file
atomically (a temporary file renamed over it).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from pathlib import Path
from typing import Any

import numpy as np

STATUS_COLUMNS = ("flight", "trial", "status", "reason", "wall_s", "cpu_s")


def _encode(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "1" if v else "0"
    if isinstance(v, float):
        return repr(v)
    if isinstance(v, list | tuple | dict):
        return json.dumps(v)
    return str(v)


def _decode(s: str) -> Any:
    if s == "":
        return None
    if s[0] in "[{":
        try:
            return json.loads(s)
        except json.JSONDecodeError:
            return s
    try:
        return float(s)
    except ValueError:
        return s


def _line(values: list[str]) -> str:
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerow(values)
    return buf.getvalue()


class RowStore:
    """rows.csv of one sweep: `rows` (dicts, flight as int), `append(row)` durable at return."""

    def __init__(self, path: str | Path) -> None:
        self.path = Path(path)
        self.columns: list[str] = []
        self.rows: list[dict[str, Any]] = []
        if self.path.exists():
            self._load()

    def _load(self) -> None:
        text = self.path.read_text()
        if text and not text.endswith("\n"):  # the last line was cut by a kill: that flight re-runs
            text = text[: text.rfind("\n") + 1]
            self.path.write_text(text)
        reader = csv.reader(io.StringIO(text))
        header = next(reader, None)
        if header is None:
            return
        self.columns = header
        for cells in reader:
            if len(cells) != len(header):
                continue
            row = {k: _decode(c) for k, c in zip(header, cells, strict=True)}
            row["flight"] = int(row["flight"])
            if isinstance(row.get("seed"), float):
                row["seed"] = int(row["seed"])
            self.rows.append({k: v for k, v in row.items() if v is not None})

    @property
    def done(self) -> set[int]:
        return {r["flight"] for r in self.rows}

    def append(self, row: dict[str, Any]) -> None:
        new = [k for k in row if k not in self.columns]
        self.rows.append(row)
        if new or not self.path.exists():
            self.columns += new
            tmp = self.path.with_suffix(".tmp")
            with tmp.open("w") as fh:
                fh.write(_line(self.columns))
                for r in self.rows:
                    fh.write(_line([_encode(r.get(k)) for k in self.columns]))
                fh.flush()
                os.fsync(fh.fileno())
            os.replace(tmp, self.path)
            return
        fd = os.open(self.path, os.O_WRONLY | os.O_APPEND)
        try:
            os.write(fd, _line([_encode(row.get(k)) for k in self.columns]).encode())
            os.fsync(fd)
        finally:
            os.close(fd)


def metric_names(rows: list[dict[str, Any]], parameters: list[str]) -> list[str]:
    """Numeric columns of the rows that are neither parameters nor bookkeeping, in column order."""
    skip = set(parameters) | set(STATUS_COLUMNS)
    names: list[str] = []
    for r in rows:
        for k, v in r.items():
            if k not in skip and k not in names and isinstance(v, float | int) and not isinstance(v, bool):
                names.append(k)
    return names


def summarize(rows: list[dict[str, Any]], parameters: list[str], maximize: tuple[str, ...] = (),
              paper: dict[str, float] | None = None) -> dict[str, Any]:
    """Counts by status, and per metric over the flights that finished: n, mean, median, the 5 / 95 %
    percentiles (linear interpolation), the worst value (highest; lowest for `maximize`) and its seed."""
    paper = paper or {}
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    ok = [r for r in rows if r["status"] == "ok"]
    metrics: dict[str, dict[str, Any]] = {}
    for name in metric_names(ok, parameters):
        pairs = [(float(r[name]), r) for r in ok if isinstance(r.get(name), float | int)]
        if not pairs:
            continue
        values = np.array([v for v, _ in pairs])
        worst_v, worst_r = (min if name in maximize else max)(pairs, key=lambda p: p[0])
        m = {"n": len(values), "mean": float(np.mean(values)), "median": float(np.median(values)),
             "p5": float(np.percentile(values, 5)), "p95": float(np.percentile(values, 95)),
             "worst": worst_v, "worst_seed": worst_r.get("seed"), "worst_flight": worst_r["flight"]}
        if name in paper:
            m["paper"] = paper[name]
            m["paper_in_band"] = bool(m["p5"] <= paper[name] <= m["p95"])
        metrics[name] = m
    return {"flights": len(rows), **{f"flights_{k}": v for k, v in sorted(counts.items())}, "metrics": metrics}


def summarize_groups(rows: list[dict[str, Any]], parameters: list[str], group_by: tuple[str, ...],
                     maximize: tuple[str, ...] = (), paper: dict[str, float] | None = None) -> dict[str, Any]:
    """`summarize` over the rows of each combination of the `group_by` parameters' values
    (labelled "name=value, …"), in the order the values first appear."""
    groups: dict[str, list[dict[str, Any]]] = {}
    for r in rows:
        label = ", ".join(f"{g}={r.get(g)}" for g in group_by)
        groups.setdefault(label, []).append(r)
    return {label: summarize(rs, parameters, maximize, paper) for label, rs in groups.items()}


def sensitivity(rows: list[dict[str, Any]], parameters: list[str]) -> dict[str, dict[str, float]]:
    """Spearman rank correlation of each varied numeric parameter (not the seed) with each metric,
    over the finished flights; a parameter or metric that does not vary has none."""
    from scipy.stats import spearmanr

    ok = [r for r in rows if r["status"] == "ok"]
    out: dict[str, dict[str, float]] = {}
    for p in parameters:
        if p == "seed":
            continue
        xs = [r.get(p) for r in ok]
        if len(ok) < 3 or not all(isinstance(x, float | int) for x in xs) or len(set(xs)) < 2:
            continue
        table = {}
        for m in metric_names(ok, parameters):
            ys = [r.get(m) for r in ok]
            if not all(isinstance(y, float | int) and math.isfinite(y) for y in ys) or len(set(ys)) < 2:
                continue
            table[m] = float(spearmanr(xs, ys).statistic)
        out[p] = table
    return out


def summary_text(summary: dict[str, Any], sens: dict[str, dict[str, float]]) -> str:
    """The summary and the sensitivity table as aligned text."""
    lines = [f"flights {summary['flights']}: " + ", ".join(f"{k[8:]} {v}" for k, v in summary.items()
                                                            if k.startswith("flights_"))]
    lines.append(f"{'metric':28s} {'mean':>11s} {'median':>11s} {'5 %':>11s} {'95 %':>11s} {'worst':>11s}  seed"
                 "   paper")
    for name, m in summary["metrics"].items():
        paper = f"{m['paper']:.4g}" if "paper" in m else ""
        lines.append(f"{name:28s} {m['mean']:11.4g} {m['median']:11.4g} {m['p5']:11.4g} {m['p95']:11.4g} "
                     f"{m['worst']:11.4g}  {m['worst_seed']!s:>4}   {paper}")
    groups = summary.get("groups") or {}
    if groups:
        names = list(summary["metrics"])
        lines.append("median by " + ", ".join(k.split("=")[0] for k in next(iter(groups)).split(", ")) + ":")
        lines.append(f"{'metric':28s} " + " ".join(f"{k.split('=', 1)[1][:11]:>11s}" for k in groups))
        for name in names:
            cells = [g["metrics"].get(name, {}).get("median") for g in groups.values()]
            lines.append(f"{name:28s} " + " ".join(f"{c:11.4g}" if c is not None else f"{'':11s}" for c in cells))
    if sens:
        lines.append("rank correlation (Spearman) of parameter with metric:")
        for p, table in sens.items():
            top = sorted(table.items(), key=lambda kv: -abs(kv[1]))
            lines.append(f"  {p}: " + ", ".join(f"{m} {rho:+.2f}" for m, rho in top))
    return "\n".join(lines)
