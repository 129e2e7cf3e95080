"""MAVLink 2 message signing from a passphrase.

key = SHA-256(passphrase as UTF-8), 32 bytes: the same derivation MAVProxy's `signing setup` and
Mission Planner use, so a passphrase typed in any of them gives the same key. With a key set, an
endpoint signs what it sends and drops unsigned, wrongly signed and replayed packets (pymavlink checks
the signature and that each stream's 48-bit timestamp increases).
"""

from __future__ import annotations

import hashlib
from typing import Any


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
