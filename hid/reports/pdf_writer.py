"""A small PDF writer: pages of text in the standard fonts and PNG images, nothing else.

It writes PDF 1.4 objects directly: one shared resource dictionary (the five fonts of
:mod:`hid.reports.pdf_fonts`, not embedded, and every image), a compressed content stream
per page, the document information (title, creator, producer, creation date) and the
cross-reference table. Coordinates are points from the top-left corner of the page.

A PNG is placed without decoding when it can be: the compressed scanlines of an 8-bit,
non-interlaced RGB or grey PNG are exactly what a PDF image with ``/FlateDecode`` and
``/Predictor 15`` holds, so its IDAT chunks are copied as they are. Other PNGs (with an
alpha channel, a palette, 16 bits, interlaced) are decoded by Pillow and written as 8-bit
RGB scanlines, with their alpha as a soft mask unless every pixel is opaque.
"""

from __future__ import annotations

import hashlib
import io
import os
import struct
import zlib
from datetime import UTC, datetime

import numpy as np

from hid.reports.pdf_fonts import FONTS, SYMBOL, runs, to_unicode

PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"
#: zlib level of the images that must be re-encoded (on the demo's 28 plots level 1 is 3
#: times faster than 6, for 14 % more bytes)
REENCODE_LEVEL = 1


def _name_string(text: str) -> bytes:
    """A PDF text string: literal when ASCII, else UTF-16BE with a byte-order mark."""
    if text.isascii():
        return b"(" + _escape(text.encode("ascii")) + b")"
    return b"<feff" + text.encode("utf-16-be").hex().encode("ascii") + b">"


def _escape(raw: bytes) -> bytes:
    return (raw.replace(b"\\", b"\\\\").replace(b"(", b"\\(").replace(b")", b"\\)")
            .replace(b"\r", b"\\r").replace(b"\n", b"\\n"))


def _colour(hex_colour: str) -> bytes:
    h = hex_colour.lstrip("#")
    r, g, b = (int(h[i:i + 2], 16) / 255 for i in (0, 2, 4))
    return f"{r:.3f} {g:.3f} {b:.3f} rg".encode("ascii")


def _png_chunks(png: bytes) -> tuple[tuple[int, ...], bytes]:
    """(width, height, bit depth, colour type, interlace) and the joined IDAT data."""
    if not png.startswith(PNG_SIGNATURE):
        raise ValueError("not a PNG image")
    pos, idat, header = 8, [], None
    while pos + 8 <= len(png):
        length, kind = struct.unpack(">I4s", png[pos:pos + 8])
        data = png[pos + 8:pos + 8 + length]
        if kind == b"IHDR":
            w, h, depth, colour, _, _, interlace = struct.unpack(">IIBBBBB", data)
            header = (w, h, depth, colour, interlace)
        elif kind == b"IDAT":
            idat.append(data)
        elif kind == b"IEND":
            break
        pos += 12 + length
    if header is None or not idat:
        raise ValueError("a PNG without IHDR or IDAT")
    return header, b"".join(idat)


def _direct(png: bytes) -> tuple[int, int, int, bytes] | None:
    """(width, height, colours, compressed scanlines) when the PNG can be copied as is."""
    (w, h, depth, colour, interlace), data = _png_chunks(png)
    if depth == 8 and interlace == 0 and colour in (0, 2):
        return w, h, 3 if colour == 2 else 1, data
    return None


def _decoded(png: bytes) -> tuple[np.ndarray, np.ndarray | None]:
    """``png``'s colours as 8-bit RGB and its alpha (None when every pixel is opaque), by
    Pillow."""
    from PIL import Image

    with Image.open(io.BytesIO(png)) as im:
        im.load()
        if im.mode in ("RGBA", "LA", "PA") or "transparency" in im.info:
            rgba = np.asarray(im.convert("RGBA"))
            alpha = rgba[..., 3]
            return rgba[..., :3], (None if alpha.min() == 255 else alpha)
        return np.asarray(im.convert("RGB")), None


