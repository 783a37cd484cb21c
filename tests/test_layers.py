"""hid's floors are import-linter contracts (pyproject.toml [tool.importlinter]), run here.

``lint-imports`` checks every import grimp finds (module level, inside functions, under
``if TYPE_CHECKING:``), direct and indirect. The contracts are run on the worktree's own
package, and, to show the check can fail, on copies of it with one forbidden import
added: a function-local import that climbs a floor, a type-only one, and a circle.
"""

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

import hid

PACKAGE = Path(hid.__file__).resolve().parent
ROOT = PACKAGE.parent
CONTRACTS = ("floors", "io-no-datasets", "models-no-stage", "data-ground-floor",
             "only-reports-draw", "no-cycles")


def lint(root: Path) -> tuple[int, dict[str, str], str]:
    """Run ``lint-imports`` (its console entry point) on the package under ``root`` with
    ``root/pyproject.toml``: (exit code, contract name -> KEPT/BROKEN, the output)."""
    env = {**os.environ, "PYTHONPATH": str(root)}
    code = "import sys; from importlinter.cli import lint_imports_command as m; sys.exit(m())"
    out = subprocess.run([sys.executable, "-c", code, "--no-cache", "--no-logo",
                          str(root / "pyproject.toml")], cwd=root, env=env,
                         capture_output=True, text=True, timeout=300)
    text = out.stdout + out.stderr
    verdicts = dict(re.findall(r"^(.+?) (KEPT|BROKEN)\b", text, re.MULTILINE))
    return out.returncode, verdicts, text


def names() -> dict[str, str]:
    """Contract id -> name, from the worktree's pyproject.toml."""
    import tomllib

    conf = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    return {c["id"]: c["name"] for c in conf["tool"]["importlinter"]["contracts"]}


def test_the_contracts_are_the_ones_this_test_names():
    import importlinter  # noqa: F401 - a test dependency (pyproject.toml [test]): no skip

    assert tuple(names()) == CONTRACTS


def test_hid_keeps_every_import_contract():
    rc, verdicts, text = lint(ROOT)
    assert rc == 0, text
    assert verdicts == {names()[c]: "KEPT" for c in CONTRACTS}, text


def _copy(tmp_path: Path) -> Path:
    shutil.copytree(PACKAGE, tmp_path / "hid",
                    ignore=shutil.ignore_patterns("__pycache__", "*.pyc", "examples",
                                                  "benchmarks"))
    shutil.copy(ROOT / "pyproject.toml", tmp_path / "pyproject.toml")
    return tmp_path


def _append(path: Path, code: str) -> None:
    path.write_text(path.read_text(encoding="utf-8") + "\n\n" + code + "\n", encoding="utf-8")


#: (module to change, code appended to it, the contracts it must break)
BREAKS = {
    "a function-local import from io up to the examples": (
        "io/csv_io.py",
        "def _climb():\n    from hid.datasets import synth\n\n    return synth",
        {"floors", "io-no-datasets", "no-cycles"}),
    "a type-only import from the data types up to the physics": (
        "data/recording.py",
        "from typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n"
        "    from hid.models.electromagnetic import EMActuator",
        {"floors", "data-ground-floor", "no-cycles"}),
    "the result base importing the report to draw itself": (
        "result.py",
        "def _draw(r):\n    from hid.reports.results import figures\n\n    return figures(r)",
        {"floors", "no-cycles"}),
    "matplotlib outside the reports": (
        "simulation/metrics.py",
        "def _fig():\n    import matplotlib.pyplot as plt\n\n    return plt.figure()",
        {"only-reports-draw"}),
}


@pytest.mark.parametrize("case", list(BREAKS))
def test_a_forbidden_import_breaks_its_contracts(tmp_path, case):
    module, code, broken = BREAKS[case]
    root = _copy(tmp_path)
    _append(root / "hid" / module, code)
    rc, verdicts, text = lint(root)
    want = {names()[c]: "BROKEN" if c in broken else "KEPT" for c in CONTRACTS}
    assert rc != 0, text
    assert verdicts == want, text
