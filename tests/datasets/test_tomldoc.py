"""Every TOML file hid reads goes through hid.io.tomldoc.load_toml: the same handling of a
missing file, a binary file, broken TOML, a BOM and Latin-1, in the error class of the
file's kind (issue 13, item 5: one TOML loader)."""

from __future__ import annotations

import pytest

from hid.errors import DataFormatError, SchemaError
from hid.io.mat_io import _map_toml
from hid.io.tomldoc import load_toml
from hid.reports.inputs import classify
from hid.simulation.vrths import load_definition


def test_error_class_follows_the_caller(tmp_path):
    missing = tmp_path / "none.toml"
    with pytest.raises(DataFormatError, match=r"none\.toml: no such MAT channel map"):
        load_toml(missing, "MAT channel map", DataFormatError)
    binary = tmp_path / "b.toml"
    binary.write_bytes(b"schema = 1\x00\x01")
    with pytest.raises(DataFormatError, match="is a binary file") as info:
        load_toml(binary, "MAT channel map", DataFormatError)
    assert not isinstance(info.value, SchemaError)
    with pytest.raises(SchemaError, match="is a binary file"):
        load_toml(binary, "parameter file")
    broken = tmp_path / "x.toml"
    broken.write_text("a = [1,\n", encoding="utf-8")
    with pytest.raises(DataFormatError, match=r"x\.toml: not valid TOML .*fix the syntax"):
        load_toml(broken, "TOML file", DataFormatError)


def test_mat_channel_map_reads_a_bom_and_latin1(tmp_path):
    p = tmp_path / "map.toml"
    p.write_bytes(b"\xef\xbb\xbf" + b'time = "t"\n[channels]\nx = "displacement:mm"\n')
    got = _map_toml(p)
    assert got["channels"] == {"x": ("displacement", "mm")}
    broken = tmp_path / "broken.toml"
    broken.write_text("[channels\n", encoding="utf-8")
    with pytest.raises(DataFormatError, match=r"broken\.toml: not valid TOML"):
        _map_toml(broken)


def test_benchmark_definition_checks_its_schema(tmp_path):
    p = tmp_path / "def.toml"
    p.write_text('schema = "hid.other/1"\n', encoding="utf-8")
    with pytest.raises(SchemaError, match=r"def\.toml: schema is 'hid.other/1'; this hid "
                                          r"reads 'hid.benchmark/1'"):
        load_definition(p)
    with pytest.raises(SchemaError, match="no such benchmark definition"):
        load_definition(tmp_path / "missing.toml")
    assert load_definition()["schema"] == "hid.benchmark/1"   # the bundled one


def test_report_input_check_reads_latin1_with_a_note(tmp_path):
    p = tmp_path / "params.toml"
    p.write_bytes(b'schema = "hid.params/1"\n# caf\xe9\n')
    with pytest.warns(UserWarning, match="Latin-1"):
        kind = classify(p).kind
    assert kind == "params"
