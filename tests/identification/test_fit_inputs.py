"""Inputs of a fit: MCAP sessions streamed block by block, amplitude dependence between
runs, decays and FRFs from one session, leave-one-FRF-out prediction."""

import numpy as np
import pytest
from fit_helpers import decay_signal, multisine, noisy_frf, recording, thesis

from hid.data.recording import Channel, Recording, Session
from hid.identification import inputs
from hid.identification.fit import fit
from hid.identification.frf_estimation import amplitude_dependence, estimate_frfs
from hid.io.mcap import write_session

FS = 1000.0
P = 4000
NOISE = {"displacement": 2e-6, "current": 5e-4}
DELAYS = {"displacement": 2e-3, "current": 1.5e-3}


def _session(seed=0):
    rng = np.random.default_rng(seed)
    act = thesis()
    recs = []
    for mode, rms in (("current", 0.005), ("voltage", 0.03)):
        u = np.tile(multisine(P, FS, 0.2, 40.0, rng, rms=rms), 6)
        recs.append(recording(act, mode, u, FS, NOISE, rng, DELAYS, name=f"ms_{mode}"))
    t = np.arange(0, 8, 1 / FS)
    x = decay_signal(t, 3e-3, np.sqrt(act.k / act.m), act.c_m / (2 * np.sqrt(act.k * act.m)))
    recs.append(Recording("decay", FS, [Channel("d", "displacement",
                                                x + rng.normal(0, 2e-6, len(t)), "m", "in")],
                          "current-off", "decay"))
    fz = np.geomspace(1.0, 500.0, 100)
    z = [noisy_frf(act, "ui_v", fz, 0.003, rng, name="imp")]
    return Session(recs, z)


#: the same data summed in another block order: the fit agrees to solver round-off
SAME_FIT_REL = 1e-9


def test_mcap_session_streamed_equals_in_memory(tmp_path, monkeypatch):
    path = write_session(_session(), tmp_path / "s.mcap")
    mem = fit(_session())
    monkeypatch.setattr(inputs, "STREAM_SAMPLES", 1000)  # force block streaming
    streamed = fit([str(path)])
    assert streamed.inputs[0].sha256 and streamed.params.provenance["inputs"]
    for name in ("m", "k", "Bl", "G_c", "G_v", "R", "L", "tau_xs_c"):
        assert streamed.params[name] == pytest.approx(mem.params[name], rel=SAME_FIT_REL), name
    assert len(streamed.decays.decays) == 1


def test_frfs_that_change_with_amplitude_are_flagged():
    rng = np.random.default_rng(3)
    act = thesis()
    ests = []
    for rms in (0.002, 0.02):
        u = np.tile(multisine(P, FS, 0.2, 40.0, rng, rms=rms), 6)
        rec = recording(act, "current", u, FS, NOISE, rng, DELAYS)
        x = rec.channel("displacement").data
        x += 2e3 * x ** 3  # stiffening: the large run sees a different FRF
        ests.append(estimate_frfs(rec))
    frfs = [f for e in ests for f in e.frfs if f.path == "xs_c"]
    msgs = amplitude_dependence(frfs)
    assert any("changes with amplitude" in m and "xs_c" in m for m in msgs)
    lin = []
    for rms in (0.002, 0.02):
        u = np.tile(multisine(P, FS, 0.2, 40.0, rng, rms=rms), 6)
        lin += [f for f in estimate_frfs(recording(act, "current", u, FS, NOISE, rng,
                                                   DELAYS)).frfs if f.path == "xs_c"]
    assert amplitude_dependence(lin) == []


#: normalised rms of a held-out FRF: 1 is pure noise; the refit's own parameter errors
#: (fitted on 4 of the 5 FRFs) add to it, up to about 1.5 in this session
LOO_RMS_MAX = 2.0


def test_leave_one_out_predicts_each_frf():
    r = fit(_session(1), loo=True)
    assert len(r.frfs) == 5
    for f in r.frfs:
        assert f.loo["name"] == f.name
        # every FRF (the impedance too: R, L from is_v, Bl, m from the others) is predicted
        # by the model fitted without it
        assert f.loo["normalised_rms"] < LOO_RMS_MAX, (f.path, f.loo)


def test_decay_and_frf_results_are_in_the_result():
    r = fit(_session(2))
    assert len(r.decays.decays) == 1
    d = r.decays.decays[0]
    assert d.fit.shape == d.data.shape == d.t.shape
    assert set(r.params.diagnostics["decays"]) >= {"n", "decays", "zeta"}
    for f in r.frfs:
        assert f.model.shape == f.measured.shape == f.residual.shape


def test_coulomb_decay_is_reported_and_left_out():
    from fit_helpers import coulomb_decay

    s = _session(4)
    t = np.arange(0, 6, 1 / FS)
    x = coulomb_decay(t, 4e-3, 9.6, 0.06 / 210.0)
    x = x + np.random.default_rng(4).normal(0, 2e-6, len(t))
    s.recordings.append(Recording("dry", FS, [Channel("d", "displacement", x, "m", "in")],
                                  "current-off", "decay"))
    r = fit(s)
    assert any("Coulomb" in p and "dry" in p for p in r.problems)
    assert len(r.decays.decays) == 2  # both analysed and shown ...
    assert r.params.diagnostics["decays"]["n"] == 2
