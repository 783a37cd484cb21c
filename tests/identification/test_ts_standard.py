"""Thiele–Small against the standard method on drivers hid does not model (issue 19).

Everything hid is compared with is computed HERE, independent of hid: the drivers'
impedances (voice coils by Wright's empirical ``K_r w^X_r + j K_i w^X_i`` and by a
three-branch eddy-current ladder, suspensions that creep by the LOG model of Knudsen and
Jensen or by a standard-linear-solid relaxation that hid has no model of), the standard
small-signal parameters of each circuit (f_s where the mechanical reactance vanishes,
Rms the total mechanical resistance there) and the classical IEC 60268-5 / Small reading
of the same noisy curves (Re at DC, f_s at the phase zero, f1 f2 at sqrt(r0) Re, delta-mass
Mms and Bl). hid must agree with that reading within the issue's spread: f_s 3 %, Qms
15 %, Qes 12 %, Re 0.3 ohm of DC, Bl 4 %, Mms 6 %.
"""

from dataclasses import dataclass, field

import numpy as np
import pytest
from scipy.optimize import brentq

from hid.data.recording import FRF
from hid.identification.fit import fit

#: the issue's done-when spread: relative, except Re (ohm of the DC value)
TOL = {"fs": 0.03, "Qms": 0.15, "Qes": 0.12, "Bl": 0.04, "Mms": 0.06}
RE_TOL = 0.3
MASSES = (0.0, 8.017e-3, 16.048e-3)


# -- the drivers, written from the textbook circuit --------------------------------------
def wright(f, kr=0.0021, xr=0.75, ki=0.0069, xi=0.7):
    """Wright (1990): the lossy inductance as K_r w^X_r + j K_i w^X_i."""
    w = 2 * np.pi * f
    return kr * w ** xr + 1j * ki * w ** xi


def ladder(f, le=0.25e-3, branches=((0.4e-3, 3.0), (0.3e-3, 12.0), (0.2e-3, 40.0))):
    """An eddy-current ladder: Le in series with parallel L_i || R_i branches."""
    s = 2j * np.pi * f
    return s * le + sum(s * li * ri / (s * li + ri) for li, ri in branches)


def log_creep(k0, lam, fref):
    """Knudsen & Jensen's LOG creep: 1/k(w) = (1/k0)(1 - lam log10(j f / fref))."""
    return lambda f: k0 / (1 - lam * np.log10(1j * np.asarray(f, float) / fref))


def sls_creep(k0, share=0.15, f_relax=5.0):
    """Standard-linear-solid creep: C(w) = (1/k0)(1 + share / (1 + j f / f_relax))."""
    return lambda f: k0 / (1 + share / (1 + 1j * np.asarray(f, float) / f_relax))


@dataclass
class Driver:
    Re: float
    Bl: float
    Mms: float
    fs0: float            # sqrt(k0 / Mms) / 2 pi
    Qms: float            # total, at the resonance
    coil: object
    creep: str = "log"
    lam: float = 0.12
    stiff: object = field(init=False)
    Rv: float = field(init=False)   # viscous resistance

    def __post_init__(self):
        k0 = self.Mms * (2 * np.pi * self.fs0) ** 2
        self.stiff = (log_creep(k0, self.lam, self.fs0) if self.creep == "log"
                      else sls_creep(k0))
        fs = self._fs()
        ws = 2 * np.pi * fs
        self.Rv = ws * self.Mms / self.Qms - self.stiff(fs).imag / ws

    def _fs(self):
        return brentq(lambda f: (2 * np.pi * f) ** 2 * self.Mms - self.stiff(f).real,
                      self.fs0 / 3, self.fs0 * 3, xtol=1e-12)

    def zm(self, f, added=0.0):
        s = 2j * np.pi * f
        return s * (self.Mms + added) + self.Rv + self.stiff(f) / s

    def impedance(self, f, added=0.0):
        return self.Re + self.coil(f) + self.Bl ** 2 / self.zm(f, added)

    def velocity(self, f):
        return self.Bl / self.zm(f)

    def standard(self):
        """Small's definitions on the circuit itself."""
        fs = self._fs()
        ws = 2 * np.pi * fs
        rms = self.Rv + self.stiff(fs).imag / ws
        return {"fs": fs, "Qms": ws * self.Mms / rms, "Qes": ws * self.Mms * self.Re /
                self.Bl ** 2, "Re": self.Re, "Bl": self.Bl, "Mms": self.Mms}


