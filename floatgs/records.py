"""Records the simulation loop builds per tick: NamedTuples without their checks, and packed rows.

Both exist for the loop's speed: allocations that outlive a tick make the garbage collector rescan
ever more objects, and Python-level constructors cost more than the work they carry.
"""

from __future__ import annotations

import struct
from collections.abc import Callable, Sequence
from functools import partial
from typing import Any, TypeVar

import numpy as np

T = TypeVar("T", bound=tuple)


def record_maker(cls: type[T]) -> Callable[[tuple[Any, ...]], T]:
    """A constructor of the NamedTuple `cls` from one tuple holding every field, in order.

    Calling a NamedTuple class runs its generated Python `__new__`: ≈ 0.5 µs, and about twice that
    inside the simulation loop, which builds four records per control tick. `tuple.__new__` called
    directly is half of that and checks nothing, so only the loop's hot paths use it.
    """
    return partial(tuple.__new__, cls)


class PackedRows:
    """`rows` rows of doubles in one preallocated buffer, in named column groups of given widths.

    `pack(buffer, offset, *values)` with `offset = i * row_size` writes row i: half the cost of
    assigning a row of Python floats to a numpy array, and nothing is left for the garbage collector.
    `columns()` views the buffer as numpy arrays, one per group (1-D for width 1, else rows × width).
    """

    def __init__(self, groups: Sequence[tuple[str, int]], rows: int) -> None:
        self.groups = tuple(groups)
        self.width = sum(w for _, w in self.groups)
        layout = struct.Struct(f"{self.width}d")
        self.rows = rows
        self.row_size = layout.size
        self.pack = layout.pack_into
        self.buffer = bytearray(rows * layout.size)

    def columns(self) -> dict[str, np.ndarray]:
        table = np.frombuffer(self.buffer, dtype=np.float64).reshape(self.rows, self.width)
        out, j = {}, 0
        for name, width in self.groups:
            out[name] = table[:, j] if width == 1 else table[:, j:j + width]
            j += width
        return out
