"""Untrusted text is escaped before it reaches markdown or HTML."""

from floatgs.ui.text import plain


def test_html_is_inert():
    text = plain('<iframe srcdoc="<script>alert(1)</script>">')
    assert "<" not in text and ">" not in text and '"' not in text
    assert "&lt;iframe" in text


def test_markdown_syntax_is_inert():
    text = plain("![x](http://evil.example/a.png) **bold** [link](javascript:alert(1))")
    assert "![" not in text and "](" not in text and "**" not in text


def test_controls_dropped_and_length_bounded():
    assert plain("a\x00b\x1b[31mc") == "ab\\[31mc"
    assert len(plain("x" * 10_000, max_chars=50)) == 50
