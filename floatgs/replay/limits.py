"""How big a log may be replayed: the ground station holds a log's rows in memory while it plays."""

from __future__ import annotations

# The largest log replayed: a file of at most MAX_LOG_BYTES is read (a bigger one is refused before a
# byte of it is read), and of at most MAX_LOG_ROWS rows (an hour at 50 Hz; its numbers are held in
# memory, 320 bytes a row: ~58 MB; a file of short rows could hold several times more per MiB).
MAX_LOG_BYTES = 64 * 2**20
MAX_LOG_ROWS = 180_000


def too_many_rows(name: str, rows: int) -> ValueError:
    return ValueError(f"{name}: more than {MAX_LOG_ROWS} rows ({rows} at least); logs of at most "
                      f"{MAX_LOG_ROWS} rows (an hour at 50 Hz) are replayed")
