"""Controller gains as sweep parameters: `control.KEY[i,j]` and `paper_control.KEY[i,j]` name components
of the airframe file's gain tables (all components without an index); a flight's config carries the
touched tables whole, as a gains file (`--gains FILE`) holds them."""

from __future__ import annotations

import re
from typing import Any

from floatgs.airframe.params import DEFAULT_AIRFRAME_FILE, GAIN_TABLES, airframe_from_dict
from floatgs.config import ConfigError, merge, read_toml

_NAME = re.compile(rf"^({'|'.join(GAIN_TABLES)})\.(\w+)(?:\[(\d+(?:\s*,\s*\d+)*)\])?$")


def is_gain(name: str) -> bool:
    """Whether a parameter name addresses a gain table (`control.…`, `paper_control.…`, or a whole table)."""
    return name in GAIN_TABLES or name.split(".", 1)[0] in GAIN_TABLES


def default_table(table: str) -> dict[str, Any]:
    return dict(read_toml(DEFAULT_AIRFRAME_FILE)[table])


def set_gain(tables: dict[str, dict[str, Any]], name: str, value: Any, source: str) -> None:
    """Set `name` (`control.rate_kp[0,1]`, …) in `tables`, starting a table from the airframe file's."""
    m = _NAME.match(name)
    if m is None:
        raise ConfigError(source, name, f"expected TABLE.KEY or TABLE.KEY[i,j], TABLE one of {', '.join(GAIN_TABLES)}")
    table_name, key, idx = m.groups()
    table = tables.setdefault(table_name, default_table(table_name))
    if key not in table:
        raise ConfigError(source, name, f"unknown gain (expected one of: {', '.join(sorted(table))})")
    current = table[key]
    if not isinstance(current, list):
        if idx is not None:
            raise ConfigError(source, name, f"{key} is a scalar: no index")
        table[key] = value
        return
    if idx is None:
        table[key] = list(value) if isinstance(value, list) else [value] * len(current)
        return
    new = list(current)
    for i in (int(j) for j in idx.split(",")):
        if i >= len(new):
            raise ConfigError(source, name, f"index {i} out of range (0..{len(new) - 1})")
        new[i] = value
    table[key] = new


def apply_gain(tables: dict[str, dict[str, Any]], name: str, value: Any, source: str) -> None:
    """A parameter `TABLE.KEY[i]`, or a whole `TABLE` given as a table of keys."""
    if name in GAIN_TABLES:
        if not isinstance(value, dict):
            raise ConfigError(source, name, "expected a table of gains")
        for key, v in value.items():
            set_gain(tables, f"{name}.{key}", v, source)
    else:
        set_gain(tables, name, value, source)


def check_gains(tables: dict[str, dict[str, Any]], source: str) -> None:
    """The tables over the airframe file validate (a bad value is a ConfigError naming TABLE.KEY)."""
    airframe_from_dict(merge(read_toml(DEFAULT_AIRFRAME_FILE), tables), source)


def gains_toml(params: dict[str, Any]) -> str:
    """The gains among `params` as TOML tables with full vectors (what --gains FILE accepts)."""
    tables: dict[str, dict[str, Any]] = {}
    touched: dict[str, list[str]] = {}
    for name, v in params.items():
        m = _NAME.match(name)
        if m is None:
            continue
        set_gain(tables, name, float(v), "<tune>")
        keys = touched.setdefault(m.group(1), [])
        if m.group(2) not in keys:
            keys.append(m.group(2))
    lines: list[str] = []
    for table_name, keys in touched.items():
        lines.append(f"[{table_name}]")
        for key in keys:
            v = tables[table_name][key]
            lines.append(f"{key} = [{', '.join(f'{x:.6g}' for x in v)}]" if isinstance(v, list) else f"{key} = {v:.6g}")
    return "\n".join(lines) + "\n" if lines else ""
