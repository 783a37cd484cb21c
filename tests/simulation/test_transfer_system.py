"""Transfer systems from data: tf, ss, servo-hydraulic and the thesis's hydraulic form."""

from __future__ import annotations

from dataclasses import replace

import control
import numpy as np
import pytest

from hid.errors import SchemaError
from hid.io.transferfile import read_transfer
from hid.models.hydraulic import HydraulicActuator
from hid.models.transfer_system import transfer_from_dict
from hid.simulation import vrths as V

#: two realisations of one transfer function, evaluated exactly
RTOL = 1e-7
#: J of one run with two state-space realisations of the same plant (%, relative)
J_RTOL = 1e-6

F = np.geomspace(0.2, 300, 60)
ME, KE = 29.13, 1.19e6
CE = float(2 * 0.0097 * np.sqrt(KE * ME))
SPEC = {"me": ME, "ce": CE, "ke": KE}


def test_tf_file_round_trip_gives_the_same_run(tmp_path):
    defn = V.load_definition()
    model = V.CaseModel.build(defn, 1)
    num, den = model.plant.tf()
    p = tmp_path / "plant.toml"
    p.write_text('schema = "hid.transfer/1"\nkind = "tf"\n'
                 f"num = {list(map(float, num))}\nden = {list(map(float, den))}\n"
                 f"[specimen]\nme = {ME}\nce = {CE!r}\nke = {KE}\n")
    ts = read_transfer(p)
    np.testing.assert_allclose(ts.response(F), model.plant.response(F), rtol=RTOL)
    ctrl = V.read_controller(V.SAMPLE_CONTROLLER)
    ag = V.prepare_ground_motion(None, 0.4, model.h, 5.0)[0][:4096 * 15]
    quiet = V.Realism(converters=False, noise=False)
    a = V.run_case(model, ctrl, ag, defn, quiet)
    b = V.run_case(replace(model, transfer=ts), ctrl, ag, defn, quiet)
    for k in a.J:
        assert b.J[k] == pytest.approx(a.J[k], rel=J_RTOL)


def test_servohydraulic_kind_equals_the_model():
    ts = transfer_from_dict({"schema": "hid.transfer/1", "kind": "servohydraulic",
                             "a1b0": 2.1283e13, "a2": 4.2297e6, "a3": 3.3, "b1": 425.0,
                             "b2": 9.9976e4, "gain": 1.0261, "specimen": SPEC})
    model = V.CaseModel.build(V.load_definition(), 1)
    np.testing.assert_allclose(ts.response(F), model.plant.response(F), rtol=RTOL)
    fe = model.plant.response(F) * np.polyval([ME, CE, KE], 2j * np.pi * F)
    np.testing.assert_allclose(ts.response(F, row=1), fe, rtol=RTOL)


def test_thesis_hydraulic_form_against_block_diagram():
    act = HydraulicActuator(K_act=2.0e3, p=150.0, zeta_a=0.3, omega_a=2 * np.pi * 60)
    kp = 40.0
    ts = transfer_from_dict({"schema": "hid.transfer/1", "kind": "hydraulic",
                             "K_act": act.K_act, "p": act.p, "zeta_a": act.zeta_a,
                             "omega_a": act.omega_a, "Kp": kp, "specimen": SPEC})
    hux = control.tf(*act.tf_ux())
    hfx = control.tf(*act.tf_fx())
    spec = control.tf([ME, CE, KE], [1.0])
    plant = hux * control.feedback(1, hfx * spec)    # x = H_ux v - H_fx S x
    loop = control.feedback(kp * plant, 1)           # v = Kp (u - x)
    want = control.frequency_response(loop, 2 * np.pi * F).complex.ravel()
    np.testing.assert_allclose(ts.response(F), want, rtol=RTOL)


@pytest.mark.parametrize("doc, words", [
    ({"schema": "hid.transfer/1", "kind": "tf", "num": [1.0], "den": [1.0, 1.0],
      "specimen": SPEC}, "relative degree"),
    ({"schema": "hid.transfer/1", "kind": "tf", "num": [1.0], "den": [1.0, 1, 1, 1]},
     "specimen"),
    ({"schema": "hid.transfer/1", "kind": "magic"}, "kind"),
    ({"schema": "hid.transfer/1", "kind": "ss", "A": [[0.0]], "B": [[1.0]], "C": [[1.0]]},
     "2 x n"),
])
def test_bad_transfer_files(doc, words):
    with pytest.raises(SchemaError, match=words):
        transfer_from_dict(doc, "t.toml")
