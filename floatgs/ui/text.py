"""Untrusted text made safe for the web UI.

viser renders markdown widgets with raw HTML enabled, so any text that did not come from this
program — STATUSTEXT, vehicle and parameter names, connection strings, file names, error messages —
must pass through `plain` before it is put into markdown. HTML metacharacters become entities (the
browser shows them as text, nothing is parsed as a tag) and markdown punctuation is backslash-escaped
(no link, image, emphasis or table can be formed); control characters are dropped.

Notification titles and bodies are shown as text by viser's client (never parsed as HTML or
markdown), so they take `inert`: the same length bound and control-character drop, no escaping
(a backslash would be shown).
"""

from __future__ import annotations

_HTML = {"&": "&amp;", "<": "&lt;", ">": "&gt;", '"': "&quot;", "'": "&#39;"}
_MARKDOWN = set("\\`*_{}[]()#+-.!|~=:$^")


def plain(text: object, max_chars: int = 2000) -> str:
    """`text` as inert markdown: shown literally, never interpreted as HTML or markdown syntax."""
    out: list[str] = []
    for ch in inert(text, max_chars):
        if ch in _HTML:
            out.append(_HTML[ch])
        elif ch in _MARKDOWN:
            out.append("\\" + ch)
        else:
            out.append(ch)
    return "".join(out)


def inert(text: object, max_chars: int = 2000) -> str:
    """`text` for a plain-text place (a notification): at most `max_chars`, tabs and newlines as
    spaces, other control characters dropped."""
    out: list[str] = []
    for ch in str(text)[:max_chars]:
        if ch == "\n" or ch == "\t":
            out.append(" ")
        elif ch.isprintable():
            out.append(ch)
    return "".join(out)
