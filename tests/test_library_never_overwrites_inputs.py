"""From Python as from the command line, hid never writes over one of a result's own
input files, even with ``force=True``: the file stays byte for byte what it was."""

from __future__ import annotations

import shutil

import pytest

import hid
from hid.datasets import example_params_path, example_session_path
from hid.datasets.synth import synth
from hid.errors import HidError
from hid.io.designfile import write_design


@pytest.fixture()
def params(tmp_path):
    p = tmp_path / "params.toml"
    shutil.copy(example_params_path(), p)
    return p


def test_fit_result_refuses_its_input(tmp_path):
    session = tmp_path / "session.mcap"
    shutil.copy(example_session_path(), session)
    before = session.read_bytes()
    res = hid.fit([session])
    with pytest.raises(HidError, match=r"is the input .*session\.mcap.*even with force=True"):
        res.write(session, force=True)
    assert session.read_bytes() == before
    assert res.write(tmp_path / "p.toml").exists()      # another path is fine


def test_design_file_refuses_the_parameter_file(params):
    before = params.read_bytes()
    res = hid.design(params, stiffness=1000.0)
    with pytest.raises(HidError, match="is the input"):
        write_design(res, params, force=True)
    assert params.read_bytes() == before


def test_synth_refuses_its_parameter_file(params):
    before = params.read_bytes()
    with pytest.raises(HidError, match="is the input"):
        synth(params, params, force=True)
    assert params.read_bytes() == before
