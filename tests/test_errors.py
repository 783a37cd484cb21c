"""Errors keep what is wrong apart from the argument that fixes it: the library's message
names the Python argument, the CLI's the flag."""

import json

import pytest
import typer
from typer.testing import CliRunner

from hid.cli.common import handle_errors, print_json, warn
from hid.errors import Advice, DesignError, Fix, HidError, joined

KNOWN = Fix("known", "{'K_d': VALUE}", "K_d=VALUE", "give it with")


def test_message_names_the_python_argument():
    exc = HidError("parameter K_d is stuck at its lower bound (0)", fix=KNOWN)
    assert str(exc) == ("parameter K_d is stuck at its lower bound (0); "
                        "give it with known={'K_d': VALUE}")


def test_cli_message_names_the_flag():
    exc = DesignError("no specimen stiffness", fixes=[Fix("stiffness", "4028", text="give"),
                                                      Fix("params_in", "p.toml", text="use")])
    assert exc.cli_message({"params_in": "--params"}) == \
        "no specimen stiffness; give --stiffness 4028 or use --params p.toml"
    assert str(exc) == "no specimen stiffness; give stiffness=4028 or use params_in=p.toml"
    assert isinstance(exc, ValueError)  # the builtin base still catches it


def test_plain_message_is_unchanged():
    assert str(HidError("a: b")) == "a: b" and HidError("a: b").cli_message() == "a: b"


def test_cli_prints_the_flag_form_in_one_line_exit_2():
    app = typer.Typer()

    @app.command()
    @handle_errors
    def run() -> None:
        raise HidError("parameter K_d is\nstuck", fix=KNOWN)

    res = CliRunner().invoke(app, [])
    assert res.exit_code == 2
    assert res.output.strip() == "error: parameter K_d is stuck; give it with --known K_d=VALUE"


def test_a_boolean_switch_is_the_bare_flag():
    exc = HidError("flagged UNSTABLE", fix=Fix("allow_unstable", "True", text="or pass"))
    assert str(exc) == "flagged UNSTABLE; or pass allow_unstable=True"
    assert exc.cli_message() == "flagged UNSTABLE; or pass --allow-unstable"


# -- warnings carry fixes too (hid.errors.Advice) ------------------------------------------
BAND = Fix("band", "(LO, HI)", "LO:HI", "")


def test_advice_is_a_string_in_python_words_and_has_cli_words():
    a = Advice("two modes; give ", BAND, " around one")
    assert isinstance(a, str) and a == "two modes; give band=(LO, HI) around one"
    assert a.cli_message() == "two modes; give --band LO:HI around one"
    assert "band" in a and a.startswith("two")              # used as a string elsewhere


def test_joining_advice_keeps_both_wordings():
    a = "decay 1: " + Advice("give ", BAND) + "; not used"
    assert type(a) is Advice and a == "decay 1: give band=(LO, HI); not used"
    assert a.cli_message() == "decay 1: give --band LO:HI; not used"
    j = joined("; ", ["plain", a])
    assert j == "plain; " + str(a) and j.cli_message() == "plain; " + a.cli_message()
    err = HidError("see the warnings: ", j)
    assert str(err) == "see the warnings: " + str(j)
    assert err.cli_message() == "see the warnings: " + j.cli_message()


def test_fix_wordings_switches_subscripts_other_commands_and_own_flags():
    off = Fix("converters", "False", text="pass")
    assert (off.python(), off.cli()) == ("pass converters=False", "pass --no-converters")
    sub = Fix("known", "['R']", "R", "", sep="")
    assert (sub.python(), sub.cli()) == ("known['R']", "--known R")
    other = Fix("stiffness", "4028", text="redesign with", command="design")
    assert other.python() == "redesign with design(stiffness=4028)"
    assert other.cli() == "redesign with hid design --stiffness 4028"
    own = Fix("steps", "N", text="", command="hid.limits.raised", flag="--max-steps")
    assert (own.python(), own.cli()) == ("hid.limits.raised(steps=N)", "--max-steps N")


def test_advice_survives_copies_and_pickling():
    import copy
    import pickle

    a = Advice("give ", BAND)
    for b in (copy.deepcopy(a), pickle.loads(pickle.dumps(a))):
        assert b == a and b.cli_message() == a.cli_message()


def test_cli_prints_a_library_warning_and_its_json_in_flag_words():
    app = typer.Typer()

    @app.command()
    @handle_errors
    def run() -> None:
        warn(Advice("two modes; give ", BAND))
        print_json({"warnings": [Advice("give ", BAND)]})

    res = CliRunner().invoke(app, [])
    assert res.exit_code == 0
    assert "warning: two modes; give --band LO:HI" in res.stderr
    assert json.loads(res.stdout) == {"warnings": ["give --band LO:HI"]}


def test_a_library_limit_names_the_python_call_and_the_cli_the_flag():
    from hid.limits import check_count

    with pytest.raises(HidError) as err:
        check_count("steps", 1e12, "the run")
    assert "hid.limits.raised(steps=N)" in str(err.value) and "--" not in str(err.value)
    assert err.value.cli_message().endswith("raise the limit with --max-steps N")


# -- what a command of the command line writes names flags, what Python writes arguments --

def test_worded_follows_the_cli_context():
    from hid.data.finite import clean
    from hid.errors import cli_wording, worded
    from hid.io.mcap.schema import json_record  # MCAP metadata (a run's warnings)
    from hid.reports.document import Section

    a = Advice("Vas needs the cone area (", Fix("sd", "AREA", text="give"), ")")
    assert worded(a) == "Vas needs the cone area (give sd=AREA)"
    assert clean({"notes": [a]}) == {"notes": ["Vas needs the cone area (give sd=AREA)"]}
    with cli_wording({}):
        assert worded(a) == "Vas needs the cone area (give --sd AREA)"
        got = clean({"notes": [a]})["notes"][0]
        assert got == "Vas needs the cone area (give --sd AREA)" and type(got) is str
        sec = Section("s").para(a, "note").table(["h"], [[a]])
        assert sec.blocks[0].text == got and sec.blocks[1].rows == [[got]]
        assert worded("plain text") == "plain text"
        assert "--sd AREA" in json_record({"warnings": [a]})["json"]
    assert "sd=AREA" in json_record({"warnings": [a]})["json"]
    assert worded(a) == "Vas needs the cone area (give sd=AREA)"   # the context is gone


def test_parameter_file_from_the_cli_names_flags_from_python_arguments(tmp_path):
    """The bundled session's impedance data give a Thiele-Small note asking for the cone
    area: ``hid fit`` writes it as --sd, ``FitResult.write`` as sd=."""
    import hid
    from hid.cli.main import app
    from hid.datasets import example_session_path

    cli_file, py_file = tmp_path / "cli.toml", tmp_path / "py.toml"
    res = CliRunner().invoke(app, ["fit", str(example_session_path()), "-o", str(cli_file)])
    assert res.exit_code == 0, res.output
    hid.fit([example_session_path()]).write(py_file)
    cli_text, py_text = cli_file.read_text(), py_file.read_text()
    assert "give --sd AREA" in cli_text and "sd=AREA" not in cli_text
    assert "give sd=AREA" in py_text and "--sd" not in py_text
