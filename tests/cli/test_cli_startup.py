"""`hid --help` stays light: no numerical stack is imported to print help."""

import subprocess
import sys

HEAVY = ("numpy", "scipy", "pandas", "matplotlib", "nptdms", "pyuff", "mcap")


def test_help_does_not_import_the_numerical_stack():
    code = (
        "import sys\n"
        "from typer.testing import CliRunner\n"
        "from hid.cli.main import app\n"
        "r = CliRunner().invoke(app, ['--help'])\n"
        "assert r.exit_code == 0, r.output\n"
        "for sub in ['info', 'ingest', 'synth', 'fit', 'design', 'simulate', 'integrators',"
        " 'report', 'demo']:\n"
        "    r = CliRunner().invoke(app, [sub, '--help'])\n"
        "    assert r.exit_code == 0, (sub, r.output)\n"
        "    assert 'Example' in r.output, (sub, r.output)\n"
        f"print(','.join(m for m in {HEAVY!r} if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "", f"imported at --help time: {out.stdout.strip()}"


def test_version():
    out = subprocess.run([sys.executable, "-m", "hid", "--version"], capture_output=True,
                         text=True, check=True)
    import hid

    assert out.stdout.strip() == f"hid {hid.__version__}"
