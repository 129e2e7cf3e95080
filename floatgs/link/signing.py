"""MAVLink 2 message signing from a passphrase.

key = SHA-256(passphrase as UTF-8), 32 bytes: the same derivation MAVProxy's `signing setup` and
Mission Planner use, so a passphrase typed in any of them gives the same key. With a key set, an
endpoint signs what it sends and drops unsigned, wrongly signed and replayed packets: the signature
must hold and each stream's 48-bit timestamp (10 µs units) must increase.
"""

from __future__ import annotations

import functools
import hashlib
import hmac
import json
import math
import os
import time
from pathlib import Path
from typing import Any

NEW_STREAM_WINDOW = 6_000_000  # a stream not seen before may start up to one minute (10 µs units) behind us


def key_from_passphrase(passphrase: str) -> bytes:
    """SHA-256 of the passphrase. Raises ValueError on an empty one."""
    if not isinstance(passphrase, str) or not passphrase:
        raise ValueError("signing_passphrase: must be a non-empty string")
    return hashlib.sha256(passphrase.encode("utf-8")).digest()


def apply_signing(conn: Any, key: bytes, link_id: int = 0) -> None:
    """Sign outgoing packets with `key` and accept only correctly signed incoming ones."""
    if len(key) != 32:
        raise ValueError(f"signing key: expected 32 bytes, got {len(key)}")
    conn.setup_signing(key, sign_outgoing=True, allow_unsigned_callback=None, link_id=link_id)
    conn.mav.check_signature = functools.partial(check_signature, conn.mav.signing)


def check_signature(signing: Any, msgbuf: bytearray, src_system: int, src_component: int) -> bool:
    """Accept a signed packet: its signature first, then its stream's timestamp, which only a packet
    that passed moves on. (pymavlink's own check records the timestamp before it checks the signature:
    forged packets could then push a stream's timestamp to the end of time, so that the real sender is
    refused for good, and add streams without end.)"""
    link_id, stamp, signature = msgbuf[-13], int.from_bytes(msgbuf[-12:-6], "little"), bytes(msgbuf[-6:])
    if not hmac.compare_digest(hashlib.sha256(signing.secret_key + bytes(msgbuf[:-6])).digest()[:6], signature):
        return False
    stream = (link_id, src_system, src_component)
    last = signing.stream_timestamps.get(stream)
    if last is not None and stamp <= last:
        return False  # a replay (or older than one already taken)
    if last is None and stamp + NEW_STREAM_WINDOW < signing.timestamp:
        return False  # a new stream far in the past: a recording
    signing.stream_timestamps[stream] = stamp
    signing.timestamp = max(signing.timestamp, stamp)
    return True


class SigningStore:
    """The signing timestamps of one endpoint kept in a file across restarts, as the MAVLink signing
    spec asks: our own timestamp restarts at max(clock, stored) and each incoming stream's last
    accepted timestamp is restored, so a packet captured before a restart is still a replay after it.

    File: JSON {"timestamp": T, "streams": [[link_id, system, component, T], ...]}, written atomically
    (mode 0600) by `save` — call it before acting on what was received, so that nothing acted on can be
    replayed after a crash, and now and then (`maybe_save`) for our own timestamp. It survives the
    process being killed; a power cut may lose the last writes (no fsync)."""

    SAVE_EVERY_S = 10.0

    def __init__(self, path: str | Path, conn: Any) -> None:
        self.path = Path(path)
        self.signing = conn.mav.signing
        self._last_save = -math.inf
        self.error = ""
        try:
            data = json.loads(self.path.read_text())
            stored = int(data.get("timestamp", 0))
            streams = {(int(a), int(b), int(c)): int(t) for a, b, c, t in data.get("streams", [])}
        except FileNotFoundError:
            return
        except (OSError, ValueError, TypeError) as exc:
            raise ValueError(f"signing state {self.path}: unreadable ({exc}); remove it to start afresh") from exc
        self.signing.timestamp = max(self.signing.timestamp, stored + 1)
        for key, ts in streams.items():
            self.signing.stream_timestamps[key] = max(ts, self.signing.stream_timestamps.get(key, 0))

    def save(self) -> None:
        streams = [[*key, ts] for key, ts in sorted(self.signing.stream_timestamps.items())]
        text = json.dumps({"timestamp": int(self.signing.timestamp), "streams": streams})
        tmp = self.path.with_name(self.path.name + ".tmp")
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            with os.fdopen(fd, "w") as fh:
                fh.write(text)
            os.replace(tmp, self.path)
            self.error = ""
        except OSError as exc:
            self.error = f"signing state {self.path}: cannot save ({exc.strerror or exc})"
        self._last_save = time.monotonic()

    def maybe_save(self) -> None:
        if time.monotonic() - self._last_save >= self.SAVE_EVERY_S:
            self.save()


def check_passphrase(passphrase: str | None) -> None:
    """ValueError for an empty --signing-passphrase (None: unsigned, allowed)."""
    if passphrase is not None and not passphrase:
        raise ValueError("--signing-passphrase: empty; give a passphrase, or leave the option out to run unsigned")
