"""The library speaks Python: no message outside hid/cli names a command-line flag.

A message names the Python argument (``band=(LO, HI)``); a :class:`hid.errors.Fix` holds
how the CLI spells it (``--band LO:HI``), so the string literals inside a ``Fix(...)`` call
are the CLI's words on purpose. Docstrings and comments may name flags (they document the
CLI); the allowlist holds the modules whose strings are genuinely command lines.
"""

import ast
import re
from pathlib import Path

import hid

ROOT = Path(hid.__file__).resolve().parent
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*")
#: module -> why its string literals may name flags
ALLOWED = {
    "pipeline.py": "the provenance of each step is the equivalent hid command line",
    "errors.py": "Fix.cli turns an argument into its flag ('--' + name, '--no-' + name)",
}


def _docstrings(tree: ast.AST) -> set[int]:
    out = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                out.add(id(body[0].value))
    return out


def _in_fix_calls(tree: ast.AST) -> set[int]:
    return {id(sub) for node in ast.walk(tree) if isinstance(node, ast.Call)
            and getattr(node.func, "id", getattr(node.func, "attr", None)) == "Fix"
            for sub in ast.walk(node)}


def flagged(path: Path) -> list[str]:
    """``line: text`` of each string literal in ``path`` that names a ``--flag``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip = _docstrings(tree) | _in_fix_calls(tree)
    return [f"{node.lineno}: {node.value!r}" for node in ast.walk(tree)
            if isinstance(node, ast.Constant) and isinstance(node.value, str)
            and id(node) not in skip and FLAG.search(node.value)]


def test_library_strings_name_no_flag():
    bad = {}
    for f in sorted(ROOT.rglob("*.py")):
        rel = f.relative_to(ROOT)
        if rel.parts[0] == "cli" or str(rel) in ALLOWED:
            continue
        if hits := flagged(f):
            bad[str(rel)] = hits
    assert not bad, f"name the Python argument (a Fix words it as a flag for the CLI): {bad}"


def test_the_guard_sees_a_flag_in_a_message_but_not_in_a_docstring_or_fix(tmp_path):
    f = tmp_path / "m.py"
    f.write_text('"""Use --band."""\n\ndef g():\n    """--band"""\n'
                 '    Fix("band", "(LO, HI)", "LO:HI --band x")\n'
                 '    raise E(f"{x}: give --band LO:HI")\n')
    assert flagged(f) == ["6: ': give --band LO:HI'"]


def test_the_allowlisted_strings_are_still_there():
    """An allowlist entry whose flags are gone must be removed."""
    for name in ALLOWED:
        assert flagged(ROOT / name), f"{name} no longer names flags: drop it from ALLOWED"
