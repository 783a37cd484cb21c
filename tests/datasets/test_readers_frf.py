"""CSV FRF tables and ZMA impedance files against a known complex response."""

import numpy as np
import pytest

from hid.data.recording import FRF
from hid.io.frf_io import read_frf_csv, write_frf_csv, write_zma
from hid.io.readers import read

INCH_M = 0.0254
#: magnitude/phase -> complex and dB -> linear are a few flops: a few ulps
FRF_RTOL = 1e-13


def _truth(n=30):
    f = np.linspace(0.5, 40.0, n)
    s = 2j * np.pi * f
    h = 1.0 / (2.275 * s**2 + 11.0 * s + 210.0)  # a mass-spring-damper, m/N
    return f, h


def _write(path, header, cols, meta):
    lines = [f"# {m}" for m in meta] + [",".join(header)]
    lines += [",".join(repr(float(v)) for v in row) for row in zip(*cols, strict=True)]
    path.write_text("\n".join(lines) + "\n")
    return path


META = ["input: force", "output: displacement", "mode: current", "added_mass: 8.017 g"]


def test_real_imag_table(tmp_path):
    f, h = _truth()
    coh = np.linspace(0.9, 1.0, len(f))
    p = _write(tmp_path / "h.csv", ["frequency [Hz]", "real", "imag", "coherence"],
               [f, h.real, h.imag, coh], META)
    frf = read(p).frfs[0]
    assert (frf.input, frf.output, frf.mode, frf.path) == ("force", "displacement", "current",
                                                          "xf_c")
    np.testing.assert_allclose(frf.response, h, rtol=FRF_RTOL)
    np.testing.assert_allclose(frf.coherence, coh)
    assert frf.metadata["added_mass"] == pytest.approx(8.017e-3)


@pytest.mark.parametrize("phase_unit", ["deg", "rad"])
def test_magnitude_phase_with_response_unit(tmp_path, phase_unit):
    f, h = _truth()
    ph = np.angle(h) if phase_unit == "rad" else np.degrees(np.angle(h))
    p = _write(tmp_path / "h.csv",
               ["frequency [Hz]", "magnitude [in/N]", f"phase [{phase_unit}]"],
               [f, np.abs(h) / INCH_M, ph], META)
    np.testing.assert_allclose(read(p).frfs[0].response, h, rtol=FRF_RTOL)


def test_magnitude_in_db(tmp_path):
    f, h = _truth()
    p = _write(tmp_path / "h.csv", ["frequency [Hz]", "magnitude [dB]", "phase [deg]"],
               [f, 20 * np.log10(np.abs(h)), np.degrees(np.angle(h))], META)
    np.testing.assert_allclose(read(p).frfs[0].response, h, rtol=FRF_RTOL)


def test_frf_write_read_round_trip_is_exact(tmp_path):
    f, h = _truth()
    frf = FRF(f, h, "stimulus", "displacement", "voltage", coherence=np.full(len(f), 0.97),
              variance=np.full(len(f), 1e-12), name="xs_v", metadata={"added_mass": 0.01})
    back = read_frf_csv(write_frf_csv(frf, tmp_path / "h.csv"))
    assert np.array_equal(back.freq_hz, f) and np.array_equal(back.response, h)
    assert np.array_equal(back.coherence, frf.coherence)
    assert np.array_equal(back.variance, frf.variance)
    assert (back.name, back.path, back.metadata) == ("xs_v", "xs_v", {"added_mass": 0.01})


def test_zma_is_voltage_over_current_in_voltage_mode(tmp_path):
    f = np.linspace(1, 1000, 50)
    z = 3.58 + 2j * np.pi * f * 0.08  # R + sL of a blocked coil, ohm
    p = tmp_path / "coil.zma"
    rows = [f"{a!r}\t{abs(b)!r}\t{float(np.degrees(np.angle(b)))!r}"
            for a, b in zip(f.tolist(), z.tolist(), strict=True)]
    p.write_text("* exported by an impedance analyser\n* Freq  Mag  Phase\n" + "\n".join(rows))
    frf = read(p).frfs[0]
    assert (frf.input, frf.output, frf.mode, frf.path) == ("current", "voltage", "voltage",
                                                          "ui_v")
    np.testing.assert_allclose(frf.response, z, rtol=FRF_RTOL)


def test_zma_writer_round_trip_and_txt_extension(tmp_path):
    f = np.linspace(1, 100, 20)
    z = 3.58 + 2j * np.pi * f * 0.08
    frf = FRF(f, z, "current", "voltage", "voltage")
    p = write_zma(frf, tmp_path / "coil.txt")
    np.testing.assert_allclose(read(p).frfs[0].response, z, rtol=FRF_RTOL)