def woofer(coil, creep="log"):
    """6.5-inch woofer: Re 5.7 ohm, fs ~45 Hz, Qms 2, Qes 0.5."""
    mms, fs = 15e-3, 45.0
    return Driver(5.7, np.sqrt(2 * np.pi * fs * mms * 5.7 / 0.5), mms, fs, 2.0, coil, creep)


def phl():
    """A PHL-1520-like 15-inch driver: Re 5.4 ohm, Qms 4.5, a laddered coil."""
    return Driver(5.4, 15.5, 0.085, 38.0, 4.5, ladder, "log", 0.08)


def noisy(h, rel, rng):
    e = rng.standard_normal(len(h)) + 1j * rng.standard_normal(len(h))
    return h + rel * np.abs(h) * e / np.sqrt(2)


def curves(d, rng, f, masses=MASSES, rel=0.005):
    return [FRF(f, noisy(d.impedance(f, m), rel, rng), "current", "voltage", "voltage",
                name=f"m{round(m * 1e3)}g", metadata={"added_mass": m}) for m in masses]


# -- the classical method, IEC 60268-5 / Small, written here --------------------------------
def _cross(x, y, level):
    """log-interpolated x where y crosses level between two neighbours."""
    i = np.flatnonzero((y[:-1] - level) * (y[1:] - level) <= 0)[0]
    t = (level - y[i]) / (y[i + 1] - y[i])
    return float(np.exp(np.log(x[i]) + t * (np.log(x[i + 1]) - np.log(x[i]))))


def iec_reading(f, z, re_dc, f_max=300.0):
    """fs (phase zero next to the resonance peak, below ``f_max``: the coil's rise is
    higher still at 20 kHz), r0, f1 f2, Qms, Qes of one curve; Re at DC."""
    mag = np.abs(z)
    k = int(np.argmax(np.where(f < f_max, mag, 0.0)))
    lo, hi = max(k - 40, 0), min(k + 40, len(f) - 1)
    ph = np.angle(z[lo:hi])
    fs = _cross(f[lo:hi], -ph, 0.0)
    r0 = float(np.interp(np.log(fs), np.log(f), mag)) / re_dc
    level = np.sqrt(r0) * re_dc
    f1 = _cross(f[:k + 1][::-1], mag[:k + 1][::-1], level)
    f2 = _cross(f[k:], mag[k:], level)
    qms = fs * np.sqrt(r0) / (f2 - f1)
    return {"fs": fs, "Qms": qms, "Qes": qms / (r0 - 1), "Re": re_dc}


def iec(frfs, re_dc):
    """The free-air reading plus delta-mass Mms (median) and Bl."""
    reads = [iec_reading(x.freq_hz, x.response, re_dc) for x in frfs]
    free = reads[0]
    out = dict(free)
    masses = [x.metadata["added_mass"] / ((free["fs"] / r["fs"]) ** 2 - 1)
              for x, r in zip(frfs[1:], reads[1:], strict=True)]
    if masses:
        out["Mms"] = float(np.median(masses))
        out["Bl"] = float(np.sqrt(2 * np.pi * free["fs"] * out["Mms"] * re_dc / free["Qes"]))
    return out


def _agree(ts, ref, names):
    for n in names:
        got = ts[n].value
        if n == "Re":
            assert abs(got - ref[n]) < RE_TOL, (n, got, ref[n])
        else:
            assert abs(got / ref[n] - 1) < TOL[n], (n, got, ref[n])


def test_the_in_test_iec_reading_agrees_with_the_circuit():
    """The baseline itself: on a loss-free coil the classical reading is the truth (to
    3 %: the creep's loss varies across f1..f2, which the reading takes as constant; 4 %
    for Mms and Bl: the loaded resonances sit lower, where the suspension is softer)."""
    d = woofer(lambda f: 2j * np.pi * f * 1e-6)
    f = np.geomspace(10, 20000, 400)
    ref, truth = iec(curves(d, np.random.default_rng(0), f, rel=1e-4), d.Re), d.standard()
    for n in ("fs", "Qms", "Qes", "Mms", "Bl"):
        tol = 0.04 if n in ("Mms", "Bl") else 0.03
        assert abs(ref[n] / truth[n] - 1) < tol, (n, ref[n], truth[n])


