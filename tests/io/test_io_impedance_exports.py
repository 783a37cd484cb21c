"""Issue 21: the impedance text exports of loudspeaker tools are read (REW, ARTA, LIMP,
DATS, Klippel) and round-trip a known |Z| and phase.

The impedance is a lumped driver model written independently here (Re + j w Le in series
with the motional parallel circuit Bl^2 / (Rms + j w Mms + 1 / (j w Cms))); each file is
written in the tool's export layout: REW's is taken from its published text export
(``* Freq(Hz) Impedance(ohms) Phase(degrees)``), the others follow the FRD-style layout
(a title or comment preamble naming the tool, a column-name line, then frequency, |Z|,
phase rows) with each tool's separators, quoting and decimal marks.
"""

import numpy as np
import pytest
from typer.testing import CliRunner

import hid
from hid.cli.main import app
from hid.errors import DataFormatError
from hid.io.readers import detect_format

runner = CliRunner()
RE, LE, BL, MMS, CMS, RMS = 6.2, 0.45e-3, 7.1, 0.0125, 0.9e-3, 1.4
F = np.geomspace(10.0, 2000.0, 120)


def _z(f):
    w = 2 * np.pi * f
    zmot = BL ** 2 / (RMS + 1j * w * MMS + 1.0 / (1j * w * CMS))
    return RE + 1j * w * LE + zmot


Z = _z(F)
MAG, DEG = np.abs(Z), np.degrees(np.angle(Z))


def _rows(sep=" ", comma=False, quote=""):
    out = []
    for f, m, p in zip(F, MAG, DEG, strict=True):
        cells = [f"{f:.6f}", f"{m:.7g}", f"{p:.5f}"]
        if comma:
            cells = [c.replace(".", ",") for c in cells]
        out.append(sep.join(f"{quote}{c}{quote}" for c in cells))
    return out


EXPORTS = {
    "rew": ("rew.txt", ["* Measurement data measured by REW V5.20.13", "* Source: impedance jig",
                        "* Format: 1/48 octave", "* Dated: 23-Dec-2026 10:12:03",
                        "* Freq(Hz) Impedance(ohms) Phase(degrees)"] + _rows(" ")),
    "arta": ("arta.txt", ["ARTA impedance export", "Freq[Hz]\tMag[Ohm]\tPhase[deg]"]
             + _rows("\t")),
    "limp": ("limp.txt", ['"LIMP - impedance measurement"', '"Freq(Hz)"\t"Mag(Ohm)"\t'
                          '"Phase(Deg)"'] + _rows("\t", quote='"')),
    "dats": ("dats.txt", ["Dayton Audio DATS V3 impedance", "Date: 12/23/2026",
                          "Frequency (Hz);Impedance (Ohms);Phase (Deg)"]
             + _rows(";", comma=True)),
    "klippel": ("klippel.csv", ['"Klippel dB-Lab export: Electrical impedance Z(f)"',
                                '"Frequency [Hz]";"Z measured [Ohm]";"Z fitted [Ohm]";'
                                '"Phase measured [deg]"']
                + [f'{f:.6f};{m:.7g};{m * 1.01:.7g};{p:.5f}'
                   for f, m, p in zip(F, MAG, DEG, strict=True)]),
}


@pytest.mark.parametrize("tool", sorted(EXPORTS))
def test_export_round_trips_the_known_impedance(tmp_path, tool):
    name, lines = EXPORTS[tool]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    assert detect_format(p) == tool
    (q,) = hid.read(p).frfs
    assert (q.output, q.input, q.mode) == ("voltage", "current", "voltage")
    assert q.path == "ui_v" and q.metadata["format"] == tool
    np.testing.assert_allclose(q.freq_hz, F, rtol=1e-6)
    np.testing.assert_allclose(np.abs(q.response), MAG, rtol=1e-6)          # printed: 7 digits
    np.testing.assert_allclose(np.degrees(np.angle(q.response)), DEG, atol=1e-5)


def test_hid_info_names_the_tool(tmp_path):
    name, lines = EXPORTS["rew"]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    res = runner.invoke(app, ["info", str(p)])
    assert res.exit_code == 0, res.output
    assert "(rew)" in res.stdout and "voltage/current" in res.stdout and "ui_v" in res.stdout


def test_a_magnitude_only_export_says_what_is_missing_in_its_own_column_names(tmp_path):
    p = tmp_path / "zmag.txt"
    p.write_text("Klippel: Magnitude of electric impedance Z(f)\n"
                 "Frequency [Hz]\tZ measured [Ohm]\tZ fitted [Ohm]\n"
                 + "\n".join(f"{f}\t{m}\t{m}" for f, m in zip(F, MAG, strict=True)) + "\n",
                 encoding="utf-8")
    with pytest.raises(DataFormatError) as err:
        hid.read(p)
    msg = str(err.value)
    assert "'Frequency [Hz]' (frequency), 'Z measured [Ohm]' (magnitude)" in msg
    assert "missing phase" in msg


def test_an_unsigned_frd_style_text_is_read_too(tmp_path):
    p = tmp_path / "z.txt"
    p.write_text("Frequency  Magnitude  Phase\n" + "\n".join(_rows("  ")) + "\n",
                 encoding="utf-8")
    assert detect_format(p) == "impedance-text"
    (q,) = hid.read(p).frfs
    np.testing.assert_allclose(np.abs(q.response), MAG, rtol=1e-6)


def test_the_rew_export_fits_like_the_zma(tmp_path):
    """The same curve as a REW export and as a ZMA file gives the same FRF."""
    from hid.io.frf_io import read_zma

    name, lines = EXPORTS["rew"]
    rew = tmp_path / name
    rew.write_text("\n".join(lines) + "\n", encoding="utf-8")
    zma = tmp_path / "same.zma"
    zma.write_text("\n".join(_rows(" ")) + "\n", encoding="utf-8")
    np.testing.assert_array_equal(hid.read(rew).frfs[0].response, read_zma(zma).response)


def test_a_rew_export_fits_to_the_generators_driver(tmp_path):
    """hid fit on the REW export gives back Re, Le and fs = 1 / (2 pi sqrt(Mms Cms)) of the
    lumped model written above (7-digit text: 1e-4 relative)."""
    name, lines = EXPORTS["rew"]
    p = tmp_path / name
    p.write_text("\n".join(lines) + "\n", encoding="utf-8")
    res = hid.fit([str(p)])
    got = res.params.parameters
    assert got["R"].value == pytest.approx(RE, rel=1e-4)
    assert got["L"].value == pytest.approx(LE, rel=1e-4)
    fs = 1.0 / (2 * np.pi * np.sqrt(MMS * CMS))
    ts = res.summary()["thiele_small"]["fs"]
    assert ts["value"] == pytest.approx(fs, rel=1e-4)
