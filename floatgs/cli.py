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


def add_realism_argument(parser: argparse.ArgumentParser, controller: bool = False) -> None:
    """`--realism ideal|hardware|FILE.toml` (and with `controller`, `--controller full|paper`) on a
    subcommand that flies the simulated drone."""
    parser.add_argument("--realism", default=None, metavar="ideal|hardware|FILE.toml",
                        help="plant realism: 'ideal' (the model exactly; the default but for sim-to-paper), "
                             "'hardware' (rotor drag, vane "
                             "stall, servo backlash, IMU, mocap latency, turbulence, parameter draws, ...) "
                             "or a profile TOML like floatgs/airframe/realism.toml")
    if controller:
        parser.add_argument("--controller", choices=("full", "paper"), default="full",
                            help="flight controller: ours ('full', default) or the paper's laws ('paper')")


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