@pytest.mark.parametrize("coil,creep", [(wright, "log"), (ladder, "sls"), (wright, "sls")],
                         ids=["wright-log", "ladder-sls", "wright-sls"])
@pytest.mark.parametrize("band", [None, (20.0, 200.0)], ids=["full", "20:200"])
def test_woofer_ts_within_the_standard_methods_spread(coil, creep, band):
    """Issue 19: Qms 3.60 (viscous only) against 2.0, Re 4.98 against 5.72, fs 2.8 % high."""
    d = woofer(coil, creep)
    frfs = curves(d, np.random.default_rng(5), np.geomspace(10, 20000, 400))
    r = fit(frfs, band=band)
    ts = r.thiele_small
    names = ("fs", "Qms", "Qes", "Re", "Bl", "Mms")
    _agree(ts, iec(frfs, d.Re), names)
    _agree(ts, d.standard(), names)
    # the second opinion is in the result beside the model's values, and in the JSON
    c = r.summary()["thiele_small"]["classic"]
    assert abs(c["fs"] / ts["fs"].value - 1) < TOL["fs"] and c["Mms"] > 0
    assert ts.model in {m.model for m in r.models if m.selected}
    if band is None:  # the whole band: a DC-correct coil explains it, not K_s sqrt(s)
        assert any(m.selected and m.coil != "semi" for m in r.models)


def test_phl_impedance_and_laser_velocity_20_1000():
    """Issue 19: Qms 9.8 against 4.5-4.7, Re 4.98 against 5.2-5.4."""
    d = phl()
    rng = np.random.default_rng(6)
    f = np.geomspace(20, 1000, 300)
    z = curves(d, rng, f, masses=(0.0,))
    v = FRF(f, noisy(d.velocity(f), 0.01, rng), "current", "velocity", "voltage",
            name="laser")
    ts = fit(z + [v]).thiele_small
    _agree(ts, iec(z, d.Re), ("fs", "Qms", "Qes", "Re"))
    _agree(ts, d.standard(), ("fs", "Qms", "Qes", "Re", "Bl", "Mms"))


def test_a_disagreeing_model_is_named_with_both_values():
    """A coil model that cannot follow the data (the pure inductance on a Wright coil,
    full band) trades Re for losses: the warning names Re, both values and the spread."""
    d = woofer(wright)
    frfs = curves(d, np.random.default_rng(7), np.geomspace(10, 20000, 400))
    r = fit(frfs, coil="L", creep=False)
    names = {x["quantity"] for x in r.thiele_small.disagreements}
    assert names, r.thiele_small.classic
    msg = next(str(p) for p in r.problems if "classical IEC 60268-5" in str(p))
    assert "model gives" in msg and "%" in msg and "spread" in msg


def test_same_mass_but_moved_resonance_names_the_curve():
    """Issue 19: three curves, mass given for one: 'm stuck at its upper bound (1.2e10)'."""
    from hid.errors import DataFormatError

    d = woofer(wright)
    frfs = curves(d, np.random.default_rng(8), np.geomspace(10, 20000, 400))
    frfs[2].metadata["added_mass"] = 0.0    # the 16 g curve without its mass
    with pytest.raises(DataFormatError, match=r"'m16g' .* same added mass .* give that mass"):
        fit(frfs)


def test_error_bars_say_the_model_limits_the_precision():
    """Issue 19: Re ± 0.014 ohm quoted, 60x below the spread between bands and models."""
    d = woofer(wright)
    frfs = curves(d, np.random.default_rng(9), np.geomspace(10, 20000, 400))
    r = fit(frfs)
    ts = r.thiele_small
    u = ts.uncertainty
    assert u["noise_like"] is False and "sandwich" in u["method"]
    assert any("the model, not the noise, limits the precision" in n for n in u["notes"])
    assert any("the model, not the noise" in str(p) for p in r.problems)
    assert max(u["inflation"].values()) > 1.5 and u["subbands"]["bands"]
    # the error bar now covers the DC truth (3 sigma), which the noise-only one did not
    assert abs(ts["Re"].value - d.Re) < 3 * ts["Re"].std
    assert "sandwich" in r.method.uncertainty


