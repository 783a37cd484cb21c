"""TDMS, LVM and UFF 58 readers: files written by the format libraries themselves
(npTDMS, pyuff, hand-written LabVIEW text) and round trips through hid's writers."""

import numpy as np
import pytest

from hid.data.recording import FRF, Channel, Recording, Session
from hid.io.lvm_io import write_lvm
from hid.io.readers import read
from hid.io.tdms_io import write_tdms
from hid.io.uff_io import write_uff

INCH_M = 0.0254
#: unit conversion is one multiplication (a few ulps)
CONV_RTOL = 1e-15
#: 1/fs through wf_increment / Delta_X and back loses at most an ulp or two
FS_RTOL = 1e-12
#: UFF 58 headers print the abscissa increment with 6 significant digits
UFF_FS_RTOL = 1e-5


def _session(n=1500, fs=2000.0):
    rng = np.random.default_rng(7)
    rec = Recording("multisine_c", fs, [
        Channel("displacement", "displacement", rng.normal(size=n) * 1e-3, "m", "in"),
        Channel("laser", "displacement", rng.normal(size=n) * 1e-3, "m", "mm"),
        Channel("current", "current", rng.normal(size=n), "A", "A"),
        Channel("stimulus", "stimulus", rng.normal(size=n), "V", "V"),
    ], mode="current", stimulus="multisine", t0=0.5, metadata={"added_mass": 0.008017})
    f = np.linspace(1, 50, 40)
    frf = FRF(f, 1 / (1 + 1j * f), "stimulus", "displacement", "current", name="xs_c")
    return Session([rec], [frf])


def _same_samples(a, b, rtol=0.0):
    assert [c.name for c in a.channels] == [c.name for c in b.channels]
    assert [c.role for c in a.channels] == [c.role for c in b.channels]
    for x, y in zip(a.channels, b.channels, strict=True):
        if rtol:
            np.testing.assert_allclose(x.data, y.data, rtol=rtol, atol=0)
        else:
            assert np.array_equal(x.data, y.data)


# ---------------------------------------------------------------- TDMS


def test_tdms_from_nptdms_with_names_units_and_properties(tmp_path):
    from nptdms import ChannelObject, GroupObject, TdmsWriter

    fs, n = 5000.0, 1000
    x_in = np.sin(np.arange(n) * 0.01)
    a_g = np.cos(np.arange(n) * 0.01)
    wf = {"wf_increment": 1 / fs, "wf_start_offset": 2.0}
    p = tmp_path / "lab.tdms"
    with TdmsWriter(str(p)) as w:
        w.write_segment([
            GroupObject("Decay 1", properties={"mode": "current-off", "stimulus": "decay",
                                               "added_mass": "8.017 g", "operator": "JS"}),
            ChannelObject("Decay 1", "LVDT", x_in, properties={**wf, "hid_role": "displacement",
                                                               "unit_string": "in"}),
            ChannelObject("Decay 1", "acceleration", a_g, properties={**wf, "unit_string": "g"}),
        ])
    rec = read(p).recordings[0]
    assert (rec.name, rec.mode, rec.stimulus) == ("Decay 1", "current-off", "decay")
    assert rec.fs == pytest.approx(fs, rel=FS_RTOL) and rec.t0 == 2.0
    assert rec.metadata["added_mass"] == pytest.approx(8.017e-3)
    assert rec.metadata["operator"] == "JS"
    lvdt = rec.channels[0]
    assert (lvdt.name, lvdt.role, lvdt.unit, lvdt.original_unit) == ("LVDT", "displacement",
                                                                     "m", "in")
    np.testing.assert_allclose(lvdt.data, x_in * INCH_M, rtol=CONV_RTOL)
    np.testing.assert_allclose(rec["acceleration"], a_g * 9.80665, rtol=CONV_RTOL)


def test_tdms_with_time_channel_instead_of_wf_increment(tmp_path):
    from nptdms import ChannelObject, TdmsWriter

    t = np.arange(300) / 1000.0
    p = tmp_path / "t.tdms"
    with TdmsWriter(str(p)) as w:
        w.write_segment([ChannelObject("g", "time", t, properties={"unit_string": "s"}),
                         ChannelObject("g", "current [mA]", np.ones(300))])
    rec = read(p).recordings[0]
    assert rec.fs == pytest.approx(1000.0, rel=FS_RTOL)
    np.testing.assert_allclose(rec["current"], 1e-3, rtol=CONV_RTOL)


