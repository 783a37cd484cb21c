"""Issue 21, advice that works: every flag an advice text suggests is one the command's
parser accepts.

The advice is collected statically from hid/: every ``Fix(...)`` (worded as the CLI words
it, with :data:`hid.cli.common.FLAGS`) and every string constant of the command modules
that names a ``--flag``. The parsers are read at test time from ``hid.cli.main.app`` (typer
-> click), so a flag that disappears (``hid simulate``'s options moving to a plan file)
fails here at merge. Then the contradictions issue 21 lists are replayed end to end.
"""

import ast
import re
from pathlib import Path

import numpy as np
import pytest
import typer
from typer.testing import CliRunner

import hid
from hid.cli.common import FLAGS
from hid.cli.main import app
from hid.errors import Fix

ROOT = Path(hid.__file__).resolve().parent
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]*|(?<![\w-])-o\b")
FIELDS = ("argument", "value", "flag_value", "text", "command", "sep", "flag", "items")
#: the commands that read recordings with hid.read and name --map / --fs in their advice
READING = ("info", "ingest", "fit", "report")
runner = CliRunner()


def _options() -> dict[str, set[str]]:
    """Command name ('benchmark vrths' for a group's command) -> its option strings."""
    root = typer.main.get_command(app)
    out: dict[str, set[str]] = {}

    def walk(cmd, name: str) -> None:
        if getattr(cmd, "commands", None):      # a group (typer may ship its own click)
            for sub_name, sub in cmd.commands.items():
                walk(sub, f"{name} {sub_name}".strip())
        out[name] = {o for p in cmd.params for o in (*p.opts, *p.secondary_opts)}

    walk(root, "")
    return out


OPTIONS = _options()


def _fix_sites() -> list[tuple[str, int, Fix]]:
    """Every Fix(...) in hid/ whose argument is a constant, built with its constant fields
    (an f-string field becomes 'X')."""
    sites = []
    for f in sorted(ROOT.rglob("*.py")):
        tree = ast.parse(f.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Call) and getattr(
                    node.func, "id", getattr(node.func, "attr", None)) == "Fix"):
                continue
            given = dict(zip(FIELDS, node.args, strict=False))
            given.update({k.arg: k.value for k in node.keywords if k.arg})
            if not all(isinstance(given.get(k), ast.Constant | type(None))
                       for k in ("argument", "command", "flag")):
                continue
            vals = {k: (v.value if isinstance(v, ast.Constant) else "X") for k, v in given.items()}
            if "items" in given:   # a literal tuple of values, else one placeholder
                it = given["items"]
                vals["items"] = tuple(e.value for e in it.elts) if isinstance(it, ast.Tuple) \
                    and all(isinstance(e, ast.Constant) for e in it.elts) else ("X",)
            sites.append((str(f.relative_to(ROOT)), node.lineno, Fix(**vals)))
    return sites


SITES = _fix_sites()


def _flags(text: str) -> list[str]:
    return FLAG.findall(text)


def test_the_walk_finds_the_advice():
    assert len(SITES) > 50
    assert any(fx.argument == "mapping" for _, _, fx in SITES)
    assert "fit" in OPTIONS and "--band" in OPTIONS["fit"]


@pytest.mark.parametrize("site", SITES, ids=lambda s: f"{s[0]}:{s[1]}")
def test_every_fix_names_a_flag_the_parser_accepts(site):
    module, line, fx = site
    words = fx.cli(FLAGS)
    if module.startswith("simulation/") and not all(
            any(f in opts for opts in OPTIONS.values()) for f in _flags(words)):
        # raised inside a rehearsal: hid simulate words it with its own flags (plan keys)
        from hid.cli.cmd_simulate import sim_flags

        words = fx.cli(sim_flags())
        assert all(f in OPTIONS["simulate"] for f in _flags(words)), \
            f"{module}:{line}: '{words}': hid simulate has no {_flags(words)}"
        return
    for flag in _flags(words):
        if fx.command and not fx.flag:
            accepted = OPTIONS.get(fx.command.replace(".", " "), set())
            assert flag in accepted, f"{module}:{line}: '{words}': hid {fx.command} has no {flag}"
        else:
            assert any(flag in opts for opts in OPTIONS.values()), \
                f"{module}:{line}: '{words}': no command accepts {flag}"


def _reader_modules() -> set[str]:
    """The modules of hid/io that hid.io.readers.read reaches (their advice is shown by
    every command that reads recordings)."""
    names = {"readers", "formats", "csv_io", "csv_table", "frf_io", "impedance_text",
             "headers", "columnmap", "mat_io", "lvm_io", "tdms_io", "uff_io", "text",
             "inputfile"}
    return {f"io/{n}.py" for n in names if (ROOT / "io" / f"{n}.py").exists()}


READER_FLAGS = sorted({flag for module, _, fx in SITES if module in _reader_modules()
                       for flag in _flags(fx.cli(FLAGS))})


