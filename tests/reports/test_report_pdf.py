"""The PDF read back by poppler (pdftotext, pdfinfo, pdfimages, pdftoppm): the text is
text and spelled as written (Greek, signs, accents), every heading, cell and figure is
there, long tables repeat their header on every page, nothing runs off a page, and each
PNG shows its own colours where the layout put it (RGB and grey copied as is, palette and
alpha re-encoded, translucent pixels over the white page)."""

import io
import re
import shutil
import subprocess

import numpy as np
import pytest
import visual  # test helper beside this file: pdftoppm
from matplotlib.figure import Figure

from hid.errors import HidError
from hid.reports.document import Document
from hid.reports.pdf import MARGIN, PAGE_H, PAGE_W, render_pdf
from hid.reports.render import write_document

needs_poppler = pytest.mark.skipif(
    any(shutil.which(p) is None for p in ("pdftotext", "pdfinfo", "pdfimages", "pdftoppm")),
    reason="poppler is not installed: apt-get install poppler-utils")

#: user text beyond Latin-1, as the section builders write it
UNICODE = "ζ = 0.07, ω ≤ 2π·10 rad/s, −3 dB, 5 µm², ±1 %, σ_x → ∞, Ω, τ ≥ 0, naïve – done…"
#: a colour read back from the rendered page may differ by this much (0..1 scale)
COLOUR_TOL = 0.04
#: a word may reach this far past the right margin [pt] (glyph side bearings)
MARGIN_TOL = 1.0


