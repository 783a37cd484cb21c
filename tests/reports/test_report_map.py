"""Issue 21 item 1: `hid report --map/--fs` reads a data file in the user's own column
names, as hid info / ingest / fit do; the refusal without them names the flags, and
following it works. The truth: 500 samples at 1000 Hz, the roles and units mapped."""

from __future__ import annotations

import re

import numpy as np
import pytest
from typer.testing import CliRunner

import hid
from hid.cli.main import app

runner = CliRunner()
N, FS = 500, 1000.0


@pytest.fixture()
def rig(tmp_path):
    """Two columns of unknown names and no time column."""
    t = np.arange(N) / FS
    v, x = np.sin(2 * np.pi * 20 * t), 0.5 * np.sin(2 * np.pi * 20 * t - 0.3)
    p = tmp_path / "rig.csv"
    p.write_text("V1,V2\n" + "".join(f"{a:.6f},{b:.6f}\n" for a, b in zip(v, x, strict=True)))
    return p


def _table_row(html: str) -> str:
    i = html.index("channels (role, unit in file)")
    return " ".join(re.sub(r"<[^>]+>", " ", html[i:i + 1500]).split())


def test_report_takes_the_readers_advice(rig, tmp_path):
    out = tmp_path / "r.html"
    res = runner.invoke(app, ["report", str(rig), "-o", str(out)])
    assert res.exit_code == 2 and not out.exists(), res.output
    err = " ".join(res.stderr.split())
    m = re.search(r"e\.g\. (--map .*?) with (--fs) HZ", err)
    assert m and "V1" in err and "V2" in err, err
    args = [*m.group(1).split(), m.group(2), str(FS)]
    res = runner.invoke(app, ["report", str(rig), "-o", str(out), *args])
    assert res.exit_code == 0, res.output
    row = _table_row(out.read_text(encoding="utf-8"))
    assert "V1 (stimulus, V)" in row and "V2 (displacement, mm)" in row, row
    fs_shown, dur_shown = re.search(r"rig\.csv \S+ \S+ (\S+) (\S+)", row).groups()
    assert float(fs_shown) == FS and float(dur_shown) == pytest.approx(N / FS, abs=2 / FS)


def test_report_from_python_takes_mapping_and_fs(rig, tmp_path):
    out = hid.report([rig], tmp_path / "r.html", mapping=["V1=stimulus:V",
                                                         "V2=displacement:mm"], fs=FS)
    row = _table_row(out.read_text(encoding="utf-8"))
    assert "V2 (displacement, mm)" in row and f" {FS:g} " in row, row


def test_a_bad_map_item_is_one_line_before_reading(rig, tmp_path):
    out = tmp_path / "r.html"
    res = runner.invoke(app, ["report", str(rig), "-o", str(out), "--map", "V1=nonsense"])
    assert res.exit_code == 2 and not out.exists(), res.output
    assert len(res.stderr.strip().splitlines()) == 1 and "--map" in res.stderr, res.stderr