@pytest.mark.parametrize("command", READING)
def test_every_reading_command_accepts_the_readers_advice(command):
    assert {"--map", "--fs"} <= set(READER_FLAGS)
    missing = [f for f in READER_FLAGS if f not in OPTIONS[command]]
    assert not missing, f"hid {command} is told to use {missing} by the readers"


def test_simulate_words_the_readers_advice_as_plan_fields():
    """hid simulate reads --reference / measured recordings; the readers' --map / --fs
    advice is worded there as the plan fields excitation.map / excitation.fs."""
    from hid.cli.cmd_simulate import sim_flags

    words = [fx.cli(sim_flags()) for module, _, fx in SITES if module in _reader_modules()]
    assert any("--set excitation.map=" in w for w in words)
    assert any("--set excitation.fs=" in w for w in words)
    for w in words:
        assert all(f in OPTIONS["simulate"] for f in _flags(w)), w


def _cli_strings() -> list[tuple[str, int, str]]:
    out = []
    for f in sorted((ROOT / "cli").glob("cmd_*.py")):
        tree = ast.parse(f.read_text(encoding="utf-8"))
        doc = {id(n.body[0].value) for n in ast.walk(tree)
               if isinstance(n, ast.Module | ast.FunctionDef | ast.ClassDef) and n.body
               and isinstance(n.body[0], ast.Expr)}
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and isinstance(node.value, str) \
                    and id(node) not in doc and "--" in node.value and " " in node.value:
                out.append((f.name, node.lineno, node.value))
    return out


@pytest.mark.parametrize("item", _cli_strings(), ids=lambda s: f"{s[0]}:{s[1]}")
def test_every_command_line_in_a_command_module_parses(item):
    """A flag in a command module's text (help, example, error) belongs to that command,
    or to the command a 'hid NAME' before it names."""
    module, line, text = item
    own = command = module[len("cmd_"):-len(".py")]
    for token in re.split(r"(\bhid [a-z]+\b)", text):
        m = re.fullmatch(r"hid ([a-z]+)", token)
        if m:
            command = m.group(1) if m.group(1) in OPTIONS else own
            continue
        for flag in _flags(token):
            if flag in ("--help", "--version"):
                continue
            ok = flag in OPTIONS.get(command, set()) or flag in OPTIONS.get(own, set())
            assert ok, f"{module}:{line}: '{flag}' is not an option of hid {command}: {text!r}"


# -- the contradictions of issue 21, replayed ----------------------------------------------
def _mat(path):
    from scipy.io import savemat

    t = np.arange(400) / 1000.0
    savemat(path, {"Rig": {"time": t, "Acc": np.sin(2 * np.pi * 7 * t)}})
    return path


def test_a_mat_file_error_names_its_own_variables_and_ingest_takes_the_advice(tmp_path):
    p = _mat(tmp_path / "rig.mat")
    out = tmp_path / "rig.mcap"
    res = runner.invoke(app, ["ingest", str(p), "-o", str(out)])
    assert res.exit_code == 2
    err = res.stderr
    assert "Rig.Acc" in err and "Rig.time" in err and "Fe.Out" not in err
    m = re.search(r"e\.g\. (--map .*?)(?:;|$)", err.strip())
    assert m, err
    args = m.group(1).split()
    res = runner.invoke(app, ["ingest", str(p), "-o", str(out), *args])
    assert res.exit_code == 0, res.output
    (rec,) = hid.read(out).recordings
    assert rec.channels[0].role == "acceleration" and rec.fs == pytest.approx(1000.0)


def test_known_c_zero_is_accepted_as_the_advice_says():
    from hid.identification.joint_fit import stuck_advice

    words, fixes = stuck_advice("c")
    assert any(f.cli(FLAGS) == "give --known c=0" for f in fixes)
    from hid.cli.cmd_fit import _known_value
    from hid.identification.fit_args import _known_value as library_check

    assert _known_value("c", "0") == 0.0
    library_check("c", 0.0)          # no SchemaError


def test_band_advice_when_a_band_was_given_says_narrow_it():
    from types import SimpleNamespace

    from hid.identification.decay_checks import misfit

    t = np.arange(2000) / 1000.0
    clean = np.exp(-0.5 * t) * np.sin(2 * np.pi * 5 * t)
    data = clean + 0.2 * np.sin(2 * np.pi * 37 * t)
    d = SimpleNamespace(residual_rms=0.14, noise_rms=1e-4, data=data, fit=clean, t=t,
                        omega_d=2 * np.pi * 5, envelope_kind="exponential", explained=0.8,
                        f_d=5.0, zeta=0.016)
    given = " ".join(map(str, misfit(d, "rec", band=(1.0, 60.0))[0]))
    assert "the band 1-60 Hz given still passes it" in given and "narrow" in given
    free = " ".join(map(str, misfit(d, "rec")[0]))
    assert "around the mode of interest" in free
