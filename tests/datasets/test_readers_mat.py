"""MATLAB .mat recordings: v5 written by scipy.io.savemat, v7.3 (HDF5) written by h5py the
way MATLAB lays it out (column-major, so arrays are stored transposed)."""

import json

import h5py
import numpy as np
import pytest
from scipy import io
from typer.testing import CliRunner

from hid.cli.main import app
from hid.errors import DataFormatError
from hid.io.mat_io import parse_map, read_mat, variables
from hid.io.readers import read

FS = 1000.0
G = 9.80665
runner = CliRunner()


def _signals(n=3000):
    t = np.arange(n) / FS
    acc = np.c_[np.sin(2 * np.pi * 5 * t), 0.1 * np.cos(2 * np.pi * 7 * t), np.zeros(n)]
    return t, acc


def _v5(path):
    t, acc = _signals()
    io.savemat(path, {"Fe": {"t": t, "Out": {"Acc": acc / G, "Disp": 1e3 * acc[:, 0]}}})
    return path


def _v73(path):
    t, acc = _signals()
    with h5py.File(path, "w") as f:
        g = f.create_group("Fe")
        g["t"] = t[None, :]                 # MATLAB 1xN row vector -> HDF5 (N, 1)^T
        g.create_group("Out")["Acc"] = (acc / G).T
    return path


@pytest.mark.parametrize("writer", [_v5, _v73])
def test_mapped_channel_in_si(tmp_path, writer):
    """Fe.Out.Acc[2] (MATLAB's column 2, in g) becomes an SI acceleration channel."""
    p = writer(tmp_path / "rig.mat")
    m = parse_map(["Fe.Out.Acc[2]=acceleration:g", "time=Fe.t", "mode=current-off"])
    (rec,) = read_mat(p, m).recordings
    t, acc = _signals()
    np.testing.assert_allclose(rec["acceleration"], acc[:, 1], rtol=1e-12, atol=1e-15)
    assert rec.fs == pytest.approx(FS) and rec.mode == "current-off"
    assert rec.channel("acceleration").original_unit == "g"
    assert read(p, mapping=m).recordings[0].n_samples == len(t)


@pytest.mark.parametrize("writer", [_v5, _v73])
def test_variables_listed(tmp_path, writer):
    names = {v["name"]: v["shape"] for v in variables(writer(tmp_path / "rig.mat"))}
    assert "Fe.t" in names and "Fe.Out.Acc" in names
    assert sorted(names["Fe.Out.Acc"]) == [3, 3000]


def test_toml_mapping_and_fs(tmp_path):
    p = _v5(tmp_path / "rig.mat")
    toml = tmp_path / "map.toml"
    toml.write_text('fs = 1000\nmode = "current-off"\n[channels]\n"Fe.Out.Disp" = '
                    '"displacement:mm"\n')
    (rec,) = read_mat(p, parse_map([str(toml)])).recordings
    np.testing.assert_allclose(rec["displacement"], _signals()[1][:, 0], rtol=1e-12,
                               atol=1e-15)


@pytest.mark.parametrize("items, needle", [
    (["Fe.Out.Nope=acceleration:g", "time=Fe.t"], "no variable 'Fe.Out.Nope'"),
    (["Fe.Out.Acc=acceleration:g", "time=Fe.t"], "pick a column"),
    (["Fe.Out.Acc[9]=acceleration:g", "time=Fe.t"], "out of range"),
    (["Fe.Out.Acc[1]=acceleration:furlong", "time=Fe.t"], "not accepted"),
])
def test_bad_mapping_names_the_variable(tmp_path, items, needle):
    with pytest.raises(Exception, match=needle):
        read_mat(_v5(tmp_path / "rig.mat"), parse_map(items))


def test_bad_map_syntax():
    with pytest.raises(DataFormatError, match="VAR=ROLE:UNIT"):
        parse_map(["Fe.Out.Acc"])
    with pytest.raises(DataFormatError, match="role 'wobble'"):
        parse_map(["x=wobble:m"])


def test_cli_info_lists_variables_and_reads_with_map(tmp_path):
    p = _v73(tmp_path / "rig.mat")
    res = runner.invoke(app, ["info", str(p)])
    assert res.exit_code == 0 and "Fe.Out.Acc" in res.stdout and "--map" in res.stdout
    res = runner.invoke(app, ["info", str(p), "--json", "--map", "Fe.Out.Acc[1]=acceleration:g",
                              "--map", "time=Fe.t"])
    assert res.exit_code == 0, res.stdout
    s = json.loads(res.stdout)
    assert s["files"][0]["recordings"][0]["channels"][0]["role"] == "acceleration"


def test_cli_fit_a_mat_decay(tmp_path):
    """An accelerometer decay saved from MATLAB: hid fit --map gives f_n without a mass."""
    t = np.arange(0, 8, 1 / FS)
    wn, z = 2 * np.pi * 4.0, 0.02
    a, wd = z * wn, wn * np.sqrt(1 - z * z)
    x = 2e-3 * np.exp(-a * t) * (np.cos(wd * t) + a / wd * np.sin(wd * t))
    v = -2e-3 * wn ** 2 / wd * np.exp(-a * t) * np.sin(wd * t)
    acc = -(2 * a * v + wn ** 2 * x) + np.random.default_rng(0).normal(0, 1e-3, len(t))
    p = tmp_path / "decay.mat"
    io.savemat(p, {"t": t, "acc": acc})
    res = runner.invoke(app, ["fit", str(p), "-o", str(tmp_path / "p.toml"), "--json",
                              "--map", "acc=acceleration:m/s^2", "--map", "mode=current-off"])
    assert res.exit_code == 0, res.stdout
    det = json.loads(res.stdout)["diagnostics"]["determined"]
    assert abs(det["f_n"]["value"] - 4.0) < 4 * det["f_n"]["std"]
    res = runner.invoke(app, ["fit", str(p), "-o", str(tmp_path / "q.toml")])
    assert res.exit_code == 2 and "--map" in (res.stdout + (res.stderr or ""))


def test_a_mat_file_without_roles_names_mapping_from_python_and_map_from_the_cli(tmp_path):
    p = _v73(tmp_path / "rig.mat")
    with pytest.raises(DataFormatError) as err:
        read_mat(p)
    msg = str(err.value)
    assert "give them with mapping" in msg and "mapping=['Fe.Out.Acc[1]=" in msg
    assert "--" not in msg
    # the example names the file's own variables and is accepted as written
    (rec,) = read(p, mapping=["Fe.Out.Acc[1]=acceleration:m/s^2", "time=Fe.t"]).recordings
    assert rec.channels[0].name == "Fe.Out.Acc[1]" and rec.channels[0].role == "acceleration"
    res = runner.invoke(app, ["fit", str(p), "-o", str(tmp_path / "p.toml")])
    assert res.exit_code == 2
    assert "give them with --map" in res.stderr and "--map time=Fe.t" in res.stderr
    assert "mapping" not in res.stderr
