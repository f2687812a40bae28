"""A block's README.md as the FMU's `documentation/index.html` (FMI 2.0, section 2.4: the
documentation's entry point), so that a tool showing an FMU's documentation shows it.

The READMEs use a small part of Markdown, and this converts that part: ATX headings, paragraphs,
fenced code blocks, pipe tables, ordered and unordered lists (one level), block quotes,
`code`, **bold**, *emphasis* and [links](url). Everything is HTML-escaped first; underscores
are never emphasis (variable names such as x_e are full of them). The same README gives the
same bytes, so the FMUs stay reproducible.
"""
import html
import re
from typing import NamedTuple

_INLINE = re.compile(r"`([^`]+)`|\*\*(.+?)\*\*|\*(\S(?:.*?\S)?)\*|\[([^\]]+)\]\(([^)\s]+)\)")
_HEADING = re.compile(r"(#{1,6})\s+(.*?)\s*#*\s*$")
_ORDERED = re.compile(r"\d+[.)]\s+")
_TABLE_RULE = re.compile(r"\|?\s*:?-{3,}:?\s*(\|\s*:?-{3,}:?\s*)*\|?")


def inline(text: str) -> str:
    """Inline Markdown of one line or paragraph as HTML (escaped)."""
    out, position = [], 0
    for match in _INLINE.finditer(text):
        out.append(html.escape(text[position:match.start()], quote=False))
        code, bold, emphasis, label, url = match.groups()
        if code is not None:
            out.append(f"<code>{html.escape(code, quote=False)}</code>")
        elif bold is not None:
            out.append(f"<strong>{inline(bold)}</strong>")
        elif emphasis is not None:
            out.append(f"<em>{inline(emphasis)}</em>")
        else:
            out.append(f'<a href="{html.escape(url)}">{inline(label)}</a>')
        position = match.end()
    out.append(html.escape(text[position:], quote=False))
    return "".join(out)


def _cells(line: str) -> list[str]:
    line = line.strip()
    line = line[1:] if line.startswith("|") else line
    line = line[:-1] if line.endswith("|") and not line.endswith("\\|") else line
    return [cell.strip().replace("\\|", "|") for cell in re.split(r"(?<!\\)\|", line)]


class _Block(NamedTuple):
    html: str
    end: int   # the index of the first line after the block


def _fence(lines: list[str], start: int) -> _Block:
    language = lines[start].strip()[3:].strip()
    end = start + 1
    while end < len(lines) and not lines[end].strip().startswith("```"):
        end += 1
    code = html.escape("\n".join(lines[start + 1:end]), quote=False)
    attribute = f' class="language-{html.escape(language)}"' if language else ""
    return _Block(f"<pre><code{attribute}>{code}</code></pre>", end + 1)


def _table(lines: list[str], start: int) -> _Block:
    head = "".join(f"<th>{inline(c)}</th>" for c in _cells(lines[start]))
    end, rows = start + 2, []
    while end < len(lines) and lines[end].strip().startswith("|"):
        rows.append("<tr>" + "".join(f"<td>{inline(c)}</td>" for c in _cells(lines[end]))
                    + "</tr>")
        end += 1
    return _Block(f"<table>\n<thead><tr>{head}</tr></thead>\n<tbody>\n" + "\n".join(rows)
                  + "\n</tbody>\n</table>", end)


def _list(lines: list[str], start: int) -> _Block:
    ordered = bool(_ORDERED.match(lines[start].lstrip()))
    marker = _ORDERED if ordered else re.compile(r"[-*+]\s+")
    items, end = [], start
    while end < len(lines) and lines[end].strip():
        stripped = lines[end].lstrip()
        found = marker.match(stripped)
        if found and len(lines[end]) - len(stripped) < 2:
            items.append(stripped[found.end():])
        elif items:   # a continuation line of the item
            items[-1] += " " + stripped
        end += 1
    tag = "ol" if ordered else "ul"
    body = "\n".join(f"<li>{inline(item)}</li>" for item in items)
    return _Block(f"<{tag}>\n{body}\n</{tag}>", end)


def _starts_block(line: str) -> bool:
    stripped = line.strip()
    return (not stripped or stripped.startswith(("```", "#", "|", ">"))
            or bool(re.match(r"[-*+]\s+", stripped)) or bool(_ORDERED.match(stripped)))


def _block(lines: list[str], start: int) -> _Block:
    line = lines[start]
    stripped = line.strip()
    if stripped.startswith("```"):
        return _fence(lines, start)
    heading = _HEADING.match(stripped)
    if heading:
        level = len(heading.group(1))
        return _Block(f"<h{level}>{inline(heading.group(2))}</h{level}>", start + 1)
    if stripped.startswith("|") and start + 1 < len(lines) \
            and _TABLE_RULE.fullmatch(lines[start + 1].strip()):
        return _table(lines, start)
    if re.match(r"[-*+]\s+", stripped) or _ORDERED.match(stripped):
        return _list(lines, start)
    end = start + 1
    while end < len(lines) and not _starts_block(lines[end]):
        end += 1
    text = " ".join(l.strip() for l in lines[start:end])
    if stripped.startswith(">"):
        quoted = " ".join(l.strip().lstrip(">").strip() for l in lines[start:end])
        return _Block(f"<blockquote><p>{inline(quoted)}</p></blockquote>", end)
    return _Block(f"<p>{inline(text)}</p>", end)


def to_html(markdown: str, title: str) -> str:
    """A whole page: `markdown` converted, under `title`."""
    lines = markdown.splitlines()
    parts, index = [], 0
    while index < len(lines):
        if not lines[index].strip():
            index += 1
            continue
        block = _block(lines, index)
        parts.append(block.html)
        index = block.end
    return (f'<!DOCTYPE html>\n<html lang="en"><head><meta charset="utf-8">'
            f"<title>{html.escape(title)}</title>\n<style>{_STYLE}</style></head><body>\n"
            + "\n".join(parts) + "\n</body></html>\n")


_STYLE = ("body { font-family: sans-serif; max-width: 60em; margin: 2em auto; } "
          "table { border-collapse: collapse; } th, td { border: 1px solid #ccc; "
          "padding: 2px 6px; } pre { background: #f4f4f4; padding: 6px; overflow-x: auto; }")
