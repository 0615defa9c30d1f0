"""Markdown blocks for the report's sections, and the one renderer of that Markdown to HTML.

Sections write Markdown with the helpers below; ``report.html`` is that same Markdown
rendered by markdown-it-py (CommonMark plus pipe tables, raw HTML escaped), so the two
files cannot say different things.
"""

from __future__ import annotations

import html
import math
from collections.abc import Iterable, Sequence

from markdown_it import MarkdownIt

_STYLE = (
    "body{font-family:sans-serif;max-width:1100px;margin:2em auto;padding:0 1em;line-height:1.4}"
    "table{border-collapse:collapse;margin:0.5em 0 1em}td,th{border:1px solid #bbb;padding:2px 6px;"
    "font-size:13px;text-align:right}th{background:#eee}img{max-width:100%}pre{background:#f4f4f4;padding:0.5em}"
)


def join(*blocks: str) -> str:
    """Blocks (paragraphs, tables, images, code) separated by blank lines."""
    return "\n\n".join(block.strip("\n") for block in blocks if block) + "\n"


_ACTIVE = str.maketrans({c: "\\" + c for c in "\\`*_[]<>!|#&"})


def text(value: str) -> str:
    """Text from outside (a file name, say) escaped so that it shows as written, not as Markdown."""
    return value.translate(_ACTIVE)


def cell(value) -> str:
    """Table cell text: floats to 4 decimals or 3 significant digits, non-finite as '-'."""
    if isinstance(value, float):
        if value == 0.0:
            return "0"
        if not math.isfinite(value):
            return "-"
        return f"{value:.3g}" if abs(value) < 1e-3 or abs(value) >= 1e4 else f"{value:.4f}".rstrip("0").rstrip(".")
    return str(value)


def _table_text(value) -> str:
    return cell(value).replace("|", "\\|").replace("\n", " ")


def table(header: Sequence[str], rows: Iterable[Sequence]) -> str:
    """A pipe table; cells go through :func:`cell`."""
    lines = ["| " + " | ".join(_table_text(h) for h in header) + " |", "|" + "---|" * len(header)]
    lines.extend("| " + " | ".join(_table_text(c) for c in row) + " |" for row in rows)
    return "\n".join(lines)


def image(path: str, caption: str) -> str:
    """A figure: the image (``path`` relative to the report folder) and its caption below."""
    return f"![{caption}]({path})\n\n*{caption}*"


def code(text: str) -> str:
    """A fenced code block, shown verbatim."""
    fence = "```"
    while fence in text:
        fence += "`"
    return f"{fence}\n{text.rstrip()}\n{fence}"


def to_html(markdown: str, title: str) -> str:
    """The Markdown as a standalone HTML page (markdown-it-py; raw HTML in the text is escaped)."""
    body = MarkdownIt("commonmark", {"html": False}).enable("table").render(markdown)
    return (
        "<!DOCTYPE html>\n<html><head><meta charset='utf-8'>\n"
        f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style></head><body>\n"
        f"{body}</body></html>\n"
    )
