"""`hid fit --plant transfer` (issue 22): an FRF of measured displacement over the command
-> a hid.transfer/1 file that `hid design --transfer-system` designs on.

The FRF is generated HERE from the vRTHS benchmark's nominal plant (the values of
hid/datasets/benchmarks/vrths/benchmark.toml, the block diagram of Silva et al. 2020 written
out with numpy polynomials: valve a1b0/(s^2+b1 s+b2), actuator 1/(s+a3) with the
control-structure interaction a2 s xm, specimen 1/(me s^2+ce s+ke), inner unity loop with
the extra gain g), with 0.5 % complex noise per line.
"""

import json
import tomllib

import numpy as np
import pytest
from typer.testing import CliRunner

from hid.cli.main import app
from hid.data.recording import FRF
from hid.io.frf_io import write_frf_csv

A1B0, A2, A3, B1, B2, G = 2.1283e13, 4.2297e6, 3.3, 425.0, 9.9976e4, 1.0261
ME, KE, ZETA_E = 29.13, 1.19e6, 0.0097
CE = 2 * ZETA_E * np.sqrt(KE * ME)
NOISE = 0.005
#: the fitted xm/u within 2 % of the plant's on every fitted line (4 noise sigmas)
RESPONSE_TOL = 0.02
#: the slow poles and the DC gain within 2 % (valve pole pair and actuator pole)
POLE_TOL = 0.02
runner = CliRunner()


def plant_tf():
    V, S = np.array([1.0, B1, B2]), np.array([ME, CE, KE])
    den = np.polyadd(np.polyadd(np.polymul(np.polymul(V, [1.0, A3]), S),
                                A2 * np.polymul([1.0, 0.0], V)), [A1B0])
    return np.array([G * A1B0]), den


def response(f):
    num, den = plant_tf()
    s = 2j * np.pi * f
    return np.polyval(num, s) / np.polyval(den, s)


@pytest.fixture(scope="module")
def fitted(tmp_path_factory):
    d = tmp_path_factory.mktemp("tr")
    f = np.geomspace(0.5, 200.0, 250)
    rng = np.random.default_rng(22)
    e = rng.standard_normal(f.size) + 1j * rng.standard_normal(f.size)
    h = response(f) * (1 + NOISE * e / np.sqrt(2))
    src = write_frf_csv(FRF(f, h, "stimulus", "displacement", "voltage", name="xm_u"),
                        d / "xm_u.csv")
    out = d / "transfer.toml"
    res = runner.invoke(app, ["fit", str(src), "--plant", "transfer", "-o", str(out),
                              "--known", f"me={ME}", "--known", f"ce={CE}", "--known",
                              f"ke={KE}", "--json"])
    assert res.exit_code == 0, res.stdout + (res.stderr or "")
    return d, f, out, json.loads(res.stdout)


def test_written_file_reads_back_and_matches_the_plant(fitted):
    from hid.io.transferfile import read_transfer

    _, f, out, s = fitted
    doc = tomllib.loads(out.read_text())
    assert doc["schema"] == "hid.transfer/1" and doc["kind"] == "tf"
    assert doc["specimen"] == pytest.approx({"me": ME, "ce": CE, "ke": KE})
    ts = read_transfer(out)
    rel = np.abs(ts.response(f) / response(f) - 1)
    assert rel.max() < RESPONSE_TOL, rel.max()
    # fe = (me s^2 + ce s + ke) xm through the written specimen
    s_ = 2j * np.pi * f
    fe = ts.response(f, row=1)
    np.testing.assert_allclose(fe, (ME * s_ ** 2 + CE * s_ + KE) * ts.response(f),
                               rtol=1e-8)
    num, den = np.array(doc["num"]), np.array(doc["den"])
    assert np.polyval(num, 0) / np.polyval(den, 0) == pytest.approx(
        G * A1B0 / plant_tf()[1][-1], rel=POLE_TOL)


def test_the_slow_poles_are_the_plants(fitted):
    """Below 200 Hz the fit sees the poles under ~100 Hz; each is within 2 %."""
    _, _, out, s = fitted
    want = np.roots(plant_tf()[1])
    want = want[np.abs(want) < 2 * np.pi * 100]
    got = np.array([complex(p["re"], p["im"]) for p in s["poles"]])
    for w in want:
        assert np.min(np.abs(got - w)) / abs(w) < POLE_TOL, (w, got)
    assert sum(o["chosen"] for o in s["orders"]) == 1


def test_hid_design_transfer_system_works_on_the_written_file(fitted):
    d, _, out, _ = fitted
    res = runner.invoke(app, ["design", "--transfer-system", str(out), "--json"])
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 0, text
    s = json.loads(res.stdout)
    assert "UNSTABLE" not in text
    assert s["nominal"]["stable"] is True


def test_missing_specimen_is_one_line_with_a_working_command(tmp_path, fitted):
    d, _, _, _ = fitted
    res = runner.invoke(app, ["fit", str(d / "xm_u.csv"), "--plant", "transfer", "-o",
                              str(tmp_path / "t.toml")])
    text = res.stdout + (res.stderr or "")
    assert res.exit_code == 2 and "Traceback" not in text
    assert "--known me=29.13 --known ce=114.2 --known ke=1.19e6" in text
    assert not (tmp_path / "t.toml").exists()
