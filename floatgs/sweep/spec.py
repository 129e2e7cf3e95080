"""Sweep files: what to fly, the seeds, what stays fixed and what varies (a grid and distributions).

    [sweep]
    name = "figure8_seeds"
    fly = "experiment.figure8"   # a target name (floatgs.sweep.targets) or "module:function"
    seeds = 100                  # flights with seed = seed_start … seed_start + seeds − 1
    seed_start = 0
    draws = 1                    # draws of the [random] parameters per seed and grid point
    draw_seed = 0                # seeds the draws (each flight's own stream: resumable, order-free)
    timeout_s = 900.0

    [fixed]                      # fields of the target's config, the same in every flight
    mismatch = true

    [grid]                       # every combination of these values
    plant_kcs_scale = [0.9, 1.0, 1.1]

    [random.plant_mass_scale]    # one distribution per table: normal | uniform | log-uniform
    dist = "normal"
    mean = 1.0
    std = 0.05
    low = 0.9                    # bounds (a normal is truncated to them)
    high = 1.1

    [paper]                      # reference values, marked on the histograms
    rmse_m = 0.102

    [summary]
    maximize = ["pull_m"]        # metrics where higher is better (their worst seed is their lowest)
    group_by = ["vehicle"]       # [grid] parameters whose values are also summarised apart

A parameter name is a field of the target's config ("plant_mass_scale", "mode", …) or a controller
gain, `control.KEY[i,j]` or `paper_control.KEY[i,j]`: components of a gain of the airframe file's
[control] or [paper_control] table (all of them without an index).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from floatgs.config import ConfigError, load_section, read_toml, require_positive
from floatgs.sweep.targets import build_config, resolve_target

DISTRIBUTIONS = ("normal", "uniform", "log-uniform")


@dataclass(frozen=True)
class SweepHeader:
    name: str
    fly: str
    seeds: int = 1
    seed_start: int = 0
    draws: int = 1
    draw_seed: int = 0
    timeout_s: float = 900.0

    def validate(self) -> None:
        if self.seeds < 1:
            raise ValueError(f"seeds: must be at least 1, got {self.seeds}")
        if self.draws < 1:
            raise ValueError(f"draws: must be at least 1, got {self.draws}")
        require_positive(timeout_s=self.timeout_s)
        if not self.name or "/" in self.name:
            raise ValueError(f"name: must be a non-empty file name, got {self.name!r}")


@dataclass(frozen=True)
class Distribution:
    dist: str
    low: float
    high: float
    mean: float | None = None
    std: float | None = None

    def validate(self) -> None:
        if self.dist not in DISTRIBUTIONS:
            raise ValueError(f"dist: expected one of {', '.join(DISTRIBUTIONS)}, got {self.dist!r}")
        if not self.low < self.high:
            raise ValueError(f"high: must be above low ({self.low}), got {self.high}")
        if self.dist == "log-uniform" and self.low <= 0.0:
            raise ValueError(f"low: a log-uniform needs positive bounds, got {self.low}")
        if self.dist == "normal":
            if self.mean is None or self.std is None:
                raise ValueError("mean: a normal needs mean and std")
            require_positive(std=self.std)
        elif self.mean is not None or self.std is not None:
            raise ValueError(f"{'mean' if self.mean is not None else 'std'}: only a normal takes it")

    def draw(self, rng: np.random.Generator) -> float:
        """One value within [low, high] (a normal truncated there by rejection)."""
        if self.dist == "uniform":
            return float(rng.uniform(self.low, self.high))
        if self.dist == "log-uniform":
            return float(math.exp(rng.uniform(math.log(self.low), math.log(self.high))))
        if self.mean is None or self.std is None:  # checked in __post_init__
            raise ValueError("mean: a normal needs mean and std")
        for _ in range(10000):
            v = float(rng.normal(self.mean, self.std))
            if self.low <= v <= self.high:
                return v
        raise ValueError(f"normal({self.mean}, {self.std}) almost never falls in [{self.low}, {self.high}]")


@dataclass(frozen=True)
class SummaryOptions:
    maximize: tuple[str, ...] = ()
    group_by: tuple[str, ...] = ()  # also summarise each value of these parameters apart


@dataclass(frozen=True)
class Flight:
    """One flight of a sweep: picklable, run by `floatgs.sweep.targets.run_flight` in any worker."""

    index: int
    fly: str  # "module:function"
    fixed: dict[str, Any]
    params: dict[str, Any]  # what varies, as the rows show it (seed first)
    timeout_s: float
    labels: dict[str, Any] = field(default_factory=dict)  # row columns that are not config fields


@dataclass(frozen=True)
class SweepSpec:
    header: SweepHeader
    fixed: dict[str, Any]
    grid: dict[str, list[Any]]
    random: dict[str, Distribution]
    paper: dict[str, float]
    summary: SummaryOptions
    source: str
    fingerprint: str = ""  # hash of the file's meaning: a resumed sweep must be the same sweep
    flights: tuple[Flight, ...] = field(default=(), repr=False)

    @property
    def parameter_names(self) -> list[str]:
        return ["seed", *self.grid, *self.random]


SECTIONS = ("sweep", "fixed", "grid", "random", "paper", "summary")


def load_sweep(path: str | Path, extra_sections: tuple[str, ...] = ()) -> SweepSpec:
    """Read and validate a sweep file: every flight's config is built (not flown), so a bad key,
    type or value is a ConfigError naming it before anything flies."""
    source = str(path)
    data = read_toml(path)
    return sweep_from_dict(data, source, extra_sections)


def sweep_from_dict(data: dict[str, Any], source: str, extra_sections: tuple[str, ...] = ()) -> SweepSpec:
    for key in data:
        if key not in SECTIONS + extra_sections:
            raise ConfigError(source, key, f"unknown table (expected: {', '.join(SECTIONS + extra_sections)})")
    if "sweep" not in data:
        raise ConfigError(source, "sweep", "missing [sweep] table")
    header = load_section(SweepHeader, _table(data, "sweep", source), source, "sweep")
    fly = resolve_target(header.fly, source, "sweep.fly")
    fixed = dict(_table(data, "fixed", source))
    grid = _table(data, "grid", source)
    for name, values in grid.items():
        if not isinstance(values, list) or not values:
            raise ConfigError(source, f"grid.{name}", "expected a non-empty array of values")
    random = {name: load_section(Distribution, _table(_table(data, "random", source), name, source, "random"),
                                 source, f"random.{name}")
              for name in _table(data, "random", source)}
    paper = {}
    for name, v in _table(data, "paper", source).items():
        if isinstance(v, bool) or not isinstance(v, int | float):
            raise ConfigError(source, f"paper.{name}", f"expected a number, got {v!r}")
        paper[name] = float(v)
    summary = load_section(SummaryOptions, _table(data, "summary", source), source, "summary")
    seen: dict[str, str] = {}
    for table, names in (("fixed", fixed), ("grid", grid), ("random", random)):
        for name in names:
            if name == "seed":
                raise ConfigError(source, f"{table}.seed", "the seeds come from [sweep] seeds and seed_start")
            if name in seen:
                raise ConfigError(source, f"{table}.{name}", f"already set in [{seen[name]}]")
            seen[name] = table
    for i, name in enumerate(summary.group_by):
        if name not in grid:
            raise ConfigError(source, f"summary.group_by[{i}]", f"{name!r} is not a [grid] parameter")
    spec = SweepSpec(header, fixed, grid, random, paper, summary, source)
    flights = tuple(make_flights(spec, fly))
    for f in flights:
        build_config(f.fly, f.fixed, f.params, source)
    digest = hashlib.sha256(json.dumps([fly, fixed, grid, {k: vars(d) for k, d in random.items()},
                                        vars(header) | {"name": None}], sort_keys=True, default=str).encode())
    return SweepSpec(header, fixed, grid, random, paper, summary, source, digest.hexdigest()[:16], flights)


def make_flights(spec: SweepSpec, fly: str) -> list[Flight]:
    """Seed-major order (so the first flights cover every grid point), then grid, then draws."""
    h = spec.header
    combos = list(itertools.product(*spec.grid.values())) if spec.grid else [()]
    flights: list[Flight] = []
    for s in range(h.seed_start, h.seed_start + h.seeds):
        for combo in combos:
            for _ in range(h.draws):
                index = len(flights)
                rng = np.random.default_rng([h.draw_seed, index])
                params: dict[str, Any] = {"seed": s, **dict(zip(spec.grid, combo, strict=True))}
                params.update({name: d.draw(rng) for name, d in spec.random.items()})
                flights.append(Flight(index, fly, spec.fixed, params, h.timeout_s))
    return flights


def _table(data: dict[str, Any], key: str, source: str, prefix: str = "") -> dict[str, Any]:
    value = data.get(key, {})
    if not isinstance(value, dict):
        raise ConfigError(source, f"{prefix}.{key}" if prefix else key, "expected a table")
    return value
