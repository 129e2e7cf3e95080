"""`floatgs scene NAME [--mode fa|ua] [--vehicle float|quad|hex] [--seed N] [--out DIR] [--json]`
and `floatgs scene curtain --compare`: the runner, options and comparison each scene kind declares
in the registry (`floatgs.scene_kinds`)."""

from __future__ import annotations

import argparse

from floatgs.cli import add_realism_argument
from floatgs.scene_parts import MODES


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scene", help="fly a scene's mission headless (gap, curtain, watering, obstacle courses) "
                                     "and print its metrics")
    p.add_argument("name", help="scene name (a file in scenes/) or path to a scene TOML")
    p.add_argument("--mode", choices=MODES, default=None,
                   help="flight mode of the whole mission (default: gap and watering fa; obstacle courses: each "
                        "waypoint's own)")
    p.add_argument("--vehicle", choices=("float", "quad", "hex"), default="float",
                   help="curtain: whose wake blows on the cloth at the station (quad/hex: station only)")
    p.add_argument("--compare", action="store_true",
                   help="curtain: run FLOAT, the tilted quadrotor and the hexarotor; markdown table + bar chart")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--out", metavar="DIR", help="write the PNG summary (and the comparison table) here")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")
    add_realism_argument(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from floatgs.cli import print_result
    from floatgs.scene import load_scene
    from floatgs.scene_kinds import scene_kind
    from floatgs.scene_parts import resolve

    realism = args.realism or "ideal"
    spec = load_scene(args.name)  # unknown name: ValueError listing the known scenes
    kind = scene_kind(spec.kind)
    if args.mode is not None and args.mode not in kind.modes:
        raise ValueError(f"--mode: the {kind.name} mission is flown {' or '.join(kind.modes)} only")
    if args.vehicle not in kind.vehicles:
        raise ValueError(f"--vehicle: a {kind.name} scene flies {', '.join(kind.vehicles)} only")
    if args.compare:
        if not kind.compare:
            raise ValueError(f"--compare: a {kind.name} scene has no comparison of vehicles")
        result = resolve(kind.compare)(seed=args.seed, out_dir=args.out, progress=True, scene=spec.source,
                                       realism=realism)
        print(result.pop("table"))
    else:
        options = {"scene": spec.source, "seed": args.seed, "realism": realism, "out_dir": args.out, "progress": True}
        if len(kind.modes) > 1 and args.mode is not None:
            options["mode"] = args.mode
        if len(kind.vehicles) > 1:
            options["vehicle"] = args.vehicle
        result = resolve(kind.runner)(resolve(kind.config)(**options))
    print_result(result, args.json)
    return 0
