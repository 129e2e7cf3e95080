"""Typed loading of TOML parameter files into dataclasses.

Every vehicle and scene parameter lives in a TOML file. `load_section` fills a (possibly nested)
dataclass from a table and rejects a missing, unknown, mistyped or non-finite key with a
`ConfigError` that names the file and the dotted key.
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from pathlib import Path
from typing import TYPE_CHECKING, Any, TypeVar

if TYPE_CHECKING:
    from _typeshed import DataclassInstance

T = TypeVar("T", bound="DataclassInstance")


class ConfigError(ValueError):
    """A parameter file is malformed; the message names the file and the key."""

    def __init__(self, source: str, key: str, problem: str) -> None:
        self.source = source
        self.key = key
        super().__init__(f"{source}: {key}: {problem}")


MAX_TOML_BYTES = 1024 * 1024  # a parameter file is a few kB; /dev/zero or a log file is not one


def read_toml(path: str | Path) -> dict[str, Any]:
    """Parse a TOML file; a missing, unreadable, special (a device, a FIFO) or oversized file, or a
    syntax error, becomes a ConfigError naming the file."""
    path = Path(path)
    try:
        if not path.is_file():
            problem = "file not found" if not path.exists() else "not a regular file"
            raise ConfigError(str(path), "<file>", problem)
        with path.open("rb") as fh:
            data = fh.read(MAX_TOML_BYTES + 1)
    except OSError as exc:
        raise ConfigError(str(path), "<file>", exc.strerror or str(exc)) from None
    if len(data) > MAX_TOML_BYTES:
        raise ConfigError(str(path), "<file>", f"larger than {MAX_TOML_BYTES // 1024} kB: not a parameter file")
    try:
        return tomllib.loads(data.decode("utf-8"))
    except UnicodeDecodeError as exc:
        raise ConfigError(str(path), "<syntax>", f"not UTF-8 text ({exc.reason})") from None
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(str(path), "<syntax>", str(exc)) from exc


def _convert(value: Any, hint: Any, source: str, key: str) -> Any:
    origin = typing.get_origin(hint)
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        if not isinstance(value, dict):
            raise ConfigError(source, key, f"expected a table, got {type(value).__name__}")
        return load_section(hint, value, source, key)
    if hint is float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ConfigError(source, key, f"expected a number, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ConfigError(source, key, f"value must be finite, got {value}")
        return value
    if hint is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise ConfigError(source, key, f"expected an integer, got {value!r}")
        return value
    if hint is bool:
        if not isinstance(value, bool):
            raise ConfigError(source, key, f"expected true or false, got {value!r}")
        return value
    if hint is str:
        if not isinstance(value, str):
            raise ConfigError(source, key, f"expected a string, got {value!r}")
        return value
    if origin is tuple:
        args = typing.get_args(hint)
        if not isinstance(value, list):
            raise ConfigError(source, key, f"expected an array, got {value!r}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(v, args[0], source, f"{key}[{i}]") for i, v in enumerate(value))
        if len(value) != len(args):
            raise ConfigError(source, key, f"expected {len(args)} values, got {len(value)}")
        return tuple(_convert(v, a, source, f"{key}[{i}]") for i, (v, a) in enumerate(zip(value, args, strict=True)))
    if origin in (typing.Union, types.UnionType):
        errors = []
        for arg in typing.get_args(hint):
            try:
                return _convert(value, arg, source, key)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError(source, key, f"value {value!r} fits none of {hint}")
    raise TypeError(f"unsupported parameter type {hint!r} for {key}")


def convert_value(value: Any, hint: Any, source: str, key: str) -> Any:
    """One value checked and converted to a type hint as `load_section` does for a field."""
    return _convert(value, hint, source, key)


def load_section(cls: type[T], table: dict[str, Any], source: str, prefix: str = "") -> T:
    """Build dataclass `cls` from `table`; every field without a default must be present."""
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls)}
    for name in table:
        if name not in fields:
            raise ConfigError(source, _join(prefix, name),
                              f"unknown key (expected one of: {', '.join(sorted(fields))})")
    kwargs = {}
    for name, f in fields.items():
        key = _join(prefix, name)
        if name not in table:
            if f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
                raise ConfigError(source, key, "missing key")
            continue
        kwargs[name] = _convert(table[name], hints[name], source, key)
    obj = construct(cls, kwargs, source, prefix)
    check = getattr(obj, "validate", None)
    if check is not None:
        try:
            check()
        except ConfigError:
            raise
        except ValueError as exc:
            # validate() reports "key: problem"; re-anchor the key under this section
            sub, _, problem = str(exc).partition(": ")
            raise ConfigError(source, _join(prefix, sub), problem or str(exc)) from exc
    return obj


def construct(cls: type[T], kwargs: dict[str, Any], source: str, prefix: str = "") -> T:
    """`cls(**kwargs)`; a ValueError its __post_init__ raises ("key: problem") becomes a ConfigError."""
    try:
        return cls(**kwargs)
    except ConfigError:
        raise
    except ValueError as exc:
        sub, _, problem = str(exc).partition(": ")
        raise ConfigError(source, _join(prefix, sub), problem or str(exc)) from exc


def require_positive(**values: float) -> None:
    """For a dataclass's validate(): ValueError("key: must be positive, got v") for the first value ≤ 0."""
    for key, v in values.items():
        if not v > 0.0:
            raise ValueError(f"{key}: must be positive, got {v}")


def require_non_negative(**values: float) -> None:
    """For a dataclass's validate(): ValueError("key: must not be negative, got v") for the first v < 0."""
    for key, v in values.items():
        if v < 0.0:
            raise ValueError(f"{key}: must not be negative, got {v}")


def require_within(lo: float, hi: float, **values: float | tuple[float, ...]) -> None:
    """For a dataclass's validate(): ValueError("key: must be within lo…hi, got v") for the first value
    (or element of a tuple value, named key[i]) outside [lo, hi]. The bounds keep a simulation finite."""
    for key, v in values.items():
        items = list(enumerate(v)) if isinstance(v, tuple) else [(None, v)]
        for i, x in items:
            if not lo <= x <= hi:
                name = key if i is None else f"{key}[{i}]"
                raise ValueError(f"{name}: must be within {lo:g}…{hi:g}, got {x:g}")


def merge(base: dict[str, Any], override: dict[str, Any]) -> dict[str, Any]:
    """Recursive dict merge (override wins), for per-run parameter overrides."""
    out = dict(base)
    for k, v in override.items():
        if isinstance(v, dict) and isinstance(out.get(k), dict):
            out[k] = merge(out[k], v)
        else:
            out[k] = v
    return out


def _join(prefix: str, name: str) -> str:
    return f"{prefix}.{name}" if prefix else name
