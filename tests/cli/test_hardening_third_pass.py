"""The repros of issue 25 on the command line: each gives one ``error:`` line and exit
code 2 (or the right answer), never a hang, a traceback or an internal error."""

from __future__ import annotations

import math
import os
import threading
import time

import h5py
import numpy as np
import pytest
from scipy import io
from typer.testing import CliRunner

from hid.cli.main import app
from hid.datasets import example_params_path, example_structure_path

runner = CliRunner()
PARAMS = str(example_params_path())
STRUCT = str(example_structure_path())


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def one_error(res, *words):
    assert res.exit_code == 2, (res.exit_code, res.stdout, res.stderr)
    lines = [ln for ln in res.stderr.splitlines() if ln.startswith("error:")]
    assert len(lines) == 1 and "internal error" not in res.stderr, res.stderr
    for w in words:
        assert w in lines[0], lines[0]
    return lines[0]


class FifoWatch:
    """A FIFO, and a thread that opens it for writing whenever a reader has opened it (so
    a reader never blocks forever) and remembers that one did."""

    def __init__(self, path):
        self.path, self.opened, self._stop = path, False, threading.Event()
        os.mkfifo(path)
        self._thread = threading.Thread(target=self._watch, daemon=True)
        self._thread.start()

    def _watch(self):
        while not self._stop.is_set():
            try:
                fd = os.open(self.path, os.O_WRONLY | os.O_NONBLOCK)
            except OSError:   # ENXIO: no reader
                time.sleep(0.01)
                continue
            self.opened = True
            os.close(fd)

    def stop(self):
        self._stop.set()
        self._thread.join(timeout=5)


@pytest.mark.parametrize("name,args", [
    ("f.csv", ("fit", "{}", "-o", "{out}/p.toml")),
    ("f.csv", ("info", "{}")),
    ("f.csv", ("ingest", "{}", "-o", "{out}/s.mcap")),
    ("p.toml", ("design", "{}", "--stiffness", "4028", "-o", "{out}/d.toml")),
    ("s.toml", ("design", PARAMS, "--structure", "{}", "-o", "{out}/d.toml")),
    ("p.toml", ("simulate", "{}", "-o", "{out}/r.mcap")),
    ("d.toml", ("simulate", PARAMS, "--design", "{}", "-o", "{out}/r.mcap")),
    ("g.AT2", ("simulate", PARAMS, "--ground-motion", "{}", "-o", "{out}/r.mcap")),
    ("p.toml", ("report", "{}", "-o", "{out}/r.html")),
    ("p.toml", ("synth", "{}", "-o", "{out}/s.mcap")),
    ("f.mat", ("info", "{}")),
])
def test_a_fifo_is_refused_unopened(tmp_path, name, args):
    """``mkfifo f.csv; hid fit f.csv`` blocked forever: every file argument is checked
    as a regular file before anything opens or hashes it."""
    fifo = FifoWatch(tmp_path / name)
    try:
        res = run(*[a.format(fifo.path, out=tmp_path) for a in args])
    finally:
        fifo.stop()
    one_error(res, "FIFO", name)
    assert not fifo.opened, "the FIFO was opened"


def _mat_files(tmp_path):
    t = np.arange(200) / 1000.0
    v5 = tmp_path / "v5.mat"
    io.savemat(v5, {"Fe": {"t": t, "acc": np.sin(t)}})
    v73 = tmp_path / "v73.mat"
    with h5py.File(v73, "w") as f:
        f.create_group("Fe")["t"] = t[None, :]
    return v5, v73


@pytest.mark.parametrize("which", [0, 1])
@pytest.mark.parametrize("fraction", [0.05, 0.3, 0.6, 0.97])
def test_truncated_mat_is_one_line(tmp_path, which, fraction):
    src = _mat_files(tmp_path)[which]
    raw = src.read_bytes()
    cut = tmp_path / "cut.mat"
    cut.write_bytes(raw[:int(len(raw) * fraction)])
    one_error(run("info", cut), "cut.mat", "MATLAB")


def test_synth_csv_into_its_own_folder_is_one_message(tmp_path, monkeypatch):
    """``hid synth ... --csv . --force`` printed a raw Python tuple."""
    monkeypatch.chdir(tmp_path)
    res = run("synth", PARAMS, "-o", "s.mcap", "--csv", ".", "--force", "--fs", "200")
    assert res.exit_code == 0, res.stderr
    assert "('" not in res.stderr and (tmp_path / "s.mcap").exists()


