"""The PDF standard fonts the report is set in: metrics, encoding, and text as font runs.

Helvetica, Helvetica-Bold, Courier, Courier-Bold and Symbol are among the 14 fonts every
PDF reader has, so nothing is embedded. Their glyph widths come from Adobe's metric (AFM)
files that matplotlib ships (``mpl-data/fonts/pdfcorefonts``), glyph names are mapped to
Unicode by the Adobe Glyph List (:mod:`fontTools.agl`; fontTools is a matplotlib
dependency).

The text fonts are used in WinAnsiEncoding (cp1252: Latin-1 with – — … € ‘ ’ “ ” •); a
character that encoding lacks, such as the Greek letters and the mathematical signs of the
reports (ζ ω σ τ χ Ω ≤ ≥ ∞ − ≈), is set in Symbol, whose font object carries a
/ToUnicode map so that the text copies and searches as written. Anything neither font
has is transliterated (its compatibility decomposition without accents: ﬁ -> fi, ñ -> n)
or, failing that, shown as '?'.
"""

from __future__ import annotations

import unicodedata
from functools import cache, lru_cache
from pathlib import Path

#: resource name -> base font
FONTS = {"F1": "Helvetica", "F2": "Helvetica-Bold", "F3": "Courier", "F4": "Courier-Bold",
         "F5": "Symbol"}
#: the report's styles -> resource name
STYLES = {"regular": "F1", "bold": "F2", "mono": "F3", "mono-bold": "F4"}
SYMBOL = "F5"
#: Symbol's Greek letters that the glyph list maps to a look-alike (µ micro, Ω ohm, ∆)
GREEK = {"mu": "\u03bc", "Omega": "\u03a9", "Delta": "\u0394"}
#: WinAnsi characters drawn with another glyph (no-break space, soft hyphen)
ALIASES = {"\xa0": "space", "\xad": "hyphen"}

Run = tuple[str, bytes, int]   # font resource, encoded bytes, width in 1/1000 em


def _afm(name: str) -> dict[str, tuple[int, int]]:
    """Glyph name -> (code in the font's own encoding or -1, advance width) from an AFM."""
    import matplotlib

    path = Path(matplotlib.get_data_path(), "fonts", "pdfcorefonts", f"{name}.afm")
    out = {}
    for line in path.read_text(encoding="latin-1").splitlines():
        if line.startswith("C "):
            fields = dict(f.strip().split(" ", 1) for f in line.split(";") if f.strip())
            out[fields["N"]] = (int(fields["C"]), round(float(fields["WX"])))
    return out


@cache
def font_table(key: str) -> tuple[dict[str, int], dict[str, int]]:
    """(character -> byte code, character -> width in 1/1000 em) of font resource ``key``."""
    from fontTools import agl

    glyphs = _afm(FONTS[key])
    codes: dict[str, int] = {}
    widths: dict[str, int] = {}
    if key == SYMBOL:
        for name, (code, wx) in glyphs.items():
            ch = GREEK.get(name) or agl.toUnicode(name)
            if 0 <= code < 256 and len(ch) == 1 and ch not in codes:
                codes[ch], widths[ch] = code, wx
        return codes, widths
    for name, (_, wx) in glyphs.items():
        ch = agl.toUnicode(name)
        try:
            code = ch.encode("cp1252")
        except UnicodeEncodeError:
            continue
        if len(code) == 1 and code[0] >= 32:
            codes[ch], widths[ch] = code[0], wx
    for ch, name in ALIASES.items():
        codes[ch], widths[ch] = ord(ch), glyphs[name][1]
    return codes, widths


def to_unicode(key: str) -> dict[int, str]:
    """Byte code -> character of a font (for its /ToUnicode map)."""
    codes, _ = font_table(key)
    return {code: ch for ch, code in codes.items()}


@lru_cache(maxsize=4096)
def _glyph(ch: str, font: str) -> tuple[str, bytes, int]:
    """(font resource, codes, width) that set character ``ch`` in text font ``font``."""
    for key in (font, SYMBOL):
        codes, widths = font_table(key)
        if ch in codes:
            return key, bytes([codes[ch]]), widths[ch]
    codes, widths = font_table(font)
    if ch.isspace():
        plain = " "
    else:
        plain = "".join(c for c in unicodedata.normalize("NFKD", ch) if c in codes) or "?"
    return font, bytes(codes[c] for c in plain), sum(widths[c] for c in plain)


def runs(text: str, style: str = "regular") -> list[Run]:
    """``text`` as runs of one font each, encoded, with their widths."""
    font = STYLES[style]
    out: list[Run] = []
    key, buf, width = font, bytearray(), 0
    for ch in text:
        k, code, w = _glyph(ch, font)
        if k != key and buf:
            out.append((key, bytes(buf), width))
            buf, width = bytearray(), 0
        key = k
        buf += code
        width += w
    if buf:
        out.append((key, bytes(buf), width))
    return out


def text_width(text: str, size: float, style: str = "regular") -> float:
    """Width of ``text`` in points at ``size`` points."""
    font = STYLES[style]
    return sum(_glyph(ch, font)[2] for ch in text) * size / 1000