def _scanlines(px: np.ndarray) -> tuple[int, int, int, bytes]:
    """(width, height, colours, data) of 8-bit samples of shape (rows, columns[, colours]):
    PNG 'Up'-filtered scanlines (one numpy subtraction), compressed."""
    h, w = px.shape[:2]
    colours = px.shape[2] if px.ndim == 3 else 1
    d = np.ascontiguousarray(px, dtype=np.uint8).reshape(h, w * colours)
    rows = np.empty((h, w * colours + 1), dtype=np.uint8)
    rows[:, 0] = 2
    rows[0, 1:] = d[0]
    np.subtract(d[1:], d[:-1], out=rows[1:, 1:])
    return w, h, colours, zlib.compress(rows.tobytes(), REENCODE_LEVEL)


class PdfFile:
    """A PDF being built in memory; :meth:`write` writes it out in one go."""

    def __init__(self, width: float, height: float) -> None:
        self.width, self.height = width, height
        self.objects: list[bytes | None] = [None, None, None]   # catalog, pages, resources
        self.pages: list[int] = []
        self.images: dict[str, int] = {}
        self.fonts = {key: self._font(key) for key in FONTS}

    def add(self, body: bytes) -> int:
        """Store an object; its number."""
        self.objects.append(body)
        return len(self.objects)

    def stream(self, entries: bytes, data: bytes) -> int:
        return self.add(b"<< " + entries + b" /Length %d >>\nstream\n" % len(data) + data
                        + b"\nendstream")

    def _font(self, key: str) -> int:
        base = FONTS[key].encode("ascii")
        if key != SYMBOL:
            return self.add(b"<< /Type /Font /Subtype /Type1 /BaseFont /" + base
                            + b" /Encoding /WinAnsiEncoding >>")
        return self.add(b"<< /Type /Font /Subtype /Type1 /BaseFont /" + base
                        + b" /ToUnicode %d 0 R >>" % self._cmap(to_unicode(key)))

    def _cmap(self, mapping: dict[int, str]) -> int:
        pairs = [f"<{code:02x}> <{ord(ch):04x}>" for code, ch in sorted(mapping.items())
                 if ord(ch) < 0x10000]
        blocks = []
        for i in range(0, len(pairs), 100):
            part = pairs[i:i + 100]
            blocks.append(f"{len(part)} beginbfchar\n" + "\n".join(part) + "\nendbfchar")
        text = ("/CIDInit /ProcSet findresource begin\n12 dict begin\nbegincmap\n"
                "/CIDSystemInfo << /Registry (Adobe) /Ordering (UCS) /Supplement 0 >> def\n"
                "/CMapName /Adobe-Identity-UCS def\n/CMapType 2 def\n"
                "1 begincodespacerange\n<00> <ff>\nendcodespacerange\n"
                + "\n".join(blocks) + "\nendcmap\nCMapName currentdict /CMap defineresource "
                "pop\nend\nend")
        data = zlib.compress(text.encode("ascii"))
        return self.stream(b"/Filter /FlateDecode", data)

    def image(self, png: bytes) -> tuple[str, int, int]:
        """Add a PNG image; (its resource name, width and height in pixels). An 8-bit RGB
        or grey PNG (the report's figures) is copied; any other is decoded here."""
        direct, smask = _direct(png), None
        if direct is None:
            rgb, alpha = _decoded(png)
            direct = _scanlines(rgb)
            if alpha is not None:
                smask = self._image_object(*_scanlines(alpha), None)
        name = f"Im{len(self.images) + 1}"
        self.images[name] = self._image_object(*direct, smask)
        return name, direct[0], direct[1]

    def _image_object(self, w: int, h: int, colours: int, data: bytes,
                      smask: int | None) -> int:
        space = b"/DeviceRGB" if colours == 3 else b"/DeviceGray"
        entries = (b"/Type /XObject /Subtype /Image /Width %d /Height %d /ColorSpace %s "
                   b"/BitsPerComponent 8 /Filter /FlateDecode /DecodeParms << /Predictor 15 "
                   b"/Colors %d /BitsPerComponent 8 /Columns %d >>" % (w, h, space, colours, w))
        if smask is not None:
            entries += b" /SMask %d 0 R" % smask
        return self.stream(entries, data)

    def page(self, content: bytes) -> None:
        """Add a page drawn by ``content`` (a content stream, see :class:`Canvas`)."""
        stream = self.stream(b"/Filter /FlateDecode", zlib.compress(content, 6))
        self.pages.append(self.add(b"<< /Type /Page /Parent 2 0 R /Resources 3 0 R "
                                   b"/Contents %d 0 R >>" % stream))

    def write(self, path: str | os.PathLike, title: str, creator: str = "hid") -> None:
        """Finish the document (catalog, page tree, resources, information) and write it."""
        self.objects[0] = b"<< /Type /Catalog /Pages 2 0 R >>"
        kids = b" ".join(b"%d 0 R" % p for p in self.pages)
        self.objects[1] = (b"<< /Type /Pages /Kids [" + kids + b"] /Count %d /MediaBox "
                           b"[0 0 %.2f %.2f] >>" % (len(self.pages), self.width, self.height))
        fonts = b" ".join(b"/%s %d 0 R" % (k.encode(), n) for k, n in self.fonts.items())
        images = b" ".join(b"/%s %d 0 R" % (k.encode(), n) for k, n in self.images.items())
        self.objects[2] = (b"<< /ProcSet [/PDF /Text /ImageC /ImageB] /Font << " + fonts
                           + b" >> /XObject << " + images + b" >> >>")
        now = datetime.now(UTC).strftime("D:%Y%m%d%H%M%SZ")
        info = self.add(b"<< /Title " + _name_string(title) + b" /Creator "
                        + _name_string(creator) + b" /Producer (hid) /CreationDate ("
                        + now.encode("ascii") + b") >>")
        out = [b"%PDF-1.4\n%\xe2\xe3\xcf\xd3\n"]
        size, offsets = len(out[0]), []
        for number, body in enumerate(self.objects, 1):
            assert body is not None
            offsets.append(size)
            chunk = b"%d 0 obj\n" % number + body + b"\nendobj\n"
            out.append(chunk)
            size += len(chunk)
        ident = hashlib.md5(b"".join(out[:4]) + now.encode(), usedforsecurity=False).hexdigest()
        xref = [b"xref\n0 %d\n0000000000 65535 f \n" % (len(offsets) + 1)]
        xref += [b"%010d 00000 n \n" % off for off in offsets]
        out += xref
        out.append(b"trailer\n<< /Size %d /Root 1 0 R /Info %d 0 R /ID [<%s> <%s>] >>\n"
                   b"startxref\n%d\n%%%%EOF\n" % (len(offsets) + 1, info, ident.encode(),
                                                  ident.encode(), size))
        with open(path, "wb") as f:
            f.write(b"".join(out))