def test_csv_folder_with_the_users_files_needs_force(tmp_path):
    d = tmp_path / "out"
    d.mkdir()
    (d / "notes.txt").write_text("mine")
    line = one_error(run("synth", PARAMS, "-o", tmp_path / "s.mcap", "--csv", d, "--fs",
                         "200"), "notes.txt", "hid did not write", "--force")
    assert "--csv" in line
    assert sorted(p.name for p in d.iterdir()) == ["notes.txt"]
    res = run("synth", PARAMS, "-o", tmp_path / "s.mcap", "--csv", d, "--fs", "200", "--force")
    assert res.exit_code == 0, res.stderr
    assert (d / "notes.txt").read_text() == "mine"
    # a folder only hid wrote into: its files need --force to be replaced, nothing else
    fresh = tmp_path / "fresh"
    assert run("synth", PARAMS, "-o", tmp_path / "s2.mcap", "--csv", fresh, "--fs",
               "200").exit_code == 0
    one_error(run("synth", PARAMS, "-o", tmp_path / "s3.mcap", "--csv", fresh, "--fs", "200"),
              "exists", "--force")


@pytest.mark.parametrize("delay", ["1000", "1e300"])
def test_design_delay_beyond_any_actuator(tmp_path, delay):
    one_error(run("design", PARAMS, "--stiffness", "4028", "--delay", delay, "-o",
                  tmp_path / "d.toml"), "--delay", "longer than 1 s")
    assert not (tmp_path / "d.toml").exists()


@pytest.mark.parametrize("edit,words", [
    (("masses = [3.502, 3.502, 3.502]", "masses = [1e-300, 3.502, 3.502]"), "1e-300 kg"),
    (("stiffnesses = [4028.0, 4028.0, 4028.0]", "stiffnesses = [0.0, 0.0, 0.0]"),
     "every stiffness is zero"),
])
@pytest.mark.parametrize("command", ["design", "simulate"])
def test_absurd_structures_are_refused(tmp_path, edit, words, command):
    text = open(STRUCT).read()
    assert edit[0] in text
    st = tmp_path / "st.toml"
    st.write_text(text.replace(*edit))
    out = tmp_path / ("d.toml" if command == "design" else "r.mcap")
    structure = ["--structure", st] if command == "design" else ["--set", f"structure.file={st}"]
    one_error(run(command, PARAMS, *structure, "-o", out), "st.toml", words)


def test_design_file_gain_far_outside_physics(tmp_path):
    des = tmp_path / "d.toml"
    assert run("design", PARAMS, "--stiffness", "4028", "-o", des).exit_code == 0
    text = des.read_text()
    big = tmp_path / "big.toml"
    big.write_text("\n".join("kp = 1e300" if ln.startswith("kp = ") else ln
                             for ln in text.splitlines()))
    one_error(run("simulate", PARAMS, "--design", big, "-o", tmp_path / "r.mcap"),
              "controller.kp", "far outside")


def test_duration_beyond_the_record_warns_what_was_done(tmp_path):
    res = run("simulate", PARAMS, "--set", f"structure.file={STRUCT}", "-o", tmp_path / "r.mcap",
              "--ground-motion", "sine:f=1,a=0.1,T=0.2", "--duration", "1e7")
    assert res.exit_code == 0, res.stderr
    assert "--duration = 1e+07 s is longer than the ground motion" in res.stderr
    assert "stops at 0.2 s" in res.stderr


@pytest.mark.parametrize("known,words", [("m=nan", "finite"), ("m=-2", "> 0")])
def test_known_value_out_of_range_names_it(tmp_path, known, words):
    from hid.datasets import example_session
    from hid.io.csv_io import write_recording_csv

    rec = example_session().recordings[0]
    p = tmp_path / "r.csv"
    write_recording_csv(rec, p)
    one_error(run("fit", p, "--known", known, "-o", tmp_path / "p.toml"), "--known", words)


def test_utf16_and_cr_only_csv_are_read(tmp_path):
    t = np.arange(40) / 100.0
    rows = [f"{a!r},{math.sin(a)!r}" for a in t.tolist()]
    for enc, eol in (("utf-16", "\n"), ("utf-8", "\r")):
        p = tmp_path / f"{enc}.csv"
        p.write_bytes(eol.join(["Time (s),displacement [mm]", *rows, ""]).encode(enc))
        res = run("info", p)
        assert res.exit_code == 0, res.stderr
        assert "40 samples" in res.stdout and "fs 100 Hz" in res.stdout