def test_tdms_writer_round_trip(tmp_path):
    s = _session()
    back = read(write_tdms(s, tmp_path / "s.tdms")).recordings[0]
    rec = s.recordings[0]
    _same_samples(back, rec)
    assert back.fs == rec.fs and back.t0 == rec.t0
    assert [c.original_unit for c in back.channels] == [c.original_unit for c in rec.channels]
    back2 = read(write_tdms(s, tmp_path / "o.tdms", original_units=True)).recordings[0]
    _same_samples(back2, rec, rtol=CONV_RTOL)


# ---------------------------------------------------------------- LVM

LABVIEW_LVM = """LabVIEW Measurement\t
Writer_Version\t2
Reader_Version\t2
Separator\tTab
Decimal_Separator\t.
Multi_Headings\tNo
X_Columns\tOne
Time_Pref\tRelative
Operator\tlab
Description\tmode: voltage; stimulus: random; added_mass: 20 g
Date\t2024/05/02
Time\t10:11:12.5
***End_of_Header***\t
\t
Channels\t2\t\t
Samples\t{n}\t{n}\t
Date\t2024/05/02\t2024/05/02\t
Time\t10:11:12.5\t10:11:12.5\t
Y_Unit_Label\tin\tV\t
X_Dimension\tTime\tTime\t
X0\t0.0000000000000000E+0\t0.0000000000000000E+0\t
Delta_X\t0.000500\t0.000500\t
***End_of_Header***\t\t\t
X_Value\tdisplacement\tstimulus\tComment
{rows}
"""


def test_lvm_as_labview_writes_it(tmp_path):
    n = 200
    x = np.round(np.sin(np.arange(n) * 0.05), 6)
    rows = "\n".join(f"{k * 0.0005:.6f}\t{x[k]:.6f}\t{0.5:.6f}" for k in range(n))
    p = tmp_path / "run.lvm"
    p.write_text(LABVIEW_LVM.format(n=n, rows=rows))
    rec = read(p).recordings[0]
    assert (rec.mode, rec.stimulus) == ("voltage", "random")
    assert rec.fs == pytest.approx(2000.0, rel=FS_RTOL)
    assert rec.metadata["added_mass"] == pytest.approx(0.020)
    np.testing.assert_allclose(rec["displacement"], x * INCH_M, rtol=CONV_RTOL)
    assert rec.channel("displacement").original_unit == "in"
    np.testing.assert_allclose(rec["stimulus"], 0.5)


def test_lvm_writer_round_trip_with_and_without_x_column(tmp_path):
    rec = _session().recordings[0]
    for xcol in (True, False):
        back = read(write_lvm(rec, tmp_path / f"r{xcol}.lvm", x_column=xcol)).recordings[0]
        _same_samples(back, rec)
        assert back.fs == pytest.approx(rec.fs, rel=FS_RTOL)
        assert back.t0 == rec.t0 and (back.mode, back.stimulus) == (rec.mode, rec.stimulus)


# ---------------------------------------------------------------- UFF 58


def test_uff_from_pyuff_with_specific_data_types(tmp_path):
    import pyuff

    n, fs = 500, 1024.0
    x_mm = np.sin(np.arange(n) * 0.03)
    common = dict(binary=1, rsp_node=1, rsp_dir=1, ref_node=1, ref_dir=1,
                  orddenom_spec_data_type=0, z_axis_spec_data_type=0, abscissa_axis_units_lab="s")
    d1 = pyuff.prepare_58(func_type=1, id1="decay 3", id4="mode=current-off; stimulus=decay",
                          num_pts=n, abscissa_spacing=1, abscissa_min=0.0, abscissa_inc=1 / fs,
                          data=x_mm, x=np.arange(n) / fs, ordinate_spec_data_type=8,
                          abscissa_spec_data_type=17, ordinate_axis_units_lab="mm", **common)
    f = np.linspace(1, 100, 64)
    h = 1 / (1 + 0.1j * f)
    d2 = pyuff.prepare_58(func_type=4, id1="accel/force", id4="mode=voltage", num_pts=len(f),
                          abscissa_spacing=0, data=h, x=f, ordinate_spec_data_type=12,
                          abscissa_spec_data_type=18, ordinate_axis_units_lab="g",
                          orddenom_axis_units_lab="N", **common)
    d2["orddenom_spec_data_type"] = 13
    p = tmp_path / "modal.uff"
    u = pyuff.UFF(str(p))
    u.write_sets(d1, mode="add")
    u.write_sets(d2, mode="add")
    s = read(p)
    rec = s.recordings[0]
    assert (rec.name, rec.mode, rec.stimulus) == ("decay 3", "current-off", "decay")
    np.testing.assert_allclose(rec["displacement"], x_mm * 1e-3, rtol=CONV_RTOL)
    assert rec.fs == pytest.approx(fs, rel=UFF_FS_RTOL)
    frf = s.frfs[0]
    assert (frf.output, frf.input, frf.path) == ("acceleration", "force", "af_v")
    np.testing.assert_allclose(frf.response, h * 9.80665, rtol=CONV_RTOL)


