"""`hid report` on the command line: output written, bad input is one line and exit 2."""

from typer.testing import CliRunner

from hid.cli.main import app

runner = CliRunner()


def test_cli_writes_html_and_prints_its_path(fit_files, tmp_path):
    params, _ = fit_files
    out = tmp_path / "r.html"
    res = runner.invoke(app, ["report", str(params), "-o", str(out)])
    assert res.exit_code == 0, res.output
    assert res.stdout.strip() == str(out)
    assert out.read_text(encoding="utf-8").startswith("<!DOCTYPE html>")


def test_cli_refuses_to_overwrite(fit_files, tmp_path):
    params, _ = fit_files
    out = tmp_path / "r.pdf"
    out.write_text("keep", encoding="utf-8")
    res = runner.invoke(app, ["report", str(params), "-o", str(out)])
    assert res.exit_code == 2 and "--force" in res.output and "Traceback" not in res.output
    assert out.read_text(encoding="utf-8") == "keep"


def test_cli_bad_inputs(tmp_path):
    missing = tmp_path / "nope.toml"
    res = runner.invoke(app, ["report", str(missing), "-o", str(tmp_path / "r.html")])
    assert res.exit_code == 2 and "nope.toml" in res.output and "Traceback" not in res.output
    wrong = tmp_path / "x.toml"
    wrong.write_text('schema = "something/9"\n', encoding="utf-8")
    res = runner.invoke(app, ["report", str(wrong), "-o", str(tmp_path / "r.html")])
    assert res.exit_code == 2 and "something/9" in res.output
    res = runner.invoke(app, ["report", str(wrong), "-o", str(tmp_path / "r.txt")])
    assert res.exit_code == 2 and "report.html or report.pdf" in res.output
    assert not (tmp_path / "r.html").exists()


def test_cli_corrupt_mcap_and_demo_onto_a_file(tmp_path):
    bad = tmp_path / "run.mcap"
    bad.write_bytes(b"\x89MCAP0\r\n" + b"\x00" * 64)
    res = runner.invoke(app, ["report", str(bad), "-o", str(tmp_path / "r.html")])
    assert res.exit_code == 2 and "run.mcap" in res.output and "Traceback" not in res.output
    assert not (tmp_path / "r.html").exists()
    afile = tmp_path / "notadir"
    afile.write_text("x", encoding="utf-8")
    res = runner.invoke(app, ["demo", "-o", str(afile)])
    assert res.exit_code == 2 and "not a folder" in res.output and "Traceback" not in res.output