class Canvas:
    """The drawing operations of one page, in points from the top-left corner."""

    def __init__(self, height: float) -> None:
        self.height = height
        self.ops: list[bytes] = []

    def text(self, x: float, baseline: float, text: str, size: float,
             style: str = "regular", colour: str = "#1b1b1b") -> None:
        """Set ``text`` on one line from ``x``, its baseline ``baseline`` below the top."""
        parts = [b"BT " + _colour(colour), b" %.2f %.2f Td" % (x, self.height - baseline)]
        for font, raw, _ in runs(text, style):
            parts.append(b" /%s %.2f Tf (" % (font.encode(), size) + _escape(raw) + b") Tj")
        parts.append(b" ET")
        self.ops.append(b"".join(parts))

    def image(self, name: str, x: float, top: float, w: float, h: float) -> None:
        """Draw image resource ``name`` in the box from (``x``, ``top``), ``w`` by ``h``."""
        self.ops.append(b"q %.3f 0 0 %.3f %.3f %.3f cm /%s Do Q"
                        % (w, h, x, self.height - top - h, name.encode()))

    def rule(self, x0: float, x1: float, y: float, colour: str = "#999999") -> None:
        """A thin horizontal line ``y`` below the top."""
        stroke = _colour(colour)[:-2] + b"RG"
        self.ops.append(b"q 0.5 w " + stroke + b" %.2f %.2f m %.2f %.2f l S Q"
                        % (x0, self.height - y, x1, self.height - y))

    def content(self) -> bytes:
        return b"\n".join(self.ops)
