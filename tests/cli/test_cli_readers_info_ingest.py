"""`hid info` and `hid ingest` on good and bad input, through the real typer app."""

import json

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import Channel, Recording, Session
from hid.io.mcap import read_session
from hid.io.tdms_io import write_tdms

HEADER = "time [s],displacement [in],current [A]"


def _run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def _rows(n=30, fs=100.0):
    return [f"{k / fs!r},{np.sin(k / 3):.6f},{np.cos(k / 3):.6f}" for k in range(n)]


def _csv(d, rows, header=HEADER, name="r.csv"):
    p = d / name
    p.write_text("\n".join(["# mode: current", "# stimulus: random", header] + rows) + "\n")
    return p


def _good(d):
    return _csv(d, _rows(), name="good.csv")


def _tdms(d):
    rng = np.random.default_rng(0)
    rec = Recording("g", 100.0, [Channel("current", "current", rng.normal(size=4000), "A",
                                         "A")])
    return write_tdms(Session([rec]), d / "ok.tdms")


def _case_empty(d):
    (d / "e.csv").write_text("")
    return d / "e.csv", "empty file"


def _case_header_only(d):
    return _csv(d, []), "no data rows"


def _case_non_numeric(d):
    rows = _rows()
    rows[4] = "0.04,0.5,abc"
    return _csv(d, rows), r"line 8, column 'current \[A\]': 'abc' is not a number"


def _case_nan(d):
    rows = _rows()
    rows[5] = "0.05,nan,0.1"
    return _csv(d, rows), "column 'displacement'.*line 9.*NaN"


def _case_inf(d):
    rows = _rows()
    rows[5] = "0.05,0.1,-inf"
    return _csv(d, rows), "column 'current'.*line 9.*infinite"


def _case_backwards(d):
    rows = _rows()
    rows[9], rows[10] = rows[10], rows[9]
    return _csv(d, rows), "0.09 at line 14 goes backwards"


def _case_duplicate(d):
    rows = _rows()
    rows[9] = rows[8]
    return _csv(d, rows), "0.08 at line 13 duplicates"


def _case_jitter(d):
    rows = _rows()
    rows[7] = "0.0725," + rows[7].split(",", 1)[1]
    return _csv(d, rows), "non-uniform sampling.*0.25 sample periods.*--resample"


def _case_role(d):
    return (_csv(d, [r + ",3" for r in _rows()], header=HEADER + ",pressure [bar]"),
            "column 'pressure \\[bar\\]' has an unknown role")


def _case_unit(d):
    return (_csv(d, _rows(), header="time [s],displacement [ft],current [A]"),
            "unit 'ft' is not accepted.*use one of: m, mm")


