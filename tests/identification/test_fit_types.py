"""The typed parts of a FitResult (hid.identification.fit_types) on a real fit.

Truth: FRF tables of the thesis actuator from its state space with stated complex
Gaussian noise (fit_helpers, independent of hid's transfer functions), written to CSV
files. The test recomputes chi^2 itself (measured FRFs and stated variances of its own
data, the model from hid.models at the fitted values), counts the data points and the
fitted parameters, and hashes the files; the typed records must agree, and their
``to_dict()`` must be what the parameter file and the summary hold.
"""

import dataclasses
import hashlib
import math

import numpy as np
import pytest
from fit_helpers import decay_signal, noisy_frf, thesis

from hid.data.recording import Channel, Recording
from hid.identification.fit import fit
from hid.identification.fit_types import (
    TS_EXTRA_KEYS,
    Combination,
    Convergence,
    FitInput,
    FitMethod,
    ModelCandidate,
    ThieleSmall,
)
from hid.io.frf_io import write_frf_csv
from hid.io.paramfile import read_params
from hid.models.electromagnetic import EMActuator
from hid.models.params import thesis_parameters

TRUTH = thesis_parameters()
PATHS = ("xs_c", "is_c", "xs_v", "is_v")
F = np.geomspace(0.3, 60.0, 150)
FZ = np.geomspace(1.0, 500.0, 120)
#: chi^2 recomputed through another code path (hid.models' EMActuator at the fitted
#: values instead of the fit's Problem): the two models agree to ~1e-12 relative, so the
#: sum of 1680 squared residuals agrees far better than this
CHI2_REL = 1e-10
#: chi^2 from the fit's own per-FRF residuals: the same numbers summed in another order
SAME_SUM_REL = 1e-12
#: reduced chi^2 of 1680 residuals at the stated noise: 1 sigma = sqrt(2/1671) = 0.035
REDUCED_CHI2_TOL = 0.15
#: |estimate - truth| / std beyond this fails (p = 6e-5 per parameter)
Z_MAX = 4.0


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """Six FRF tables on disk (four paths, an impedance, one with 0.5 kg added) and the
    FRFs as the test generated them."""
    d = tmp_path_factory.mktemp("fit_types")
    rng = np.random.default_rng(0)
    act = thesis()
    frfs = [noisy_frf(act, p, F, 0.01, rng) for p in PATHS]
    frfs.append(noisy_frf(act, "ui_v", FZ, 0.003, rng, name="imp"))
    frfs.append(noisy_frf(act, "ui_v", FZ, 0.003, rng, added_mass=0.5, name="imp_mass"))
    files = [write_frf_csv(f, d / f"{f.name}.csv") for f in frfs]
    return files, frfs


@pytest.fixture(scope="module")
def result(data):
    files, _ = data
    return fit([str(p) for p in files])


def _chi2_independent(result, frfs) -> float:
    """Sum of squared weighted residuals: own data, own sigma, hid.models' actuator."""
    act = EMActuator.from_params(result.params)
    chi2 = 0.0
    for f in frfs:
        a = act.with_specimen(M=f.metadata["added_mass"]) if f.metadata["added_mass"] else act
        sigma = np.sqrt(f.variance / 2)  # complex noise of variance var: var/2 per part
        r = (f.response - a.frf(f.path, f.freq_hz).response) / sigma
        chi2 += float(np.sum(r.real ** 2 + r.imag ** 2))
    return chi2


def test_convergence_agrees_with_a_recomputation(result, data):
    _, frfs = data
    conv = result.convergence
    assert isinstance(conv, Convergence) and conv.success and conv.status > 0
    assert conv.nfev > 0 and conv.message
    n_data = 2 * sum(len(f.freq_hz) for f in frfs)  # real and imaginary part per line
    estimated = [n for n, p in result.params.parameters.items() if p.status == "estimated"]
    assert len(estimated) == 9  # m, c_m, K_d, k, Bl, L, R, G_c, G_v; no delays (tables)
    assert conv.dof == n_data - len(estimated)
    assert conv.chi2 == pytest.approx(_chi2_independent(result, frfs), rel=CHI2_REL)
    own = sum(float(np.sum(np.abs(ff.residual) ** 2)) for ff in result.frfs)
    assert conv.chi2 == pytest.approx(own, rel=SAME_SUM_REL)
    assert conv.reduced_chi2 == pytest.approx(conv.chi2 / conv.dof, rel=SAME_SUM_REL)
    assert conv.reduced_chi2 == pytest.approx(1.0, abs=REDUCED_CHI2_TOL)
    for n in estimated:  # and it is a real fit of the known system
        p = result.params.parameters[n]
        assert abs(p.value - TRUTH[n]) < Z_MAX * p.std, (n, p.value, p.std)


