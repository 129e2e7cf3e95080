"""Run a sweep: the flights not yet in its rows, on a backend, with a progress bar; then its summary,
sensitivity table and figures in the output folder."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path
from typing import Any

from floatgs.sweep.backends import Backend, BackendOptions, make_backend
from floatgs.sweep.results import RowStore, sensitivity, summarize, summarize_groups
from floatgs.sweep.spec import Flight, SweepSpec


class ProgressBar:
    """Flights done and failed, the rate and the time left, on one stderr line."""

    def __init__(self, total: int, done: int, enabled: bool = True) -> None:
        self.total, self.done, self.failed, self.enabled = total, done, 0, enabled
        self.start_done = done
        self.t0 = time.perf_counter()

    def update(self, row: dict[str, Any]) -> None:
        self.done += 1
        self.failed += row["status"] != "ok"
        if not self.enabled:
            return
        elapsed = time.perf_counter() - self.t0
        rate = (self.done - self.start_done) / elapsed if elapsed > 0 else 0.0
        left = (self.total - self.done) / rate if rate > 0 else float("inf")
        frac = self.done / self.total if self.total else 1.0
        bar = "#" * int(24 * frac) + "." * (24 - int(24 * frac))
        eta = f"{int(left // 60)}m{int(left % 60):02d}s" if left != float("inf") else "?"
        sys.stderr.write(f"\r[{bar}] {self.done}/{self.total} flights, {self.failed} failed, "
                         f"{60 * rate:.1f}/min, {eta} left ")
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled and self.done > self.start_done:
            sys.stderr.write("\n")


def open_rows(spec: SweepSpec, out: Path) -> RowStore:
    """The sweep's row store in `out`; a folder holding another sweep's rows is refused."""
    out.mkdir(parents=True, exist_ok=True)
    meta = out / "sweep.json"
    if meta.exists():
        old = json.loads(meta.read_text())
        if old.get("fingerprint") != spec.fingerprint:
            raise ValueError(f"{out}: holds the rows of a different sweep ({old.get('source')}, or this file "
                             "since changed); give another --out or remove that folder")
    else:
        meta.write_text(json.dumps({"name": spec.header.name, "source": spec.source,
                                    "fingerprint": spec.fingerprint}, indent=1))
    return RowStore(out / "rows.csv")


def fly_flights(flights: list[Flight], store: RowStore, backend: Backend, progress: bool = True) -> None:
    """Fly those of `flights` not yet in `store` on `backend`, appending each row as it ends."""
    done = store.done
    todo = [f for f in flights if f.index not in done]
    bar = ProgressBar(len(flights), len(flights) - len(todo), progress)
    def record(row: dict[str, Any]) -> None:
        store.append(row)
        bar.update(row)

    if todo:
        try:
            backend.run(todo, record)
        finally:
            bar.close()


def run_sweep(spec: SweepSpec, out_dir: str | Path | None = None, backend: str = "pool",
              options: BackendOptions = BackendOptions(), limit: int | None = None,
              progress: bool = True, plots: bool = True) -> dict[str, Any]:
    """Fly the sweep (its first `limit` flights), resuming from the rows already in `out_dir`."""
    if limit is not None and limit < 1:
        raise ValueError(f"--limit: must be at least 1, got {limit}")
    out = Path(out_dir) if out_dir is not None else Path("runs") / spec.header.name
    store = open_rows(spec, out)
    flights = list(spec.flights[:limit] if limit is not None else spec.flights)
    wall0 = time.perf_counter()
    runner = make_backend(backend, options)
    try:
        fly_flights(flights, store, runner, progress)
    finally:
        runner.close()
    wanted = {f.index for f in flights}
    rows = sorted((r for r in store.rows if r["flight"] in wanted), key=lambda r: r["flight"])
    summary = summarize(rows, spec.parameter_names, spec.summary.maximize, spec.paper)
    if spec.summary.group_by:
        summary["groups"] = summarize_groups(rows, spec.parameter_names, spec.summary.group_by,
                                             spec.summary.maximize, spec.paper)
    sens = sensitivity(rows, spec.parameter_names)
    result: dict[str, Any] = {"sweep": spec.header.name, **summary, "sensitivity": sens,
                              "wall_s": time.perf_counter() - wall0, "rows": str(store.path)}
    if plots:
        from floatgs.sweep.plots import plot_histograms, plot_scatter

        hist = plot_histograms(rows, summary, out / "histograms.png")
        scatter = plot_scatter(rows, summary, sens, out / "scatter.png")
        result["plots"] = [str(p) for p in (hist, scatter) if p is not None]
    failures = [{"flight": r["flight"], "seed": r.get("seed"), "status": r["status"], "reason": r.get("reason", "")}
                for r in rows if r["status"] != "ok"]
    result["failures"] = failures
    (out / "summary.json").write_text(json.dumps(result, indent=1, default=str))
    return result
