"""`floatgs sweep SPEC.toml` and `floatgs tune SPEC.toml`."""

from __future__ import annotations

import argparse


def _backend_args(p: argparse.ArgumentParser) -> None:
    p.add_argument("--workers", type=int, metavar="N", help="flights at once (default: one per core)")
    p.add_argument("--ray", metavar="ADDRESS", help="run on Ray: 'auto' starts a local cluster (loopback), "
                                                     "else the address of a running one")
    p.add_argument("--out", metavar="DIR", help="rows, summary and figures here (default: runs/NAME)")
    p.add_argument("--json", action="store_true", help="print one JSON object as the last line")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("sweep", help="fly a sweep file's flights (seeds × parameters) and summarise them")
    p.add_argument("spec", metavar="SPEC.toml")
    p.add_argument("--limit", type=int, metavar="N", help="fly only the first N flights")
    _backend_args(p)
    p.set_defaults(func=run_sweep_command)
    t = sub.add_parser("tune", help="tune controller gains with Optuna (TPE), each trial a small sweep")
    t.add_argument("spec", metavar="SPEC.toml")
    t.add_argument("--trials", type=int, metavar="N", help="trials in the study in all (default: the file's)")
    _backend_args(t)
    t.set_defaults(func=run_tune_command)


def _options(args: argparse.Namespace):
    from floatgs.sweep.backends import BackendOptions

    return ("ray" if args.ray else "pool"), BackendOptions(workers=args.workers, address=args.ray)


def run_sweep_command(args: argparse.Namespace) -> int:
    from floatgs.cli import print_result
    from floatgs.sweep.results import summary_text
    from floatgs.sweep.runner import run_sweep
    from floatgs.sweep.spec import load_sweep

    spec = load_sweep(args.spec)
    backend, options = _options(args)
    result = run_sweep(spec, args.out, backend, options, args.limit)
    if args.json:
        print_result(result, True)
    else:
        print(summary_text(result, result["sensitivity"]))
        for f in result["failures"]:
            print(f"flight {f['flight']} (seed {f['seed']}): {f['status']}: {f['reason']}")
        print(f"rows: {result['rows']}")
        for path in result.get("plots", []):
            print(f"figure: {path}")
    return 0


def run_tune_command(args: argparse.Namespace) -> int:
    from floatgs.cli import print_result
    from floatgs.sweep.tune import load_tune, run_tune

    spec = load_tune(args.spec)
    backend, options = _options(args)
    result = run_tune(spec, args.out, backend, options, args.trials)
    if args.json:
        print_result(result, True)
    else:
        print(f"best objective {result['best_value']:.6g} (trial {result['best_trial']} of {result['trials']})")
        print("best parameters: " + ", ".join(f"{k} = {v:.6g}" for k, v in result["best_params"].items()))
        print(result["gains_toml"], end="")
        print(f"figure: {result['png']}")
    return 0
