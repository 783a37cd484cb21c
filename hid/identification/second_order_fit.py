"""Fit a generic second-order plant (:mod:`hid.models.second_order`) with uncertainties.

Three kinds of data give fn, zeta and (where there is an input) the static gain:

- an FRF (output over input): complex weighted least squares on ``H(j w)``, weights from
  the FRF's variance or coherence when it has them, else equal relative weights whose
  scale is estimated from the residuals;
- a free decay (one response channel, no input): the damped sinusoid of
  :mod:`hid.identification.damped_sine`; a decay has no input, so no gain;
- an input/output record (an input channel: force, stimulus or voltage, and a response):
  output-error least squares of the sampled model (first-order hold: the input is taken
  as linear between samples, as a recorded smooth signal is) started from an H1 FRF.

Standard errors are ``s^2 (J^T J)^-1`` at the optimum (``s^2 = chi2 / dof``) carried to
fn, zeta, gain by first-order propagation; the 95 % intervals use Student's t with the
residual degrees of freedom.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from scipy import optimize, signal, stats

from hid.errors import DataFormatError, Fix, SchemaError
from hid.models.second_order import OUTPUT_POWER, PARAMETERS, SecondOrderPlant
from hid.result import Result

SCHEMA = "hid.plant/1"
#: the plant models `hid fit` has (``plant=``)
PLANTS = ("actuator", "second-order", "transfer")
#: input roles of an input/output record, in order of preference
INPUT_ROLES = ("force", "stimulus", "voltage")
#: the zeta start when the half-power points are not both in the data
ZETA_START = 0.05


@dataclass
class SecondOrderFit(Result):
    """fn, zeta and gain of a second-order plant with standard errors and 95 % intervals.

    Parameters
    ----------
    plant : SecondOrderPlant
        The fitted plant.
    std : dict
        Standard error of ``fn``, ``zeta``, ``gain`` (None where the data do not
        determine it: the gain of a decay).
    dof : int
        Residual degrees of freedom.
    reduced_chi2 : float
        chi2 / dof (the weights' scale estimate).
    data : str
        ``"frf"``, ``"decay"`` or ``"input-output"``.
    notes : list of str
        What the data did not determine and why.
    """

    plant: SecondOrderPlant
    std: dict
    dof: int
    reduced_chi2: float
    data: str
    notes: list = field(default_factory=list)

    def value(self, name: str) -> float:
        """``fn``, ``zeta`` or ``gain``."""
        return float(getattr(self.plant, name))

    def interval95(self, name: str) -> tuple[float, float] | None:
        """The 95 % interval of ``name`` (Student's t), None if not determined."""
        s = self.std.get(name)
        if s is None:
            return None
        t = float(stats.t.ppf(0.975, max(self.dof, 1)))
        return self.value(name) - t * s, self.value(name) + t * s

    def summary(self) -> dict[str, Any]:
        """JSON-safe: each parameter with value, std, unit, 95 % interval, status."""
        params = {}
        for name, (unit, meaning) in PARAMETERS.items():
            ci = self.interval95(name)
            params[name] = {"value": self.value(name) if ci is not None or name != "gain"
                            or self.data != "decay" else None, "std": self.std.get(name),
                            "unit": unit, "ci95": None if ci is None else list(ci),
                            "status": "estimated" if ci is not None else "not measured",
                            "meaning": meaning}
        return {"schema": SCHEMA, "plant": "second-order", "output": self.plant.output,
                "data": self.data, "parameters": params, "dof": self.dof,
                "reduced_chi2": self.reduced_chi2, "notes": list(self.notes)}

    def write(self, path: str | os.PathLike, force: bool = False):
        """The ``hid.plant/1`` file (TOML, SI), atomically."""
        from hid.io.plantfile import write_plant

        return write_plant(self.summary(), path, force)


# -- the three estimators ------------------------------------------------------------------
def _covariance(res) -> tuple[np.ndarray, float, int]:
    dof = max(res.fun.size - res.x.size, 1)
    s2 = float(res.fun @ res.fun) / dof
    jtj = res.jac.T @ res.jac
    return s2 * np.linalg.pinv(jtj), s2, dof


def _frf_start(f: np.ndarray, h: np.ndarray, power: int) -> np.ndarray:
    """(log fn, log zeta, gain) from the peak and the half-power points of |x/u|."""
    hx = h / (2j * np.pi * f) ** power
    mag = np.abs(hx)
    i = int(np.argmax(mag))
    fn = f[i]
    half = mag[i] / np.sqrt(2)
    lo, hi = np.flatnonzero(mag[:i] < half), i + np.flatnonzero(mag[i:] < half)
    zeta = (f[hi[0]] - f[lo[-1]]) / (2 * fn) if lo.size and hi.size else ZETA_START
    gain = -2 * zeta * hx[i].imag  # at resonance x/u = gain / (2 j zeta)
    return np.array([np.log(fn), np.log(max(zeta, 1e-4)), gain])


def _plant(theta: np.ndarray, output: str) -> SecondOrderPlant:
    return SecondOrderPlant(float(np.exp(theta[0])), float(np.exp(theta[1])),
                            float(theta[2]), output)


def _propagate(theta: np.ndarray, cov: np.ndarray) -> dict[str, float]:
    """Standard errors of fn, zeta (log-parameters) and gain."""
    sd = np.sqrt(np.clip(np.diag(cov)[:3], 0, None))
    return {"fn": float(np.exp(theta[0]) * sd[0]), "zeta": float(np.exp(theta[1]) * sd[1]),
            "gain": float(sd[2])}


def fit_frf(freq_hz, response, output: str = "displacement", sigma=None) -> SecondOrderFit:
    """The plant of a measured FRF (output over input, complex, at ``freq_hz`` Hz).

    ``sigma``: standard error of each line (per real and imaginary part); None weighs
    every line by the magnitude of the model (relative errors; the model of a first,
    log-ratio fit), the scale estimated from the fit.
    """
    f = np.asarray(freq_hz, dtype=float)
    h = np.asarray(response, dtype=complex)
    ok = np.isfinite(f) & (f > 0) & np.isfinite(h)
    if ok.sum() < 4:
        raise DataFormatError("the FRF has fewer than 4 usable lines (frequency > 0 and a "
                              "finite response); a second-order fit needs more")
    f, h = f[ok], h[ok]
    def log_ratio(theta):   # robust first stage: a peak off by a line is not a cliff
        e = np.log(_plant(theta, output).frf(f) / h)
        return np.r_[e.real, np.angle(np.exp(1j * e.imag))]

    def resid(theta):
        e = (_plant(theta, output).frf(f) - h) * w
        return np.r_[e.real, e.imag]

    start = optimize.least_squares(log_ratio, _frf_start(f, h, OUTPUT_POWER[output]),
                                   method="lm", x_scale="jac").x
    # relative weights are relative to the model, not to a noisy measured magnitude
    w = 1.0 / (np.abs(_plant(start, output).frf(f)) if sigma is None
               else np.asarray(sigma, dtype=float)[ok])
    res = optimize.least_squares(resid, start, method="lm", x_scale="jac")
    cov, s2, dof = _covariance(res)
    return SecondOrderFit(_plant(res.x, output), _propagate(res.x, cov), dof, s2, "frf")


def fit_decay(t, y, output: str = "displacement") -> SecondOrderFit:
    """fn and zeta of a free decay ``y(t)`` (the gain needs an input: not measured)."""
    from hid.identification import damped_sine

    t = np.asarray(t, dtype=float) - float(t[0])
    y = np.asarray(y, dtype=float)
    order = OUTPUT_POWER[output]
    spec = np.abs(np.fft.rfft(y - y.mean()))
    fr = np.fft.rfftfreq(y.size, t[1] - t[0])
    hint = float(fr[1 + int(np.argmax(spec[1:]))])
    p0 = damped_sine.start(t, y, order, hint)
    if p0 is None:
        raise DataFormatError("no decaying oscillation found in the record (a free decay "
                              "needs a few visible cycles)")
    sf = damped_sine.fit(t, y, p0, order)
    a, wd = float(sf.p[0]), float(sf.p[1])
    wn = np.hypot(a, wd)
    # d(log wn, log zeta) / d(a, wd): wn = hypot(a, wd), zeta = a / wn
    jac = np.array([[a / wn ** 2, wd / wn ** 2], [1 / a - a / wn ** 2, -wd / wn ** 2]])
    cov = jac @ np.asarray(sf.cov)[:2, :2] @ jac.T
    theta = np.array([np.log(wn / (2 * np.pi)), np.log(a / wn), 1.0])
    std = _propagate(theta, np.pad(cov, ((0, 1), (0, 1))))
    std["gain"] = None
    plant = SecondOrderPlant(wn / (2 * np.pi), a / wn, 1.0, output)
    return SecondOrderFit(plant, std, y.size - 6, float(sf.rms ** 2), "decay",
                          ["a free decay has no input: the static gain is not measured "
                           "(the value 1 is a placeholder)"])


def fit_io(u, y, fs: float, output: str = "displacement") -> SecondOrderFit:
    """The plant from input samples ``u`` and output samples ``y`` at ``fs`` Hz
    (output error, first-order hold, a constant output offset fitted too)."""
    u, y = np.asarray(u, dtype=float), np.asarray(y, dtype=float)
    nper = int(min(len(u) // 8, 4096))
    fr, puy = signal.csd(u, y, fs, nperseg=nper)
    _, puu = signal.welch(u, fs, nperseg=nper)
    keep = (fr > 0) & (puu > 1e-12 * puu.max())
    start = fit_frf(fr[keep], puy[keep] / puu[keep], output)
    theta0 = np.r_[np.log(start.plant.fn), np.log(start.plant.zeta), start.plant.gain,
                   np.mean(y) - np.mean(u) * start.plant.frf(np.array([1e-9]))[0].real]
    def resid(theta):
        return _plant(theta, output).simulate(u, fs, "foh") + theta[3] - y

    res = optimize.least_squares(resid, theta0, x_scale="jac")
    cov, s2, dof = _covariance(res)
    return SecondOrderFit(_plant(res.x, output), _propagate(res.x, cov), dof, s2,
                          "input-output")


# -- from files / sessions ---------------------------------------------------------------
def _output_role(roles: list[str]) -> str:
    for r in ("displacement", "velocity", "acceleration"):
        if r in roles:
            return r
    raise DataFormatError("the record has no response channel (displacement, velocity or "
                          f"acceleration); it has {', '.join(roles) or 'none'}")


def fit_second_order(data, band: tuple[float, float] | None = None,
                     mapping: Any = None) -> SecondOrderFit:
    """Fit the generic second-order plant to the first FRF, else the first recording.

    Parameters
    ----------
    data : str, os.PathLike, Session, Recording or FRF, or a list of them
        An FRF (output over input), an input/output record, or a free decay.
    band : tuple of float, optional
        (lo, hi) Hz: only these FRF lines are fitted. None for all.
    mapping : dict, optional
        Roles and units of a MATLAB file's variables (:func:`hid.io.mat_io.parse_map`).

    Returns
    -------
    SecondOrderFit
        fn, zeta and gain with standard errors and 95 % intervals.
    """
    session = data_session(data, mapping)
    if session.frfs:
        frf = session.frfs[0].band(*band) if band else session.frfs[0]
        sigma = np.sqrt(frf.variance / 2) if frf.variance is not None else None
        return fit_frf(frf.freq_hz, frf.response, _output_role([frf.output]), sigma)
    if not session.recordings:
        raise DataFormatError("no FRF and no recording in the data")
    rec = session.recordings[0]
    out = _output_role(rec.roles)
    inp = next((r for r in INPUT_ROLES if r in rec.roles), None)
    if inp is None or rec.stimulus == "decay" or rec.mode == "current-off":
        return fit_decay(rec.time, rec[out], out)
    return fit_io(rec[inp], rec[out], rec.fs, out)


def data_session(data, mapping=None):
    """Every FRF and recording of ``data`` (paths read, objects taken as they are)."""
    from hid.data.recording import FRF, Recording, Session
    from hid.io.readers import read

    out = Session()
    for item in data if isinstance(data, list | tuple) else [data]:
        if isinstance(item, Session):
            out.extend(item)
        elif isinstance(item, Recording):
            out.recordings.append(item)
        elif isinstance(item, FRF):
            out.frfs.append(item)
        elif isinstance(item, str | os.PathLike):
            out.extend(read(item, mapping=mapping))
        else:
            raise SchemaError(f"data: a {type(item).__name__} is not a file path, Session, "
                              "Recording or FRF")
    return out


def check_plant(plant: str) -> str:
    """``plant`` if it names a model ``hid fit`` has, else a SchemaError."""
    if plant not in PLANTS:
        raise SchemaError(Fix("plant", repr(plant), str(plant), text=""),
                          ": use 'actuator' (the electrodynamic or servo-hydraulic actuator "
                          "models), 'second-order' or 'transfer'")
    return plant