def test_uff_writer_round_trip(tmp_path):
    s = _session(fs=1024.0)  # 1/1024 does not print exactly in 6 digits: fs comes from id4
    back = read(write_uff(s, tmp_path / "s.unv"))
    rec, brec = s.recordings[0], back.recordings[0]
    _same_samples(brec, rec)
    assert brec.fs == rec.fs and brec.t0 == rec.t0
    assert brec.metadata["added_mass"] == pytest.approx(0.008017)
    bf = back.frfs[0]
    assert np.array_equal(bf.freq_hz, s.frfs[0].freq_hz)
    assert np.array_equal(bf.response, s.frfs[0].response)
    assert bf.path == "xs_c"


def test_lvm_two_segments_with_comma_separator(tmp_path):
    head = ("LabVIEW Measurement,\nSeparator,Comma\nDecimal_Separator,.\nX_Columns,No\n"
            "mode,current\n***End_of_Header***,\n,\n")
    seg1 = ("Channels,1,\nSamples,3,\nY_Unit_Label,mA,\nX0,0,\nDelta_X,0.5,\n"
            "***End_of_Header***,,\ncurrent,Comment\n1.5\n2.5\n3.5\n")
    seg2 = ("\nChannels,1,\nSamples,2,\nY_Unit_Label,in,\nX0,10,\nDelta_X,0.25,\n"
            "***End_of_Header***,,\ndisplacement,Comment\n1\n2\n")
    p = tmp_path / "two.lvm"
    p.write_text(head + seg1 + seg2)
    a, b = read(p).recordings
    assert (a.fs, a.t0, a.mode) == (2.0, 0.0, "current")
    np.testing.assert_allclose(a["current"], [1.5e-3, 2.5e-3, 3.5e-3], rtol=CONV_RTOL)
    assert (b.fs, b.t0) == (4.0, 10.0)
    np.testing.assert_allclose(b["displacement"], [INCH_M, 2 * INCH_M], rtol=CONV_RTOL)
    assert a.name != b.name


def test_lvm_tab_separator_with_decimal_comma(tmp_path):
    p = tmp_path / "de.lvm"
    p.write_text("LabVIEW Measurement\t\nSeparator\tTab\nDecimal_Separator\t,\n"
                 "X_Columns\tOne\nmode\tvoltage\n***End_of_Header***\t\n\t\n"
                 "Channels\t1\nY_Unit_Label\tV\nX0\t0\nDelta_X\t0,001\n"
                 "***End_of_Header***\t\nX_Value\tstimulus\tComment\n"
                 "0,000\t0,25\n0,001\t-1,5\n0,002\t2\n")
    rec = read(p).recordings[0]
    assert rec.fs == pytest.approx(1000.0, rel=FS_RTOL)
    np.testing.assert_allclose(rec["stimulus"], [0.25, -1.5, 2.0])


def test_tdms_several_groups_become_several_recordings(tmp_path):
    s = _session()
    r2 = Recording("decay", 500.0, [Channel("displacement", "displacement", np.linspace(1, 0, 99),
                                            "m", "in")], mode="current-off", stimulus="decay")
    s.recordings.append(r2)
    back = read(write_tdms(s, tmp_path / "two.tdms"))
    assert [r.name for r in back.recordings] == ["multisine_c", "decay"]
    assert back.recordings[1].fs == 500.0 and back.recordings[1].mode == "current-off"