def _png(mode: str, left, right, size=(120, 60)) -> bytes:
    """A PNG of two halves (the copied or re-encoded scanlines must keep their order)."""
    from PIL import Image

    buf = io.BytesIO()
    im = Image.new("RGBA" if mode == "P" else mode, size, left)
    im.paste(right, (size[0] // 2, 0, size[0], size[1]))
    if mode == "P":
        im = im.convert("RGB").convert("P")
    im.save(buf, format="PNG")
    return buf.getvalue()


#: (PIL mode, left and right fill, the colours expected on the page at left and right)
IMAGES = {"rgb": ("RGB", (200, 30, 30), (30, 30, 200), (200, 30, 30), (30, 30, 200)),
          "grey": ("L", 90, 200, (90, 90, 90), (200, 200, 200)),
          "opaque-rgba": ("RGBA", (20, 160, 40, 255), (160, 20, 40, 255), (20, 160, 40),
                          (160, 20, 40)),
          "translucent": ("RGBA", (0, 0, 255, 128), (255, 0, 0, 64), (127, 127, 255),
                          (255, 191, 191)),
          "palette": ("P", (250, 200, 0), (0, 120, 120), (250, 200, 0), (0, 120, 120))}


def _document(rows: int = 6) -> Document:
    doc = Document("PDF check – ζ report", [("inputs", "a.toml, b.mcap"), ("note", UNICODE)])
    sec = doc.section("Data and ω")
    sec.heading("Recordings")
    sec.para("A plain paragraph long enough to be wrapped over several lines of the page: "
             + "the quick brown fox jumps over the lazy dog " * 6 + "end.")
    for kind in ("note", "warning", "ok", "skipped"):
        sec.para(f"paragraph of kind {kind}", kind)
    sec.para(UNICODE)
    sec.table(["name", "value", "unit", "what"],
              [[f"p{i:03d}", f"{i * 1.5:.2f}", "N/m", "ζ ≤ 0.1" if i == 0 else "—"]
               for i in range(rows)]
              + [["long", "1", "m", "a long cell " * 30 + "END"]],
              caption="Parameters (µm², −3 dB)", align="lrll")
    fig_sec = doc.section("Figures")
    for name, (mode, left, right, _, _) in IMAGES.items():
        fig_sec.heading(f"image {name}")
        fig_sec.figure(Figure(figsize=(4, 2)), f"caption of {name}", name)
        block = fig_sec.blocks[-1]
        block.png = _png(mode, left, right)
    return doc


def _poppler(*args) -> str:
    return subprocess.run(list(args), check=True, capture_output=True, text=True,
                          timeout=120).stdout


def _flat(text: str) -> str:
    return " ".join(text.split())


@needs_poppler
def test_every_heading_cell_and_figure_reads_back(tmp_path):
    doc = _document()
    out = write_document(doc, tmp_path / "r.pdf")
    text = _flat(_poppler("pdftotext", str(out), "-"))
    words = [doc.title, "Contents", "1. Data and ω", "2. Figures", "Recordings",
             "Note: paragraph of kind note", "Warning: paragraph of kind warning",
             "paragraph of kind ok", "Not shown: paragraph of kind skipped",
             "inputs: a.toml, b.mcap", UNICODE, "Parameters (µm², −3 dB)", "p000", "ζ ≤ 0.1",
             "7.50", "N/m", "END", f"Figure {len(IMAGES)}. caption of palette"]
    words += [f"image {name}" for name in IMAGES]
    for w in words:
        assert _flat(w) in text, f"{w!r} is not in the PDF's text"
    assert text.count("a long cell") == 30
    info = _poppler("pdfinfo", str(out))
    pages = int(re.search(r"Pages:\s+(\d+)", info).group(1))
    assert re.search(r"Title:\s+PDF check – ζ report\n", info)
    assert re.search(r"Creator:\s+hid\n", info)
    for n in range(1, pages + 1):
        page = _poppler("pdftotext", "-f", str(n), "-l", str(n), str(out), "-")
        assert f"{doc.title} - page {n}" in page
    listed = _poppler("pdfimages", "-list", str(out)).splitlines()[2:]
    kinds = [line.split()[2] for line in listed]
    assert kinds.count("image") == len(doc.figures) == len(IMAGES)
    assert kinds.count("smask") == 1           # only the translucent PNG needs a mask


@needs_poppler
def test_no_word_runs_off_the_page(tmp_path):
    out = write_document(_document(), tmp_path / "r.pdf")
    boxes = _poppler("pdftotext", "-bbox", str(out), "-")
    words = re.findall(r'<word xMin="([\d.]+)" yMin="[\d.]+" xMax="([\d.]+)"', boxes)
    assert len(words) > 300
    for x0, x1 in words:
        assert MARGIN - MARGIN_TOL <= float(x0) and float(x1) <= PAGE_W - MARGIN + MARGIN_TOL


@needs_poppler
def test_a_long_table_repeats_its_header_on_every_page(tmp_path):
    rows = 250
    out = write_document(_document(rows), tmp_path / "r.pdf")
    pages = int(re.search(r"Pages:\s+(\d+)", _poppler("pdfinfo", str(out))).group(1))
    seen, with_rows = [], 0
    for n in range(1, pages + 1):
        lines = _poppler("pdftotext", "-layout", "-f", str(n), "-l", str(n), str(out),
                         "-").splitlines()
        found = [m.group(0) for ln in lines for m in [re.match(r"\s*p\d{3}\b", ln)] if m]
        if not found:
            continue
        with_rows += 1
        header = [i for i, ln in enumerate(lines) if re.match(r"\s*name\s+value\s+unit", ln)]
        first = next(i for i, ln in enumerate(lines) if re.match(r"\s*p\d{3}\b", ln))
        assert header and header[0] < first, f"page {n}: rows without the header above them"
        seen += [f.strip() for f in found]
    assert with_rows >= 3
    assert seen == [f"p{i:03d}" for i in range(rows)]        # every row once, in order


@needs_poppler
def test_each_png_shows_its_colours_where_the_layout_put_it(tmp_path):
    doc = _document()
    layout = render_pdf(doc, tmp_path / "r.pdf")
    assert [f["name"] for f in layout] == list(IMAGES)
    pages = visual.pdf_to_pngs(tmp_path / "r.pdf", tmp_path / "pages", dpi=72)
    for f in layout:
        px = visual.read_png(pages[f["page"] - 1])
        rows, cols = px.shape[:2]
        x0, y0, w, h = f["box"]
        assert w * PAGE_W == pytest.approx(4 * 72) and h * PAGE_H == pytest.approx(2 * 72)
        *_, left, right = IMAGES[f["name"]]
        for fx, want in ((0.25, left), (0.75, right)):
            y, x = int((y0 + h / 2) * rows), int((x0 + fx * w) * cols)
            got = px[y - 3:y + 4, x - 3:x + 4].reshape(-1, 3).mean(axis=0)
            assert got == pytest.approx(np.array(want) / 255, abs=COLOUR_TOL), f["name"]


def test_special_characters_are_escaped_in_the_file(tmp_path):
    """Parentheses and backslashes in user text cannot end a PDF string early."""
    doc = Document(r"a (b) \c")
    doc.section(r"x) Tj (y \\").para(r"((( \) )))")
    out = write_document(doc, tmp_path / "r.pdf")
    raw = out.read_bytes()
    assert raw.startswith(b"%PDF-1.4") and raw.rstrip().endswith(b"%%EOF")
    if shutil.which("pdftotext"):
        text = _poppler("pdftotext", str(out), "-")
        for want in (r"x) Tj (y \\", r"((( \) )))", r"a (b) \c"):
            assert want in text


def test_a_broken_figure_leaves_no_file(tmp_path):
    """An error while writing leaves nothing behind (the write is atomic)."""
    doc = _document()
    doc.figures[2].png = b"not a png"
    with pytest.raises((ValueError, HidError)):
        write_document(doc, tmp_path / "r.pdf")
    assert list(tmp_path.iterdir()) == []


def test_an_rgb_png_is_placed_as_the_same_bytes(tmp_path):
    """The compressed scanlines of an 8-bit RGB PNG (what the HTML embeds) are copied into
    the PDF unchanged, and the re-encoded RGBA one is not (it gets its own stream)."""
    from hid.reports.pdf_writer import _png_chunks

    doc = _document()
    out = write_document(doc, tmp_path / "r.pdf")
    raw = out.read_bytes()
    pngs = {f.name: f.png for f in doc.figures}
    for name in ("rgb", "grey"):
        assert _png_chunks(pngs[name])[1] in raw, name
    assert _png_chunks(pngs["opaque-rgba"])[1] not in raw
