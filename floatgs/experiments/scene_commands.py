"""`floatgs scene NAME [--mode fa|ua] [--vehicle float|quad|hex] [--seed N] [--out DIR] [--json]`
and `floatgs scene curtain --compare`."""

from __future__ import annotations

import argparse

from floatgs.cli import add_realism_argument


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("scene", help="fly a scene's mission headless (gap, curtain, watering) and print its metrics")
    p.add_argument("name", help="scene name (a file in scenes/) or path to a scene TOML")
    p.add_argument("--mode", choices=("fa", "ua"), default="fa", help="flight mode of the mission (gap, watering)")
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

    realism = args.realism or "ideal"
    spec = load_scene(args.name)  # unknown name: ValueError listing the known scenes
    source = spec.source
    if args.compare and spec.kind != "curtain":
        raise ValueError(f"--compare: only the curtain scene compares vehicles, not {spec.kind!r}")
    if args.vehicle != "float" and spec.kind != "curtain":
        raise ValueError(f"--vehicle: only the curtain scene replaces the wake, not {spec.kind!r}")
    if spec.kind == "gap":
        from floatgs.experiments.scene_gap import GapConfig, run_gap

        result = run_gap(GapConfig(scene=source, mode=args.mode, seed=args.seed, realism=realism, out_dir=args.out,
                                   progress=True))
    elif spec.kind == "curtain":
        if args.mode != "fa":
            raise ValueError("--mode: the curtain mission is flown fully actuated (the point of the scene)")
        from floatgs.experiments.scene_curtain import CurtainConfig, compare_curtain, run_curtain

        if args.compare:
            result = compare_curtain(seed=args.seed, out_dir=args.out, progress=True, scene=source, realism=realism)
            print(result.pop("table"))
        else:
            result = run_curtain(CurtainConfig(scene=source, vehicle=args.vehicle, seed=args.seed, realism=realism,
                                               out_dir=args.out, progress=True))
    else:
        from floatgs.experiments.scene_watering import WateringConfig, run_watering

        result = run_watering(WateringConfig(scene=source, mode=args.mode, seed=args.seed, realism=realism,
                                             out_dir=args.out, progress=True))
    print_result(result, args.json)
    return 0
