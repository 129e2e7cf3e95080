"""Building NamedTuple records in the simulation loop."""

from __future__ import annotations

from collections.abc import Callable
from functools import partial
from typing import Any, TypeVar

T = TypeVar("T", bound=tuple)


def record_maker(cls: type[T]) -> Callable[[tuple[Any, ...]], T]:
    """A constructor of the NamedTuple `cls` from one tuple holding every field, in order.

    Calling a NamedTuple class runs its generated Python `__new__`: ≈ 0.5 µs, and about twice that
    inside the simulation loop, which builds four records per control tick. `tuple.__new__` called
    directly is half of that and checks nothing, so only the loop's hot paths use it.
    """
    return partial(tuple.__new__, cls)