def test_noise_like_residuals_keep_the_classical_error_bars():
    """A driver hid can model exactly (one-branch ladder coil = L2R2, LOG creep)."""
    d = woofer(lambda f: ladder(f, 0.3e-3, ((0.5e-3, 6.0),)))
    d.lam = 0.0
    d.__post_init__()
    frfs = curves(d, np.random.default_rng(10), np.geomspace(10, 20000, 400))
    r = fit(frfs)
    assert r.thiele_small.uncertainty["noise_like"] is True
    assert not r.thiele_small.uncertainty["notes"]
    assert abs(r.thiele_small["Re"].value - d.Re) < 4 * r.thiele_small["Re"].std


def test_24000_line_set_without_band():
    """Issue 19: 1 Hz - 24 kHz, 24 000 lines, Z + laser velocity: 2 min 33 s, then 'm
    stuck at its upper bound'. Now resampled to log lines (said so) and within spread."""
    d = phl()
    rng = np.random.default_rng(11)
    f = np.arange(1.0, 24001.0)
    z = FRF(f, noisy(d.impedance(f), 0.005, rng), "current", "voltage", "voltage", name="Z")
    v = FRF(f, noisy(d.velocity(f), 0.01, rng), "current", "velocity", "voltage",
            name="laser")
    r = fit([z, v])
    assert any("24000 lines were averaged" in str(p) for p in r.problems)
    assert len(r.frfs[0].freq_hz) < 1000
    iec_z = FRF(f[:2000], z.response[:2000], "current", "voltage", "voltage")
    _agree(r.thiele_small, iec([iec_z], d.Re), ("fs", "Qms", "Qes", "Re"))
    _agree(r.thiele_small, d.standard(), ("fs", "Qms", "Qes", "Re", "Bl", "Mms"))


def test_report_from_the_parameter_file_draws_each_curve_with_its_mass(tmp_path):
    """Issue 19: 'hid report ts.toml' drew the 8 g and 16 g curves without their masses."""
    from typer.testing import CliRunner

    from hid.cli.main import app
    from hid.reports.document import Section, Table
    from hid.reports.inputs import classify
    from hid.reports.report import _params_section

    d = woofer(wright)
    files = []
    for x in curves(d, np.random.default_rng(12), np.geomspace(10, 2000, 250)):
        p = tmp_path / f"{x.name}.zma"
        p.write_text("\n".join(f"{a:.8g} {abs(b):.8g} {np.degrees(np.angle(b)):.8g}"
                               for a, b in zip(x.freq_hz, x.response, strict=True)) + "\n")
        files.append(p)
    out = tmp_path / "ts.toml"
    res = CliRunner().invoke(app, ["fit", *map(str, files), "-o", str(out), "--added-mass",
                                   "m8g.zma=8.017 g", "--added-mass", "m16g.zma=16.048 g"])
    assert res.exit_code == 0, res.stdout
    assert "classical" in res.stdout and "IEC 60268-5" in res.stdout
    sec = Section("file")
    _params_section(sec, classify(out))
    table = next(b for b in sec.blocks if isinstance(b, Table)
                 and b.caption.startswith("Residuals of the model"))
    rms = {row[0]: float(row[4]) for row in table.rows}
    assert len(rms) == 3
    # relative weights: the rms is relative; every curve fits alike, none at 30 % off
    assert max(rms.values()) < 3 * min(rms.values()) and max(rms.values()) < 0.05, rms


def test_a_failed_wide_band_fit_names_the_band_to_use(monkeypatch):
    """Issue 19: when the full band cannot be fitted, say so with the band to use."""
    import importlib

    from hid.errors import ConvergenceError

    fit_module = importlib.import_module("hid.identification.fit")

    d = woofer(wright)
    frfs = curves(d, np.random.default_rng(13), np.geomspace(10, 20000, 400))

    def stuck(*a, **k):
        raise ConvergenceError("parameter m is stuck at its upper bound (2.3e8)")

    monkeypatch.setattr(fit_module, "select", stuck)
    with pytest.raises(ConvergenceError) as e:
        fit(frfs)
    msg = str(e.value)
    assert "stuck" in msg and "band=(11, 1100)" in msg, msg
    assert "--band 11:1100" in e.value.cli_message()


