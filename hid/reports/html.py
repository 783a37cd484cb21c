"""Render a :class:`~hid.reports.document.Document` as one self-contained HTML page.

Figures are inline base64 PNGs, the style sheet is inline, and there are no scripts,
external fonts or links to fetch: the file opens offline, in any browser, and prints
(a print style sheet keeps figures and tables whole and drops the contents list).
Every piece of text is escaped with :func:`html.escape`.
"""

from __future__ import annotations

import html

from hid.reports.document import Document, FigureBlock, Heading, Paragraph, Section, Table
from hid.reports.png import DISPLAY_DPI, png_data_uri

CSS = """
:root { color-scheme: light; }
body { font-family: -apple-system, 'Segoe UI', 'DejaVu Sans', Helvetica, Arial, sans-serif;
  color: #1b1b1b; background: #ffffff; margin: 0; line-height: 1.45; font-size: 15px; }
main { max-width: 1060px; margin: 0 auto; padding: 24px 28px 60px; }
h1 { font-size: 26px; margin: 8px 0 4px; }
h2 { font-size: 21px; margin: 36px 0 10px; padding-bottom: 4px; border-bottom: 2px solid #1f5fa8; }
h3 { font-size: 16px; margin: 22px 0 8px; }
dl.facts { display: grid; grid-template-columns: max-content 1fr; gap: 2px 14px;
  font-size: 13px; color: #444; margin: 8px 0 16px; }
dl.facts dt { font-weight: 600; } dl.facts dd { margin: 0; overflow-wrap: anywhere; }
nav.toc { font-size: 14px; background: #f4f6f9; padding: 8px 16px; border-radius: 6px; }
nav.toc ol { margin: 4px 0; padding-left: 20px; }
p { margin: 6px 0; }
p.note { color: #333; background: #eef3fa; border-left: 4px solid #1f5fa8; padding: 6px 10px; }
p.warning { background: #fff4e5; border-left: 4px solid #d9480f; padding: 6px 10px; }
p.ok { background: #ebfbee; border-left: 4px solid #2b8a3e; padding: 6px 10px; }
p.skipped { background: #f1f3f5; border-left: 4px solid #868e96; padding: 6px 10px;
  font-style: italic; }
p.warning::before { content: "Warning: "; font-weight: 700; }
p.skipped::before { content: "Not shown: "; font-weight: 700; font-style: normal; }
table { border-collapse: collapse; margin: 8px 0 4px; font-size: 13px; }
th, td { border: 1px solid #ccd3dc; padding: 3px 8px; vertical-align: top; }
th { background: #eef1f5; text-align: left; }
td.nw { white-space: nowrap; }
td.r { text-align: right; font-variant-numeric: tabular-nums; white-space: nowrap; }
div.tablewrap { overflow-x: auto; }
p.caption { margin: 12px 0 0; }
p.caption, figcaption { font-size: 13px; color: #444; text-align: left; padding: 4px 0; }
figure { margin: 14px 0 18px; }
figure img { display: block; max-width: 100%; height: auto; border: 1px solid #e3e6ea; }
@page { size: A4; margin: 14mm 12mm; }
@media print {
  body { font-size: 11pt; } main { max-width: none; padding: 0; }
  nav.toc { display: none; }
  figure, table, p.warning { break-inside: avoid; page-break-inside: avoid; }
  main > section ~ section { break-before: page; page-break-before: always; }
  div.tablewrap { overflow: visible; } table { font-size: 9pt; }
  h2, h3, p.caption { break-after: avoid; page-break-after: avoid; }
  figure img { max-height: 245mm; width: auto; max-width: 100%; border: none; }
}
"""


#: cells this short never wrap (units such as "N s/m" stay on one line)
NOWRAP_CHARS = 12


def esc(text: object) -> str:
    """Escape text for HTML element content and attribute values."""
    return html.escape(str(text), quote=True)


def render_html(doc: Document) -> str:
    """The whole page as a string."""
    parts = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             '<meta name="viewport" content="width=device-width, initial-scale=1">',
             f"<title>{esc(doc.title)}</title>", f"<style>{CSS}</style>", "</head>",
             "<body>", "<main>", f"<h1>{esc(doc.title)}</h1>"]
    if doc.facts:
        parts.append('<dl class="facts">')
        parts += [f"<dt>{esc(k)}</dt><dd>{esc(v)}</dd>" for k, v in doc.facts]
        parts.append("</dl>")
    if len(doc.sections) > 1:
        parts.append('<nav class="toc"><strong>Contents</strong><ol>')
        parts += [f'<li><a href="#s{i}">{esc(s.title)}</a></li>'
                  for i, s in enumerate(doc.sections, 1)]
        parts.append("</ol></nav>")
    counter = [0]
    for i, sec in enumerate(doc.sections, 1):
        parts.append(_section(sec, i, counter))
    parts += ["</main>", "</body>", "</html>"]
    return "\n".join(parts) + "\n"


def _section(sec: Section, number: int, counter: list[int]) -> str:
    out = [f'<section id="s{number}">', f"<h2>{number}. {esc(sec.title)}</h2>"]
    for block in sec.blocks:
        if isinstance(block, Heading):
            out.append(f"<h3>{esc(block.text)}</h3>")
        elif isinstance(block, Paragraph):
            cls = "" if block.kind == "text" else f' class="{block.kind}"'
            out.append(f"<p{cls}>{esc(block.text)}</p>")
        elif isinstance(block, Table):
            out.append(_table(block))
        elif isinstance(block, FigureBlock):
            counter[0] += 1
            out.append(_figure(block, counter[0]))
    out.append("</section>")
    return "\n".join(out)


def _table(t: Table) -> str:
    out = [f'<p class="caption">{esc(t.caption)}</p>'] if t.caption else []
    out.append('<div class="tablewrap"><table>')
    out.append("<thead><tr>" + "".join(f"<th>{esc(h)}</th>" for h in t.header)
               + "</tr></thead><tbody>")
    for row in t.rows:
        cells = [f'<td class="r">{esc(c)}</td>' if t.alignment(j) == "r" else
                 f'<td class="nw">{esc(c)}</td>' if len(c) <= NOWRAP_CHARS else f"<td>{esc(c)}</td>"
                 for j, c in enumerate(row)]
        out.append("<tr>" + "".join(cells) + "</tr>")
    out.append("</tbody></table></div>")
    return "\n".join(out)


def _figure(f: FigureBlock, number: int) -> str:
    uri = png_data_uri(f)
    width, height = (int(round(v * DISPLAY_DPI)) for v in f.figure.get_size_inches())
    alt = esc(f.caption or f"Figure {number}")
    return (f'<figure><img src="{uri}" alt="{alt}" width="{width}" height="{height}">'
            f"<figcaption><strong>Figure {number}.</strong> {esc(f.caption)}</figcaption>"
            "</figure>")
