"""Issue 21: one registry of formats feeds detect_format, the help texts and the README."""

import re
from pathlib import Path

import pytest
from typer.testing import CliRunner

from hid.cli import cmd_info, cmd_ingest
from hid.cli.main import app
from hid.io import formats
from hid.io.readers import detect_format

ROOT = Path(__file__).resolve().parents[2]
runner = CliRunner()


def test_the_readme_table_is_the_registry():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    m = re.search(r"<!-- formats:start -->\n(.*?)\n<!-- formats:end -->", text, re.S)
    assert m, "README.md has no File formats table between the formats markers"
    assert m.group(1) == formats.markdown_table(), (
        "README's File formats table differs from hid.io.formats: paste "
        "hid.io.formats.markdown_table() between the markers")


def test_every_format_has_an_example_description_and_reader():
    assert len({f.name for f in formats.FORMATS}) == len(formats.FORMATS)
    for f in formats.FORMATS:
        assert f.description and f.example and callable(f.reader)
        assert all(e.startswith(".") and e == e.lower() for e in f.extensions)
        # an extension shared with an earlier format needs a sniff, or is the fallback
        shared = [g for g in formats.FORMATS if set(g.extensions) & set(f.extensions)]
        if len(shared) > 1 and f is not shared[-1]:
            assert f.sniff is not None, f.name


@pytest.mark.parametrize("module", [cmd_info, cmd_ingest])
def test_help_texts_name_every_format_from_the_registry(module):
    for f in formats.FORMATS:
        assert f.title in module.HELP, (module.NAME, f.title)


def test_help_is_printed_with_the_formats():
    res = runner.invoke(app, ["info", "--help"])
    assert res.exit_code == 0 and "Klippel" in res.stdout and "--fs" in res.stdout


@pytest.mark.parametrize("ext", sorted({e for f in formats.FORMATS for e in f.extensions
                                        if sum(e in g.extensions for g in formats.FORMATS)
                                        == 1}))
def test_an_extension_of_one_format_is_detected_without_opening(tmp_path, ext):
    p = tmp_path / f"missing{ext}"          # never opened: it does not exist
    assert detect_format(p) == next(f.name for f in formats.FORMATS if ext in f.extensions)


def test_an_unknown_extension_lists_the_registry(tmp_path):
    from hid.errors import DataFormatError

    with pytest.raises(DataFormatError, match=r"hid reads .*\.csv.*\.zma"):
        detect_format(tmp_path / "x.xyz")
