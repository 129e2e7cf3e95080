"""`floatgs bench` hands each provider exactly the options it declares: every provider takes them (and
needs no other), so no flag combination fails with a TypeError before a figure is measured."""

from __future__ import annotations

import argparse
import importlib
import inspect

import pytest

from floatgs.bench import PROVIDERS, register


def _parse(*argv: str) -> argparse.Namespace:
    parser = argparse.ArgumentParser()
    register(parser.add_subparsers())
    return parser.parse_args(["bench", *argv])


@pytest.mark.parametrize("provider", PROVIDERS, ids=lambda p: p.target)
def test_each_provider_takes_the_options_the_command_line_gives_it(provider):
    module, _, func = provider.target.partition(":")
    fn = getattr(importlib.import_module(module), func)
    args = _parse(*sorted({f"--{p.flag}" for p in PROVIDERS if p.flag is not None}))
    bound = inspect.signature(fn).bind(**{o: getattr(args, o) for o in provider.options})  # TypeError if not
    bound.apply_defaults()
    assert set(provider.options) <= set(bound.arguments)
    if provider.flag is not None:
        assert getattr(args, provider.flag) is True  # its flag exists on the command line


def test_plain_bench_runs_the_always_providers_only(monkeypatch):
    called = []
    for p in PROVIDERS:
        monkeypatch.setattr(type(p), "run", lambda self, args: called.append(self.target) or {})
    from floatgs.bench import run

    run(_parse("--json"))
    assert called == [p.target for p in PROVIDERS if p.flag is None]
    called.clear()
    run(_parse("--link", "--only", "flags", "--json"))
    assert called == [p.target for p in PROVIDERS if p.flag == "link"] and "floatgs.link.bench:link_bench" in called
