"""Issue 2's bad parameter files, at the CLI: one line naming the key, exit 2, nothing written."""

import pytest
from typer.testing import CliRunner

from hid.cli.main import app

EDITS = {
    "schema": ('schema = "hid.params/1"', 'schema = "hid.params/9"', "schema"),
    "negative mass": ("value = 2.275", "value = -2.275", "parameters.m"),
}


@pytest.mark.parametrize("what", EDITS)
@pytest.mark.parametrize("command", [
    ["synth", "{p}", "-o", "{out}.mcap"],
    ["design", "{p}", "--stiffness", "4028", "-o", "{out}.toml"],
    ["simulate", "{p}", "-o", "{out}.mcap"],
    ["report", "{p}", "-o", "{out}.html"],
])
def test_bad_parameter_file(params, tmp_path, what, command):
    old, new, key = EDITS[what]
    bad = tmp_path / "bad.toml"
    bad.write_text(params.read_text().replace(old, new))
    out = tmp_path / "out"
    args = [a.format(p=bad, out=out) for a in command]
    res = CliRunner().invoke(app, args)
    text = res.output + (res.stderr if res.stderr_bytes is not None else "")
    assert res.exit_code == 2, text
    assert "Traceback" not in text
    # the error is one line (a 'progress:' line of a slow, piped run is not part of it)
    lines = [ln for ln in res.stderr.splitlines()
             if ln.strip() and not ln.startswith("progress: ")]
    assert len(lines) == 1 and key in lines[0] and str(bad) in lines[0], lines
    assert not any(p.name.startswith("out") for p in tmp_path.iterdir())
