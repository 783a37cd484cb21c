"""The HTML report: self-contained, well formed, escaped, atomic; the PDF's text layout."""

import base64
import html
import io
import re
import shutil
import subprocess
from html.parser import HTMLParser

import numpy as np
import pytest
from PIL import Image
from report_fixtures import MARKUP

from hid.errors import HidError, OutputExistsError
from hid.io.paramfile import read_params
from hid.reports.document import Document
from hid.reports.html import render_html
from hid.reports.params_section import fmt, lab_unit, parameter_rows
from hid.reports.report import report

VOID = {"meta", "img", "br", "hr", "input", "link"}
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
#: rms of 300 normalised complex residuals: E = 1, sd about 0.04; 0.15 is > 3 sd
RMS_TOL = 0.15


class _Collect(HTMLParser):
    """Tag balance, every start tag and attribute, every text node."""

    def __init__(self):
        super().__init__(convert_charrefs=True)
        self.stack, self.tags, self.text, self.errors = [], [], [], []

    def handle_starttag(self, tag, attrs):
        self.tags.append((tag, dict(attrs)))
        if tag not in VOID:
            self.stack.append(tag)

    def handle_endtag(self, tag):
        if not self.stack or self.stack[-1] != tag:
            self.errors.append(f"</{tag}> closes {self.stack[-1] if self.stack else 'nothing'}")
        else:
            self.stack.pop()

    def handle_data(self, data):
        self.text.append(data)


def _parse(text: str) -> _Collect:
    p = _Collect()
    p.feed(text)
    p.close()
    return p


def test_report_html_is_self_contained_and_well_formed(fit_report):
    text = fit_report[2].read_text(encoding="utf-8")
    p = _parse(text)
    assert p.errors == [] and p.stack == [], (p.errors, p.stack)
    tags = [t for t, _ in p.tags]
    assert "script" not in tags and "link" not in tags and "iframe" not in tags
    assert not re.search(r"(src|href)\s*=\s*\"(https?:|//)", text)
    assert "@import" not in text and "url(" not in text
    imgs = [a for t, a in p.tags if t == "img"]
    # recordings overview + 1 decay + 3 FRFs + 1 correlation heat map
    assert len(imgs) == 6
    for a in imgs:
        assert a["src"].startswith("data:image/png;base64,")
        png = base64.b64decode(a["src"].split(",", 1)[1], validate=True)
        assert png.startswith(PNG_MAGIC) and png.endswith(b"IEND\xaeB`\x82")
        img = Image.open(io.BytesIO(png))
        img.load()  # decodes every pixel: a truncated or corrupt PNG raises here
        assert img.size[0] > 300 and img.size[1] > 200
        assert a["alt"]
    assert "@media print" in text


def test_markup_from_an_input_csv_is_text_not_markup(fit_report):
    text = fit_report[2].read_text(encoding="utf-8")
    p = _parse(text)
    assert MARKUP not in text  # never raw
    assert "b" not in [t for t, _ in p.tags]  # no <b> element made from it
    assert any(MARKUP in chunk for chunk in p.text)  # but shown, as text
    # the figure captions carry it in alt attributes: parsed back, it is the same text
    assert any(MARKUP in a.get("alt", "") for t, a in p.tags if t == "img")


def test_renderer_escapes_every_text_field():
    doc = Document('t <script>alert("x")</script>', facts=[("<i>k</i>", "<i>v</i>")])
    sec = doc.section("<u>s</u>")
    sec.heading("<em>h</em>").para("<q>x</q>", "warning")
    sec.table(["<kbd>"], [["<var>"]], caption="<samp>")
    text = render_html(doc)
    for raw in ("<script", "<i>", "<u>", "<em>", "<q>", "<kbd>", "<var>", "<samp>"):
        assert raw not in text
        assert html.escape(raw) in text


