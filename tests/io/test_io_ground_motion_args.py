"""Issue 21: a ground-motion record without a unit, a time column or in another column is
read with the library's unit, fs and column (hid.simulation.excitation.ground_motion)."""

import numpy as np
import pytest

from hid.errors import DataFormatError
from hid.simulation.excitation import ground_motion
from hid.units import G0

DT = 0.01
ACC_G = 0.1 * np.sin(2 * np.pi * 1.5 * np.arange(300) * DT)


def _file(tmp_path, header, cols):
    p = tmp_path / "gm.csv"
    rows = [",".join(repr(float(v)) for v in r) for r in zip(*cols, strict=True)]
    p.write_text((header + "\n" if header else "") + "\n".join(rows) + "\n", encoding="utf-8")
    return str(p)


def test_a_record_without_unit_needs_one_and_reads_with_it(tmp_path):
    t = np.arange(len(ACC_G)) * DT
    p = _file(tmp_path, "time,accel", [t, ACC_G])
    with pytest.raises(DataFormatError, match=r"unit is not stated.*unit='g'"):
        ground_motion(p)
    gm = ground_motion(p, unit="g")
    np.testing.assert_allclose(gm.accel, ACC_G * G0, rtol=1e-12)
    assert gm.dt == pytest.approx(DT, rel=1e-9)


def test_a_record_without_time_column_reads_with_fs(tmp_path):
    p = _file(tmp_path, "", [ACC_G])
    with pytest.raises(DataFormatError, match="sample rate fs"):
        ground_motion(p, unit="g")
    gm = ground_motion(p, unit="g", fs=1 / DT)
    assert gm.dt == pytest.approx(DT, rel=1e-12) and gm.n == len(ACC_G)
    np.testing.assert_allclose(gm.accel, ACC_G * G0, rtol=1e-12)


def test_the_column_is_chosen_by_name_or_position_and_the_suffix_unit_is_read(tmp_path):
    t = np.arange(len(ACC_G)) * DT
    p = _file(tmp_path, "t,acc_x_g,acc_y_m_per_s2", [t, ACC_G, ACC_G * G0 * 2])
    gm = ground_motion(p, column="acc_y_m_per_s2")
    np.testing.assert_allclose(gm.accel, 2 * ACC_G * G0, rtol=1e-12)
    np.testing.assert_allclose(ground_motion(p, column=2).accel, ACC_G * G0, rtol=1e-12)
    with pytest.raises(DataFormatError, match="no column 'acc_z'"):
        ground_motion(p, column="acc_z")
