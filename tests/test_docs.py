"""The documentation site builds with no warnings, and what it shows works (issue 21).

* ``mkdocs build --strict`` (mkdocs-material, mkdocstrings from the docstrings) fails on
  any warning: a broken link, a docstring parameter that is not in the signature, a
  reference to a function that moved.
* Every ``python`` block of a user-guide page runs, page by page in a fresh process, as a
  reader would paste it; the blocks assert hid's answers against closed forms.
* Every ``hid ...`` command shown in the docs, the README and CONTRIBUTING names only
  options its command accepts (the parser, read at test time).
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest
import typer

from hid.cli.main import app

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
PAGES = sorted(DOCS.rglob("*.md"))
GUIDES = sorted((DOCS / "guide").glob("*.md")) + [DOCS / "index.md"]
SHOWN = PAGES + [ROOT / "README.md", ROOT / "CONTRIBUTING.md"]
#: every python block of one page must finish within this (they fit, design, simulate)
PAGE_TIMEOUT_S = 600


def _blocks(path: Path, lang: str) -> list[str]:
    return re.findall(rf"```{lang}\n(.*?)```", path.read_text(encoding="utf-8"), re.S)


def test_the_site_builds_without_warnings(tmp_path):
    env = dict(os.environ, NO_MKDOCS_2_WARNING="1")
    out = subprocess.run([sys.executable, "-m", "mkdocs", "build", "--strict", "-d",
                          str(tmp_path / "site")], cwd=ROOT, env=env, capture_output=True,
                         text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-3000:]
    ref = (tmp_path / "site" / "reference" / "identification" / "index.html").read_text()
    assert "Fit one physical parameter set" in ref     # fit()'s own docstring, rendered
    assert (tmp_path / "site" / "guide" / "loudspeaker" / "index.html").exists()


@pytest.mark.parametrize("page", GUIDES, ids=lambda p: p.stem)
def test_the_guide_examples_run(page, tmp_path):
    code = "\n".join(_blocks(page, "python"))
    assert code, f"{page.name} shows no Python example"
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=PAGE_TIMEOUT_S)
    assert out.returncode == 0, out.stderr[-3000:]


def _commands(text: str) -> list[list[str]]:
    """The ``hid`` command lines of the shell blocks (continuations joined, comments cut)."""
    out = []
    for block in re.findall(r"```(?:bash|sh|console)\n(.*?)```", text, re.S):
        for line in block.replace("\\\n", " ").splitlines():
            for part in re.split(r"&&|;|\|", line):
                words = shlex.split(part, comments=True)
                if words and words[0] == "hid":
                    out.append(words)
    return out


def _unknown_options(words: list[str]) -> list[str]:
    root = typer.main.get_command(app)
    cmd = root.commands.get(words[1]) if len(words) > 1 else None
    if cmd is None:
        return [f"no command {words[1:2]}"]
    known = {o for p in cmd.params if p.param_type_name == "option"
             for o in p.opts + p.secondary_opts}
    known |= {"--help"}
    return [w.split("=")[0] for w in words[2:]
            if w.startswith("-") and w.split("=")[0] not in known]


def test_the_option_checker_can_fail():
    assert _unknown_options(["hid", "fit", "x.csv", "--no-such-flag"]) == ["--no-such-flag"]
    assert _unknown_options(["hid", "fitt"]) == ["no command ['fitt']"]
    assert _unknown_options(["hid", "fit", "x.csv", "--band", "1:2", "-o", "p.toml"]) == []


@pytest.mark.parametrize("page", SHOWN, ids=lambda p: str(p.relative_to(ROOT)))
def test_every_command_shown_is_accepted(page):
    bad = {" ".join(c): _unknown_options(c) for c in _commands(page.read_text("utf-8"))}
    assert not {k: v for k, v in bad.items() if v}
