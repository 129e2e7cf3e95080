"""What a sweep flies: the registry of headless runners, building their configs, and one flight.

A target is a function `run(config) -> dict` taking one frozen config dataclass (its parameter's type
hint) and returning its metrics: the same function the CLI calls. Names in `TARGETS` are shorthands;
a sweep may also name any "module:function" of that form.
"""

from __future__ import annotations

import dataclasses
import math
import signal
import threading
import time
import traceback
import typing
from collections.abc import Callable
from typing import Any

from floatgs.config import ConfigError, construct, convert_value
from floatgs.scene_kinds import KINDS
from floatgs.scene_parts import resolve
from floatgs.sweep.gains import apply_gain, check_gains, is_gain

TARGETS: dict[str, str] = {
    "experiment.figure8": "floatgs.experiments.figure8:run_figure8",
    "experiment.attitude": "floatgs.experiments.attitude:run_attitude",
    "experiment.tilted_hover": "floatgs.experiments.hover:run_tilted_hover",
    **{f"scene.{kind.name}": kind.runner for kind in KINDS.values()},  # the scene kinds' mission runners
}
RESERVED = ("out_dir", "progress")  # the sweep's, not a flight's: no artefacts, no per-flight bars


class FlightTimeout(Exception):
    """A flight ran past the sweep's timeout_s."""


def resolve_target(name: str, source: str = "<sweep>", key: str = "fly") -> str:
    """A registered name or "module:function" → "module:function" (importable, one config parameter)."""
    path = TARGETS.get(name, name)
    if ":" not in path:
        raise ConfigError(source, key, f"unknown target {name!r} (expected one of: {', '.join(TARGETS)}, "
                                       "or module:function)")
    try:
        config_class(path)
    except (ImportError, AttributeError, TypeError) as exc:
        raise ConfigError(source, key, f"cannot use {name!r}: {exc}") from exc
    return path


def target_function(path: str) -> Callable[[Any], dict[str, Any]]:
    return resolve(path)


def config_class(path: str) -> type:
    """The dataclass type of the target's one parameter."""
    fn = target_function(path)
    hints = typing.get_type_hints(fn)
    hints.pop("return", None)
    if len(hints) != 1 or not dataclasses.is_dataclass(next(iter(hints.values()))):
        raise TypeError(f"{path} must take one config dataclass parameter")
    return next(iter(hints.values()))


def build_config(path: str, fixed: dict[str, Any], params: dict[str, Any], source: str = "<sweep>") -> Any:
    """The target's config with `fixed` and `params` set: each name a config field, or a controller gain
    (`control.KEY[i]`, `paper_control.KEY[i]`: floatgs.sweep.gains). A bad name or value is a
    ConfigError naming it."""
    cls = config_class(path)
    hints = typing.get_type_hints(cls)
    fields = {f.name for f in dataclasses.fields(cls)}
    kwargs: dict[str, Any] = {}
    gains: dict[str, dict[str, Any]] = {}
    for name, value in {**fixed, **params}.items():
        if is_gain(name):
            if "gains" not in fields:
                raise ConfigError(source, name, f"{cls.__name__} takes no controller gains")
            apply_gain(gains, name, value, source)
            continue
        if name in RESERVED:
            raise ConfigError(source, name, "set by the sweep, not per flight")
        if name not in fields:
            raise ConfigError(source, name, f"not a field of {cls.__name__} (fields: "
                                            f"{', '.join(sorted(fields - set(RESERVED)))})")
        kwargs[name] = convert_value(value, hints[name], source, name)
    if gains:
        check_gains(gains, source)
        kwargs["gains"] = gains
    return construct(cls, kwargs, source)


def _metrics(result: dict[str, Any], skip: set[str]) -> dict[str, float]:
    """The numeric scalars of a result (booleans as 0/1), other than the row's own columns."""
    out = {}
    for k, v in result.items():
        if k in skip or k.startswith("_"):
            continue
        if isinstance(v, bool):
            out[k] = float(v)
        elif isinstance(v, int | float):
            out[k] = float(v)
    return out


def _alarm(signum: int, frame: Any) -> None:
    raise FlightTimeout


def run_flight(flight: Any) -> dict[str, Any]:
    """Fly one sweep flight and return its row: index, parameters, status (ok | diverged | failed |
    timeout), reason, wall time and every numeric metric. Never raises for the flight's own faults."""
    row: dict[str, Any] = {"flight": flight.index, **flight.labels, **flight.params}
    t0, cpu0 = time.perf_counter(), time.thread_time()
    timed = threading.current_thread() is threading.main_thread()
    status, reason, metrics = "ok", "", {}
    try:
        config = build_config(flight.fly, flight.fixed, flight.params)
        echoed = {f.name for f in dataclasses.fields(config)}  # a result repeating its config is no metric
        if timed:
            previous = signal.signal(signal.SIGALRM, _alarm)
            signal.setitimer(signal.ITIMER_REAL, flight.timeout_s)
        try:
            result = target_function(flight.fly)(config)
        finally:
            if timed:
                signal.setitimer(signal.ITIMER_REAL, 0.0)
                signal.signal(signal.SIGALRM, previous)
        metrics = _metrics(result, set(row) | echoed | {"wall_s", "cpu_s"})
        bad = [k for k, v in metrics.items() if not math.isfinite(v)]
        if metrics.get("finite") == 0.0:
            bad.insert(0, "finite")
        if bad:
            status = "diverged"
            reason = "state not finite" if bad[0] == "finite" else f"{bad[0]} is {metrics[bad[0]]:g}"
    except FlightTimeout:
        status, reason = "timeout", f"ran past {flight.timeout_s:g} s"
    except Exception as exc:  # a flight's fault is its row's, not the sweep's
        status = "failed"
        where = traceback.extract_tb(exc.__traceback__)[-1]
        reason = f"{type(exc).__name__}: {exc} ({where.filename.rsplit('/', 1)[-1]}:{where.lineno})"
    row.update(status=status, reason=reason, wall_s=time.perf_counter() - t0, cpu_s=time.thread_time() - cpu0)
    row.update(metrics)
    return row
