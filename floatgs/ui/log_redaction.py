"""No access token in any log line the ground station writes.

A `TokenRedaction` filter sits on every logger the server's records are made on (`SERVER_LOGGERS`:
floatgs' own and websockets', whose debug lines print each request line and header, the
`Location` of the `/?token=` redirect included). It rewrites each record before any handler sees
it: the station's pilot and watch tokens, any `token=` query value and, in websockets' lines, the
first segment of request paths and URLs (where a token, right or wrong, is carried) become
`<token>`; a traceback is redacted too. Filters sit on loggers, not handlers, so whatever handlers
the user configured get clean records.
"""

from __future__ import annotations

import logging
import re
from collections.abc import Iterable

from floatgs.ui.security import redacted_path

# websockets.client: `floatgs bench --ui` and the soak run their clients in the station's process
SERVER_LOGGERS = ("floatgs", "floatgs.ui", "floatgs.link", "websockets", "websockets.server", "websockets.client")
HIDDEN = "<token>"
_QUERY_TOKEN = re.compile(r"(?i)(\btoken=)[^&\s#'\"]*")
_URL_FIRST_SEGMENT = re.compile(r"(?i)\b((?:https?|wss?)://[^/\s'\"]+/)[^/\s?#'\"]+")


class TokenRedaction(logging.Filter):
    """Replaces `tokens` (and token-shaped parts of requests) in every record it filters."""

    def __init__(self, tokens: Iterable[str]) -> None:
        super().__init__()
        self.tokens = tuple(t for t in tokens if t)

    def redact(self, text: str) -> str:
        for token in self.tokens:
            text = text.replace(token, HIDDEN)
        text = _QUERY_TOKEN.sub(r"\1" + HIDDEN, text)
        return _URL_FIRST_SEGMENT.sub(r"\1" + HIDDEN, text)

    def filter(self, record: logging.LogRecord) -> bool:
        if record.name.startswith("websockets") and isinstance(record.args, tuple):
            # "< GET %s HTTP/1.1", "> Location: %s": a wrong token is no known token, but it is a path
            record.args = tuple(redacted_path(a) if isinstance(a, str) and a.startswith("/") else a
                                for a in record.args)
        record.msg, record.args = self.redact(record.getMessage()), None
        if record.exc_info and not record.exc_text:
            record.exc_text = logging.Formatter().formatException(record.exc_info)
        if record.exc_text:
            record.exc_text = self.redact(record.exc_text)
        return True


def install(tokens: Iterable[str]) -> TokenRedaction:
    """Redact `tokens` from the server's loggers until `uninstall`."""
    redaction = TokenRedaction(tokens)
    for name in SERVER_LOGGERS:
        logging.getLogger(name).addFilter(redaction)
    return redaction


def uninstall(redaction: TokenRedaction) -> None:
    for name in SERVER_LOGGERS:
        logging.getLogger(name).removeFilter(redaction)