def test_inputs_are_the_files_with_their_sha256(result, data):
    files, _ = data
    assert [i.path for i in result.inputs] == [str(p) for p in files]
    for inp, p in zip(result.inputs, files, strict=True):
        assert isinstance(inp, FitInput)
        assert inp.sha256 == hashlib.sha256(p.read_bytes()).hexdigest()
    assert result.params.provenance["inputs"] == [i.to_dict() for i in result.inputs]


def test_in_memory_inputs_are_not_listed(data):
    _, frfs = data
    r = fit(frfs[:2] + frfs[4:], coil="L", creep=False)
    assert r.inputs == [] and r.params.provenance["inputs"] == []


def test_to_dict_is_what_the_summary_and_the_parameter_file_hold(result, tmp_path):
    diag = result.params.diagnostics
    conv = result.convergence.to_dict()
    assert list(conv) == ["success", "status", "message", "nfev", "chi2", "dof",
                          "reduced_chi2", "start_costs"]  # the file's key order
    assert list(diag)[:len(conv)] == list(conv) and {k: diag[k] for k in conv} == conv
    assert diag["models"] == [m.to_dict() for m in result.models]
    assert diag["combinations"] == [c.to_dict() for c in result.combinations]
    assert diag["thiele_small"] == result.thiele_small.to_dict()
    assert result.summary()["thiele_small"] == result.thiele_small.to_dict()
    assert result.params.provenance["method"] == result.method.estimator
    back = read_params(result.write(tmp_path / "p.toml")).diagnostics
    assert Convergence.from_dict(back) == result.convergence
    assert [ModelCandidate.from_dict(m) for m in back["models"]] == result.models
    assert ThieleSmall.from_dict(back["thiele_small"]) == result.thiele_small


def test_records_round_trip_and_are_frozen(result):
    records = [result.method, result.convergence, *result.inputs, *result.models,
               *result.combinations]
    assert isinstance(result.method, FitMethod) and result.models
    for rec in records:
        assert type(rec).from_dict(rec.to_dict()) == rec
        with pytest.raises(dataclasses.FrozenInstanceError):
            rec.__setattr__(dataclasses.fields(rec)[0].name, None)
    ts = result.thiele_small
    assert ThieleSmall.from_dict(ts.to_dict()) == ts


def test_thiele_small_is_a_mapping_of_typed_entries(result):
    ts = result.thiele_small
    assert list(ts) == [n for n in ts.to_dict() if n not in TS_EXTRA_KEYS]
    assert "notes" not in ts and list(ts.notes) == ts.to_dict()["notes"]
    assert ts["Re"].unit == "ohm" and ts["Re"].name == "Re"
    # Re is the fitted coil resistance, Mms the moving mass: the same numbers
    assert ts["Re"].value == result.params["R"] and ts["Mms"].value == result.params["m"]
    assert ts["Bl"].std == pytest.approx(result.params.parameters["Bl"].std, rel=1e-3)
    assert len(ts) == len([n for n in ts.to_dict() if n not in TS_EXTRA_KEYS])
    assert ts.model and ts.classic and "fs" in ts.classic


def test_a_model_candidate_is_selected(result):
    selected = [m for m in result.models if m.selected]
    assert len(selected) == 1 and selected[0].bic is not None
    estimated = [p for p in result.params.parameters.values() if p.status == "estimated"]
    assert selected[0].n_free == len(estimated) and not selected[0].close
    assert selected[0].reduced_chi2 == pytest.approx(result.convergence.reduced_chi2)


def test_decay_only_records(tmp_path):
    """Decays without a mass: no solver report, the determined ratios as combinations."""
    t = np.arange(0, 8, 1e-3)
    m, k, c = 2.275, 210.0, 5.0
    wn, zeta = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    x = decay_signal(t, 3e-3, wn, zeta) + np.random.default_rng(3).normal(0, 2e-6, len(t))
    rec = Recording("decay", 1000.0, [Channel("d", "displacement", x, "m", "in")],
                    "current-off", "decay")
    r = fit(rec)
    assert list(r.convergence.to_dict()) == ["success", "message", "nfev", "dof",
                                             "reduced_chi2"]
    assert r.convergence.chi2 is None and math.isnan(r.convergence.reduced_chi2)
    assert r.method.to_dict() == {"estimator": r.method.estimator}
    combos = {cb.name: cb for cb in r.combinations}
    assert all(isinstance(cb, Combination) and cb.n == 1 for cb in combos.values())
    assert abs(combos["k/m"].value - k / m) < Z_MAX * combos["k/m"].std
    assert r.params.diagnostics["combinations"] == [cb.to_dict() for cb in r.combinations]
    assert r.thiele_small is None and r.models == []


def test_fit_result_still_plots(result):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = result.plot()
    assert isinstance(fig, matplotlib.figure.Figure) and fig.axes
    assert any(line.get_xdata().size for ax in fig.axes for line in ax.get_lines())
    plt.close("all")
