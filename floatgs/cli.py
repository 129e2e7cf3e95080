"""The `floatgs` command. Each part of the project registers its own subcommands."""

from __future__ import annotations

import argparse
import importlib
import json
import sys
from typing import Any

# Modules with a `register(subparsers)` that adds their subcommands (each sets `func`).
COMMAND_MODULES = (
    "floatgs.experiments.commands",
    "floatgs.bench",
    "floatgs.ui.commands",
    "floatgs.link.commands",
    "floatgs.experiments.scene_commands",
    "floatgs.sweep.commands",
)


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="floatgs", description="FLOAT drone simulator and ground station")
    sub = parser.add_subparsers(dest="command", required=True)
    for name in COMMAND_MODULES:
        importlib.import_module(name).register(sub)
    return parser


def print_result(result: dict[str, Any], as_json: bool) -> None:
    """Human-readable lines, or (with --json) one JSON object as the last line of stdout."""
    if as_json:
        print(json.dumps(result, sort_keys=True, default=str))
        return
    for key, value in result.items():
        if isinstance(value, float):
            print(f"{key:28s} {value:.6g}")
        else:
            print(f"{key:28s} {value}")


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except KeyboardInterrupt:
        return 130
    except (ValueError, FileNotFoundError) as exc:
        print(f"floatgs: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
