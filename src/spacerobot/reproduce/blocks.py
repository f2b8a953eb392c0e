"""The report's building blocks and their two renderings: Markdown (``report.md``) and a
self-contained HTML page (``report.html``, every figure embedded as base64, the animation too).
"""

from __future__ import annotations

import base64
import dataclasses
import html
from collections.abc import Sequence
from pathlib import Path
from typing import Any

__all__ = ["Block", "ci", "fmt", "render_html", "render_markdown", "table"]


@dataclasses.dataclass(frozen=True)
class Block:
    """One element of the report.

    Attributes
    ----------
    kind : {"h2", "h3", "p", "table", "figure", "pre"}
    text : str
        Heading, paragraph or preformatted text, or the figure caption.
    headers : tuple of str
        Table headers.
    rows : tuple of tuple of str
        Table cells, already formatted.
    path : str
        Figure path relative to the report.
    wide : bool
        A figure shown at the page's width (the claim panels).
    """

    kind: str
    text: str = ""
    headers: tuple[str, ...] = ()
    rows: tuple[tuple[str, ...], ...] = ()
    path: str = ""
    wide: bool = False


def fmt(v: Any) -> str:
    """A value for a table cell: None as "n/a", floats to 4 significant digits."""
    if v is None:
        return "n/a"
    if isinstance(v, bool):
        return "yes" if v else "no"
    if isinstance(v, float):
        return f"{v:.4g}"
    if isinstance(v, list | tuple):
        return ", ".join(fmt(x) for x in v)
    if isinstance(v, dict):
        return "; ".join(f"{k}: {fmt(x)}" for k, x in v.items())
    return str(v)


def table(headers: Sequence[str], rows: Sequence[Sequence[Any]]) -> Block:
    return Block(
        "table", headers=tuple(headers), rows=tuple(tuple(fmt(c) for c in r) for r in rows)
    )


def ci(estimate: Any, ci: Sequence[Any], scale: float = 1.0) -> str:
    if estimate is None:
        return "n/a"
    lo, hi = ci
    if lo is None or hi is None or lo == hi:
        return f"{scale * estimate:.3g}"
    return f"{scale * estimate:.3g} [{scale * lo:.3g}, {scale * hi:.3g}]"


def _md_cell(x: str) -> str:
    return x.replace("|", "\\|").replace("\n", " ")


def render_markdown(blocks: Sequence[Block]) -> str:
    """The blocks as GitHub-flavoured Markdown (figures linked by relative path)."""
    out: list[str] = []
    for b in blocks:
        if b.kind in ("h2", "h3"):
            out.append(("## " if b.kind == "h2" else "### ") + b.text)
        elif b.kind == "p":
            out.append(b.text)
        elif b.kind == "pre":
            out.append("```\n" + b.text + "\n```")
        elif b.kind == "figure":
            out.append(f"![{b.text}]({b.path})\n\n*{b.text}*")
        elif b.kind == "table":
            lines = [
                "| " + " | ".join(map(_md_cell, b.headers)) + " |",
                "|" + "---|" * len(b.headers),
            ]
            lines += ["| " + " | ".join(map(_md_cell, r)) + " |" for r in b.rows]
            out.append("\n".join(lines))
    return "\n\n".join(out) + "\n"


_CSS = """
body { font-family: sans-serif; max-width: 70em; margin: 2em auto; padding: 0 1em; color: #222; }
table { border-collapse: collapse; margin: 0.8em 0; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #eee; }
figure { display: inline-block; margin: 0.5em; vertical-align: top; max-width: 32em; }
figure img { max-width: 100%; }
figure.wide { display: block; max-width: 100%; margin: 0.5em 0; }
figcaption { font-size: 0.85em; }
"""


def _data_uri(path: Path) -> str:
    mime = "image/gif" if path.suffix == ".gif" else "image/png"
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def render_html(blocks: Sequence[Block], root: Path) -> str:
    """The blocks as one self-contained HTML page (figures read from ``root`` and embedded)."""
    e = html.escape
    out = [
        "<!DOCTYPE html>",
        '<html lang="en"><head><meta charset="utf-8">',
        "<title>spacerobot: reproduction of Zhang et al. (2015)</title>",
        f"<style>{_CSS}</style></head><body>",
    ]
    for b in blocks:
        if b.kind in ("h2", "h3"):
            out.append(f"<{b.kind}>{e(b.text)}</{b.kind}>")
        elif b.kind == "p":
            out.append(f"<p>{e(b.text)}</p>")
        elif b.kind == "pre":
            out.append(f"<pre>{e(b.text)}</pre>")
        elif b.kind == "figure":
            cls = ' class="wide"' if b.wide else ""
            out.append(
                f'<figure{cls}><img src="{_data_uri(root / b.path)}" alt="{e(b.text)}">'
                f"<figcaption>{e(b.text)} ({e(b.path)})</figcaption></figure>"
            )
        elif b.kind == "table":
            head = "".join(f"<th>{e(h)}</th>" for h in b.headers)
            body = "".join(
                "<tr>" + "".join(f"<td>{e(c)}</td>" for c in r) + "</tr>" for r in b.rows
            )
            out.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
    out.append("</body></html>")
    return "\n".join(out) + "\n"
