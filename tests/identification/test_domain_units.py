"""A loudspeaker fit speaks Thiele–Small in data-sheet units (issue 21 item 3).

The driver is written HERE from the textbook circuit (Small 1972): Z(w) = Re + j w Le +
Bl^2 / (j w Mms + Rms + 1 / (j w Cms)), measured free and with an 8 g added mass, with
0.3 % complex noise. hid's shown numbers (table, --json, report) must equal its SI
numbers converted in this test (Le H -> mH x1e3, Mms kg -> g x1e3, Cms m/N -> mm/N x1e3,
Vas m^3 -> L x1e3), to the printed digits; the SI numbers must be the driver's within
the fit's spread; the parameter file stays SI; G_c, G_v and the c_m / K_d split are not
rows but one "not measured" line.
"""

import json
import re

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import FRF
from hid.io.frf_io import write_zma

RE, LE, BL, MMS, CMS, RMS = 6.2, 0.45e-3, 7.1, 16e-3, 0.9e-3, 1.9
SD = 132e-4                       # m^2
RHO_C2 = 1.204 * 343.2 ** 2       # air at 20 degC (Pa)
ADDED = 8e-3
#: the displayed value equals the converted SI value to the 6 printed digits
PRINTED = 5e-6
#: the SI fit recovers the circuit's value within this (0.3 % noise, 2 curves)
TRUTH_TOL = {"fs": 0.005, "Re": 0.005, "Bl": 0.02, "Mms": 0.03, "Cms": 0.03, "Qms": 0.05,
             "Qes": 0.02, "Vas": 0.03}
LAB = {"Le": (1e3, "mH"), "Mms": (1e3, "g"), "Cms": (1e3, "mm/N"), "Vas": (1e3, "L")}
runner = CliRunner()


def impedance(f, added=0.0):
    s = 2j * np.pi * f
    return RE + s * LE + BL ** 2 / (s * (MMS + added) + RMS + 1 / (s * CMS))


def truth():
    ws = 1 / np.sqrt(MMS * CMS)
    return {"fs": ws / (2 * np.pi), "Re": RE, "Bl": BL, "Mms": MMS, "Cms": CMS,
            "Qms": ws * MMS / RMS, "Qes": ws * MMS * RE / BL ** 2,
            "Vas": RHO_C2 * SD ** 2 * CMS}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("ls")
    rng = np.random.default_rng(21)
    f = np.geomspace(5, 1000, 300)
    out = []
    for name, m in (("free", 0.0), ("m8g", ADDED)):
        z = impedance(f, m)
        z = z * (1 + 0.003 * (rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size))
                 / np.sqrt(2))
        out.append(write_zma(FRF(f, z, "current", "voltage", "voltage", name=name),
                             d / f"{name}.zma"))
    return d, out


def _fit(d, files, *extra):
    args = ["fit", *map(str, files), "--added-mass", "m8g.zma=8 g", "--sd", "132 cm^2",
            "--coil", "L", "--no-creep", *extra]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.stdout + (res.stderr or "")
    return res.stdout


@pytest.fixture(scope="module")
def outputs(files):
    d, fs = files
    si = json.loads(_fit(d, fs, "-o", str(d / "si.toml"), "--json", "--units", "si"))
    lab = json.loads(_fit(d, fs, "-o", str(d / "lab.toml"), "--json"))
    table = _fit(d, fs, "-o", str(d / "t.toml"), "--force")
    return d, si, lab, table


def test_si_values_are_the_circuits(outputs):
    _, si, _, _ = outputs
    ts = si["thiele_small"]
    for name, value in truth().items():
        assert ts[name]["value"] == pytest.approx(value, rel=TRUTH_TOL[name]), name
    assert ts["Le"]["value"] == pytest.approx(LE, rel=0.05)
    assert si["units"] == {"thiele_small": "si", "parameters": "si"}


def test_json_lab_equals_si_converted_here(outputs):
    _, si, lab, _ = outputs
    assert lab["units"]["thiele_small"] == "lab"
    for name, q in si["thiele_small"].items():
        if not isinstance(q, dict) or "value" not in q:
            continue
        k, unit = LAB.get(name, (1.0, q["unit"]))
        assert lab["thiele_small"][name]["unit"] == unit, name
        assert lab["thiele_small"][name]["value"] == pytest.approx(q["value"] * k, rel=1e-12)
        assert lab["thiele_small"][name]["std"] == pytest.approx(q["std"] * k, rel=1e-12)
    # the model parameters stay SI in the JSON, and are the same in both runs
    assert lab["parameters"]["m"]["unit"] == "kg"
    assert lab["parameters"]["m"]["value"] == pytest.approx(si["parameters"]["m"]["value"])


