"""A SIGTERM at the worst moment -- right after the temporary output is created, before
hid holds its name -- still leaves nothing behind (the window the SIGTERM hardening test
hit on a loaded CI machine: one run in many left ``.x.mcap.*.tmp``)."""

from __future__ import annotations

import os
import signal
import time

import pytest

from hid.io import fileio


class Terminated(Exception):
    pass


@pytest.fixture()
def raising_sigterm():
    def handler(*_):
        raise Terminated
    old = signal.signal(signal.SIGTERM, handler)
    yield
    signal.signal(signal.SIGTERM, old)


def _kill_after(make):
    """``make`` (the file or the folder), then a SIGTERM to this process at once."""
    def wrapped(*args, **kwargs):
        out = make(*args, **kwargs)
        os.kill(os.getpid(), signal.SIGTERM)
        return out
    return wrapped


def test_sigterm_right_after_creating_leaves_no_file(tmp_path, monkeypatch, raising_sigterm):
    monkeypatch.setattr(fileio, "_new_file", _kill_after(fileio._new_file))
    with pytest.raises(Terminated):
        with fileio.atomic_output(tmp_path / "x.mcap") as tmp:
            tmp.write_bytes(b"never finished")
            time.sleep(1.0)          # the signal is delivered before this ends
    assert list(tmp_path.iterdir()) == []


def test_sigterm_right_after_creating_leaves_no_folder(tmp_path, monkeypatch,
                                                        raising_sigterm):
    monkeypatch.setattr(fileio, "_new_dir", _kill_after(fileio._new_dir))
    with pytest.raises(Terminated):
        with fileio.atomic_dir(tmp_path / "csv") as tmp:
            (tmp / "a.csv").write_text("1\n")
            time.sleep(1.0)
    assert list(tmp_path.iterdir()) == []


def test_an_output_written_without_a_signal_is_in_place_with_the_umask(tmp_path):
    mask = os.umask(0o027)
    try:
        with fileio.atomic_output(tmp_path / "x.mcap") as tmp:
            tmp.write_bytes(b"done")
        with fileio.atomic_dir(tmp_path / "csv") as d:
            (d / "a.csv").write_text("1\n")
    finally:
        os.umask(mask)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["csv", "x.mcap"]
    assert (tmp_path / "x.mcap").stat().st_mode & 0o777 == 0o640   # 0666 less the umask
    assert (tmp_path / "csv").stat().st_mode & 0o777 == 0o750
