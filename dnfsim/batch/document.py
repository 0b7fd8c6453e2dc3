"""A report as a list of blocks (headings, paragraphs, tables, figures), written as Markdown
(``report.md``, figures linked) and as one self-contained HTML file (``report.html``:
styles inline, figures embedded as base64 PNG, no external reference).

Text is plain except for ```code``` spans, which both renderings show as code.
"""

from __future__ import annotations

import base64
import html
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

_CODE = re.compile(r"`([^`]+)`")
_STYLE = """
body { font-family: system-ui, sans-serif; max-width: 75em; margin: 2em auto; padding: 0 1em;
       color: #222; line-height: 1.4; }
table { border-collapse: collapse; margin: 0.5em 0 1.2em; font-size: 0.9em; }
th, td { border: 1px solid #ccc; padding: 0.2em 0.5em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
code { background: #f4f4f4; padding: 0 0.2em; }
figure { margin: 1em 0; } img { max-width: 100%; }
figcaption { font-size: 0.9em; color: #555; }
"""


@dataclass
class Document:
    """The blocks of a report, in order."""

    title: str
    blocks: list[tuple[str, Any]] = field(default_factory=list)

    def heading(self, text: str, level: int = 2) -> None:
        self.blocks.append(("heading", (level, text)))

    def paragraph(self, text: str) -> None:
        if text:
            self.blocks.append(("paragraph", text))

    def table(self, header: list[str], rows: list[list[Any]]) -> None:
        self.blocks.append(("table", (header, [[str(c) for c in row] for row in rows])))

    def figure(self, path: Path, caption: str) -> None:
        """A PNG under the report's folder, with its caption."""
        self.blocks.append(("figure", (path, caption)))

    def markdown(self, folder: Path) -> str:
        """The report as Markdown; figures linked relative to ``folder``."""
        lines = [f"# {self.title}", ""]
        for kind, data in self.blocks:
            if kind == "heading":
                lines += ["#" * data[0] + " " + data[1], ""]
            elif kind == "paragraph":
                lines += [data, ""]
            elif kind == "table":
                header, rows = data
                lines += [
                    "| " + " | ".join(_md_cell(c) for c in header) + " |",
                    "|" + "---|" * len(header),
                ]
                lines += ["| " + " | ".join(_md_cell(c) for c in row) + " |" for row in rows]
                lines.append("")
            else:
                path, caption = data
                rel = path.relative_to(folder).as_posix()
                lines += [f"![{path.stem}]({rel})", "", f"*{caption}*", ""]
        return "\n".join(lines)

    def html(self) -> str:
        """The report as one HTML file with its figures embedded."""
        parts = [
            "<!DOCTYPE html>",
            '<html lang="en"><head><meta charset="utf-8">',
            f"<title>{html.escape(self.title)}</title>",
            f"<style>{_STYLE}</style></head><body>",
            f"<h1>{_inline(self.title)}</h1>",
        ]
        for kind, data in self.blocks:
            if kind == "heading":
                level = min(6, data[0])
                parts.append(f"<h{level}>{_inline(data[1])}</h{level}>")
            elif kind == "paragraph":
                parts.append(f"<p>{_inline(data)}</p>")
            elif kind == "table":
                header, rows = data
                head = "".join(f"<th>{_inline(c)}</th>" for c in header)
                body = "".join(
                    "<tr>" + "".join(f"<td>{_inline(c)}</td>" for c in row) + "</tr>"
                    for row in rows
                )
                parts.append(f"<table><thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")
            else:
                path, caption = data
                data64 = base64.b64encode(path.read_bytes()).decode("ascii")
                parts.append(
                    f'<figure><img alt="{html.escape(path.stem)}" '
                    f'src="data:image/png;base64,{data64}">'
                    f"<figcaption>{_inline(caption)}</figcaption></figure>"
                )
        parts.append("</body></html>")
        return "\n".join(parts) + "\n"


def _md_cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _inline(text: str) -> str:
    """Escaped text with ```code``` spans as ``<code>``."""
    out, last = [], 0
    for m in _CODE.finditer(text):
        out += [html.escape(text[last : m.start()]), f"<code>{html.escape(m.group(1))}</code>"]
        last = m.end()
    out.append(html.escape(text[last:]))
    return "".join(out)