def test_every_coil_model_tends_to_r_at_dc_and_l2r2k_is_the_parallel_network():
    """Re is the DC limit of every coil model; L2R2K and LK against the circuit."""
    from hid.models.electromagnetic import EMActuator

    base = {"m": 0.015, "c_m": 1.0, "K_d": 0.0, "k": 1200.0, "Bl": 7.0, "L": 3e-4, "R": 5.7}
    f = np.array([1e-4, 1.0, 1000.0])
    s = 2j * np.pi * f
    for extra in ({}, {"L2": 4e-4, "R2": 3.0}, {"L2": 4e-4, "K_e": 0.02},
                  {"L2": 4e-4, "R2": 3.0, "K_e": 0.02}, {"K_s": 0.015}):
        assert abs(EMActuator(**base, **extra).coil_impedance(f)[0] - 5.7) < 1e-3, extra
    want = 5.7 + 3e-4 * s + 1 / (1 / (4e-4 * s) + 1 / 3.0 + 1 / (0.02 * np.sqrt(s)))
    np.testing.assert_allclose(EMActuator(**base, L2=4e-4, R2=3.0, K_e=0.02)
                               .coil_impedance(f), want, rtol=1e-12)
    want = 5.7 + 3e-4 * s + 1 / (1 / (4e-4 * s) + 1 / (0.02 * np.sqrt(s)))
    np.testing.assert_allclose(EMActuator(**base, L2=4e-4, K_e=0.02).coil_impedance(f), want,
                               rtol=1e-12)


def test_semi_inductance_is_kept_only_when_clearly_better():
    from hid.identification.coil_models import Candidate, preferred

    semi, lk, l2r2 = Candidate("semi", True), Candidate("LK", True), Candidate("L2R2", True)
    assert preferred([(100.0, semi), (105.0, lk), (300.0, l2r2)], 10.0) == 105.0
    assert preferred([(100.0, semi), (125.0, lk)], 10.0) == 100.0
    assert preferred([(100.0, semi), (105.0, Candidate("LK", False))], 10.0) == 100.0


@pytest.mark.parametrize("f_lo,readable", [(10.0, True), (30.0, False)])
def test_a_curve_without_its_low_plateau_gives_no_classical_re(f_lo, readable):
    """The classical method reads Re off the plateau below resonance: a woofer (fs 45 Hz)
    measured from 10 Hz shows it, from 30 Hz it does not, and then Re and everything read
    at a level set by Re are left out (with the reason) instead of being compared. The
    motional resistance at 30 Hz, computed here from the woofer's own circuit, is what
    the plateau would have to be flat under."""
    from hid.identification.problem import FRFItem
    from hid.identification.ts_classic import RE_BOUND, disagreements, second_opinion

    d = woofer(wright)
    f = np.geomspace(f_lo, 2000.0, 400)
    z = curves(d, np.random.default_rng(2), f, masses=(0.0, 8.017e-3))
    items = [FRFItem(x, np.ones(len(f)), "relative", x.metadata["added_mass"]) for x in z]
    out = second_opinion(items)
    zm = d.Bl ** 2 / d.zm(np.array([f_lo]))[0]      # the motional impedance
    if readable:
        # read, with the creep's known upward bias of the asymptote (6.3 against 5.7 DC)
        assert "not_read" not in out and out["Re"] == pytest.approx(5.7, abs=1.0)
    else:
        assert zm.real > 0.3 * 5.7                     # the motion is still in Re Z there
        assert set(RE_BOUND).isdisjoint(out) and "fs" in out and "Mms" in out
        assert "30 Hz" in out["not_read"]["why"]
        fake = {"Re": {"value": 5.7, "std": 0.01}, "Qms": {"value": 2.0, "std": 0.01}}
        assert disagreements(fake, out) == []


def test_a_mass_that_barely_moves_fs_gives_no_delta_mass_reading():
    """0.2 g on the woofer's 15 g moves fs by 0.7 % ((fs/fs')^2 - 1 = 0.013): the delta-mass
    Mms would be the noise of two fs readings, so it is left out with the reason; 8 g
    (0.53, well above 0.05) is read, near the circuit's 15 g."""
    from hid.identification.problem import FRFItem
    from hid.identification.ts_classic import second_opinion

    d = woofer(wright)
    f = np.geomspace(10.0, 2000.0, 400)
    for mass, readable in ((0.2e-3, False), (8.017e-3, True)):
        z = curves(d, np.random.default_rng(4), f, masses=(0.0, mass))
        items = [FRFItem(x, np.ones(len(f)), "relative", x.metadata["added_mass"])
                 for x in z]
        out = second_opinion(items)
        if readable:
            assert out["Mms"] == pytest.approx(d.Mms, rel=0.1) and "not_read" not in out
        else:
            assert "Mms" not in out and "Bl" not in out and "fs" in out
            assert "heavier mass" in out["not_read"]["why"]