def test_residuals_of_the_true_model_are_one_sigma(fit_report):
    """The data are model + noise of the stated variance: rms residual ~ 1 sigma."""
    text = fit_report[2].read_text(encoding="utf-8")
    rms = [float(v) for v in re.findall(r"residual \[σ\]</td><td class=\"r\">([0-9.]+)<", text)]
    assert len(rms) == 3
    # 300 lines of chi-square(2)/2: the rms is 1 within a few / sqrt(300)
    assert all(abs(r - 1.0) < RMS_TOL for r in rms), rms


def test_changed_input_is_reported(fit_files, tmp_path):
    params, files = fit_files
    files[0].write_text("# note: touched\n" + files[0].read_text(encoding="utf-8"),
                        encoding="utf-8")
    text = report([params], tmp_path / "r.html").read_text(encoding="utf-8")
    assert "changed since it was used" in text and files[0].name in text


def test_missing_input_is_reported(fit_files, tmp_path):
    params, files = fit_files
    files[1].unlink()
    text = report([params], tmp_path / "r.html").read_text(encoding="utf-8")
    assert "no longer exists" in text


def test_output_rules(fit_files, tmp_path):
    params, _ = fit_files
    out = tmp_path / "r.html"
    out.write_text("keep", encoding="utf-8")
    with pytest.raises(OutputExistsError):
        report([params], out)
    assert out.read_text(encoding="utf-8") == "keep"
    with pytest.raises(HidError, match="report.html or report.pdf"):
        report([params], tmp_path / "r.docx")
    report([params], out, force=True)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")
    assert [p.name for p in tmp_path.iterdir() if p.name.startswith(".")] == []


def test_parameter_table_lab_units(fit_report):
    """k in N/m and N/in (x 0.0254), delays in ms, from the file's sensor calibration."""
    params = fit_report[0]
    ps = read_params(params)
    assert lab_unit("N/m", ps.sensors) == (0.0254, "N/in")
    rows = {r[0]: r for r in parameter_rows(ps)}
    assert rows["k"][6].startswith(f"{fmt(ps['k'] * 0.0254)} N/in")
    assert rows["tau_xs_c"][6].startswith("2 ms")
    lo, hi = ps.parameters["m"].interval95()
    assert rows["m"][4] == f"{fmt(lo)} … {fmt(hi)}"
    assert np.isclose(hi - lo, 2 * 1.96 * ps.parameters["m"].std)


def test_pdf_has_the_same_text(fit_files, tmp_path):
    """Tables are text in the PDF: every parameter name is on a page."""
    params, _ = fit_files
    out = report([params], tmp_path / "r.pdf")
    raw = out.read_bytes()
    assert raw.startswith(b"%PDF") and raw.rstrip().endswith(b"%%EOF")
    from hid.reports.report import build_document

    doc = build_document([params])
    names = [r[0] for b in doc.sections[0].blocks if hasattr(b, "rows") for r in b.rows]
    assert "tau_xi_v" in names and len(doc.figures) == 6
    doc.close()
    if shutil.which("pdftotext") is None:
        pytest.skip("pdftotext is not installed: apt-get install poppler-utils")
    text = subprocess.run(["pdftotext", str(out), "-"], check=True, capture_output=True,
                          text=True).stdout
    missing = [n for n in names if n not in text]
    assert not missing, f"parameter names not in the PDF's text: {missing}"


def test_dollar_in_a_channel_name_is_not_mathtext(tmp_path):
    """'$' starts mathtext in matplotlib; 'x$_$' is invalid mathtext that fails a figure."""
    csv = tmp_path / "run.csv"
    t = np.arange(200) / 100.0
    rows = [f"{float(a)!r},{float(np.sin(6 * a))!r}" for a in t]
    csv.write_text("# mode: voltage\n# stimulus: sine\ntime [s],displacement:x$_$ [mm]\n"
                   + "\n".join(rows) + "\n", encoding="utf-8")
    text = report([csv], tmp_path / "r.html").read_text(encoding="utf-8")
    assert "x$_$" in text and text.count("<img ") == 1