def _case_truncated_tdms(d):
    raw = _tdms(d).read_bytes()
    (d / "cut.tdms").write_bytes(raw[: len(raw) // 2])
    return d / "cut.tdms", "truncated TDMS"


def _case_corrupted_tdms(d):
    raw = bytearray(_tdms(d).read_bytes())
    raw[:4] = b"JUNK"
    (d / "bad.tdms").write_bytes(bytes(raw))
    return d / "bad.tdms", "not a readable TDMS"


def _case_missing(d):
    return d / "missing.csv", "no such file"


CASES = [_case_empty, _case_header_only, _case_non_numeric, _case_nan, _case_inf,
         _case_backwards, _case_duplicate, _case_jitter, _case_role, _case_unit,
         _case_truncated_tdms, _case_corrupted_tdms, _case_missing]


def _assert_clean_failure(result, path, pattern):
    import re

    assert result.exit_code == 2, (result.exit_code, result.output)
    assert "Traceback" not in result.output
    assert result.stdout == ""
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert lines[0].startswith("error: ") and str(path) in lines[0]
    assert re.search(pattern, lines[0]), (pattern, lines[0])


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.__name__[6:])
def test_info_bad_input(tmp_path, case):
    path, pattern = case(tmp_path)
    _assert_clean_failure(_run("info", path), path, pattern)


@pytest.mark.parametrize("case", CASES, ids=lambda c: c.__name__[6:])
def test_ingest_bad_input_leaves_nothing_behind(tmp_path, case):
    path, pattern = case(tmp_path)
    good = _good(tmp_path)
    out_dir = tmp_path / "out"
    out_dir.mkdir()
    result = _run("ingest", good, path, "-o", out_dir / "s.mcap")
    _assert_clean_failure(result, path, pattern)
    assert list(out_dir.iterdir()) == []


def test_ingest_resample_works_and_says_so(tmp_path):
    path, _ = _case_jitter(tmp_path)
    out = tmp_path / "s.mcap"
    result = _run("ingest", path, "-o", out, "--resample", "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert any("resampled" in p for p in summary["problems"])
    assert "resampled" in result.stderr
    rec = read_session(out).recordings[0]
    assert rec.fs == pytest.approx(100.0) and any("resampled" in p for p in rec.problems)


def test_clipped_signal_is_a_problem_in_info_not_an_error(tmp_path):
    t = np.arange(1000) / 1000.0
    x = np.clip(np.sin(2 * np.pi * 4 * t), -0.7, 0.7)
    rows = [f"{a!r},{b!r},0.0" for a, b in zip(t.tolist(), x.tolist(), strict=True)]
    p = _csv(tmp_path, rows)
    result = _run("info", p)
    assert result.exit_code == 0, result.output
    assert "problem: " in result.stdout and "clipped or saturated" in result.stdout
    js = json.loads(_run("info", p, "--json").stdout)
    assert any("'displacement' looks clipped" in q for q in js["problems"])


def test_info_json_describes_the_file(tmp_path):
    p = _good(tmp_path)
    result = _run("info", p, "--json")
    assert result.exit_code == 0 and result.stderr == ""
    rec = json.loads(result.stdout)["files"][0]["recordings"][0]
    assert (rec["mode"], rec["stimulus"], rec["fs"], rec["n_samples"]) == ("current", "random",
                                                                           100.0, 30)
    ch = {c["role"]: c for c in rec["channels"]}
    assert ch["displacement"]["original_unit"] == "in"
    assert ch["displacement"]["max"] == pytest.approx(max(np.sin(np.arange(30) / 3)) * 0.0254,
                                                      rel=1e-6)


def test_ingest_writes_and_refuses_to_overwrite(tmp_path):
    p = _good(tmp_path)
    out = tmp_path / "s.mcap"
    first = _run("ingest", p, "-o", out)
    assert first.exit_code == 0 and "wrote" in first.stdout and out.exists()
    before = out.read_bytes()
    again = _run("ingest", p, "-o", out)
    assert again.exit_code == 2 and "--force" in again.stderr
    assert out.read_bytes() == before
    assert _run("ingest", p, "-o", out, "--force").exit_code == 0


def test_help_shows_examples():
    for cmd in ("info", "ingest"):
        result = _run(cmd, "--help")
        assert result.exit_code == 0 and f"Example: hid {cmd} " in result.stdout


def test_ingest_mixed_formats_end_to_end(tmp_path):
    from hid.data.recording import FRF
    from hid.io.frf_io import write_zma
    from hid.io.lvm_io import write_lvm
    from hid.io.uff_io import write_uff

    rng = np.random.default_rng(5)
    rec = Recording("lvm run", 200.0, [Channel("force", "force", rng.normal(size=300), "N",
                                               "N")], mode="voltage")
    f = np.linspace(1, 100, 10)
    files = [_good(tmp_path), _tdms(tmp_path), write_lvm(rec, tmp_path / "r.lvm"),
             write_uff(Session([rec]), tmp_path / "r.uff"),
             write_zma(FRF(f, 3.6 + 0.5j * f, "current", "voltage", "voltage"),
                       tmp_path / "z.zma")]
    out = tmp_path / "all.mcap"
    result = _run("ingest", *files, "-o", out, "--json")
    assert result.exit_code == 0, result.output
    summary = json.loads(result.stdout)
    assert len(summary["recordings"]) == 4 and len(summary["frfs"]) == 1
    assert [i["path"] for i in summary["provenance"]["inputs"]] == [str(p) for p in files]
    back = read_session(out)
    assert np.array_equal(back.recordings[2]["force"], rec["force"])
    info = json.loads(_run("info", out, "--json").stdout)
    assert info["files"][0]["frfs"][0]["path"] == "ui_v"