def _row(table, name):
    m = re.search(rf"^{name}\s+(\S+)\s+(\S+)\s+(\S+)", table, re.M)
    assert m, (name, table)
    return float(m.group(1)), m.group(3)


def test_table_speaks_thiele_small_in_data_sheet_units(outputs):
    _, si, _, table = outputs
    for name, q in si["thiele_small"].items():
        if not isinstance(q, dict) or "value" not in q:
            continue
        k, unit = LAB.get(name, (1.0, q["unit"]))
        value, shown_unit = _row(table, name)
        assert shown_unit == unit.split()[0], name
        assert value == pytest.approx(q["value"] * k, rel=PRINTED), name
    order = [m.group(1) for m in re.finditer(r"^(fs|Re|Le|Bl|Mms|Cms|Rms|Qms|Qes|Qts|Vas)\s",
                                             table, re.M)]
    assert order == ["fs", "Re", "Le", "Bl", "Mms", "Cms", "Rms", "Qms", "Qes", "Qts", "Vas"]


def test_unmeasured_parameters_are_one_line_not_rows(outputs):
    _, _, lab, table = outputs
    for name in ("G_c", "G_v", "c_m", "K_d"):
        assert not re.search(rf"^\s*{name}\s", table, re.M), name
    lines = [x for x in table.splitlines() if x.startswith("not measured:")]
    assert len(lines) == 1 and "G_c, G_v" in lines[0] and "c_m and K_d" in lines[0]
    assert "current-mode" not in "\n".join(x for x in table.splitlines()
                                           if x.startswith("identifiability"))
    assert any("G_c, G_v" in x for x in lab["not_measured"])


def test_parameter_file_stays_si(outputs):
    from hid.io.paramfile import read_params

    d, si, _, _ = outputs
    ps = read_params(d / "lab.toml")
    assert ps.parameters["m"].unit == "kg" and ps.parameters["L"].unit == "H"
    assert ps["m"] == pytest.approx(si["thiele_small"]["Mms"]["value"], rel=1e-9)
    assert ps.diagnostics["thiele_small"]["Le"]["unit"] == "H"


def test_report_table_in_data_sheet_units_with_si_beside(outputs):
    from hid.identification.fit_types import ThieleSmall
    from hid.reports.document import Section, Table
    from hid.reports.fit_section import add_thiele_small

    _, si, _, _ = outputs
    ts = ThieleSmall.from_dict(si["thiele_small"])
    sec = Section("fit")
    add_thiele_small(sec, ts)
    (tab,) = [b for b in sec.blocks if isinstance(b, Table)]
    rows = {r[0]: r for r in tab.rows}
    assert rows["Mms"][3] == "g" and rows["Cms"][3] == "mm/N" and rows["Vas"][3] == "L"
    assert rows["Le"][3] == "mH"
    assert float(rows["Mms"][1]) == pytest.approx(ts["Mms"].value * 1e3, rel=1e-3)
    assert rows["Mms"][6].endswith(" kg")


def test_units_option_rejects_other_words(files):
    d, fs = files
    res = runner.invoke(app, ["fit", *map(str, fs), "-o", str(d / "x.toml"), "--units",
                              "imperial"])
    assert res.exit_code == 2
    text = res.stdout + (res.stderr or "")
    assert "Traceback" not in text and "units" in text
    assert not (d / "x.toml").exists()


def test_report_of_the_fit_has_no_rows_or_advice_about_what_was_not_measured(files):
    from hid.identification.fit import fit
    from hid.reports.document import Paragraph, Table
    from hid.reports.results import result_section

    _, fs = files
    r = fit([str(p) for p in fs], added_mass={"m8g.zma": ADDED}, sd=SD, coil="L",
            creep=False)
    sec = result_section(r)
    params = next(b for b in sec.blocks if isinstance(b, Table)
                  and b.header[:2] == ["name", "meaning"])
    names = {row[0] for row in params.rows}
    assert {"m", "Bl", "k", "R", "L"} <= names and not names & {"G_c", "G_v", "c_m", "K_d"}
    paras = [b.text for b in sec.blocks if isinstance(b, Paragraph)]
    missing = [t for t in paras if t.startswith("not measured:")]
    assert len(missing) == 1 and "G_c, G_v" in missing[0]
    assert not any("current-mode" in t or "G_c" in t for t in paras if t not in missing)
