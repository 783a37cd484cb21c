"""A transfer-system model (``hid.transfer/1``) from a measured FRF of xm over the command.

:func:`fit_transfer` takes the first FRF of the data (measured displacement over the
displacement command), chooses the orders of ``xm / u = N(s) / D(s)`` by the Bayesian
information criterion among the stable, strictly proper models the specimen force
allows (relative degree >= 3: ``fe = (me s^2 + ce s + ke) xm`` must stay strictly
proper), fits them by :func:`hid.identification.transfer_fit.fit_transfer_frf`, and
returns a result that writes the ``hid.transfer/1`` file (kind tf, with the specimen)
read by ``hid design --transfer-system``, ``hid simulate`` and ``hid benchmark``.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hid.errors import DataFormatError, Fix, SchemaError
from hid.identification.transfer_fit import TransferFit, fit_transfer_frf

#: the highest denominator order tried
MAX_DEN = 8
#: the specimen values the file needs
SPECIMEN = ("me", "ce", "ke")


@dataclass
class TransferModel:
    """The chosen fit, the specimen it is written with, and the orders compared.

    Parameters
    ----------
    fit : TransferFit
        The rational model of xm / u.
    specimen : tuple of float
        (me, ce, ke) of the specimen, SI.
    orders : list of dict
        Each (n_den, n_num) tried: relative rms, BIC, stable, chosen.
    """

    fit: TransferFit
    specimen: tuple[float, float, float]
    orders: list = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """JSON-safe: the document written, the residual and the orders compared."""
        return {**self.fit.transfer_doc(*self.specimen),
                "residual_rms": self.fit.residual_rms, "orders": self.orders,
                "poles": [{"re": float(p.real), "im": float(p.imag)} for p in self.fit.poles]}

    def write(self, path: str | os.PathLike, force: bool = False) -> Path:
        """The ``hid.transfer/1`` file (kind tf), atomically; read back to check it."""
        from hid.io.transferfile import read_transfer

        out = self.fit.write(path, *self.specimen, force=force)
        read_transfer(out)
        return out


def _specimen(known: dict[str, float] | None) -> tuple[float, float, float]:
    kn = known or {}
    missing = [k for k in SPECIMEN if k not in kn]
    if missing:
        raise SchemaError("a transfer-system file carries the specimen the force needs "
                          f"(missing {', '.join(missing)}): ",
                          Fix("known", "{'me': 29.13, 'ce': 114.2, 'ke': 1.19e6}",
                              "me=29.13 --known ce=114.2 --known ke=1.19e6", "give"))
    return float(kn["me"]), float(kn["ce"]), float(kn["ke"])


def _weight(frf) -> np.ndarray:
    """1 / standard error per line: from the variance, else relative (1 / |H|)."""
    if frf.variance is not None and np.all(frf.variance > 0):
        return 1.0 / np.sqrt(frf.variance)
    return 1.0 / np.abs(frf.response)


def choose_order(f: np.ndarray, h: np.ndarray, weight: np.ndarray,
                 max_den: int = MAX_DEN) -> tuple[TransferFit, list[dict]]:
    """The stable model of relative degree >= 3 with the lowest BIC, and every trial."""
    trials, best = [], None
    n = 2 * f.size
    for n_den in range(3, max_den + 1):
        for n_num in range(0, n_den - 2):
            if f.size < n_den + n_num + 2:
                continue
            fit = fit_transfer_frf(f, h, n_den, n_num, weight)
            r = (fit.response(f) - h) * weight
            rss = float(np.sum(np.abs(r) ** 2))
            bic = n * np.log(max(rss / n, 1e-300)) + (n_den + n_num + 1) * np.log(n)
            stable = bool(np.all(fit.poles.real < 0))
            trials.append({"n_den": n_den, "n_num": n_num, "residual_rms": fit.residual_rms,
                           "bic": float(bic), "stable": stable, "chosen": False})
            if stable and (best is None or bic < best[0]):
                best = (bic, fit, len(trials) - 1)
    if best is None:
        raise DataFormatError("no stable model of xm/u with relative degree >= 3 fits the "
                              "FRF; check that it is displacement over the command")
    trials[best[2]]["chosen"] = True
    return best[1], trials


def fit_transfer(data, known: dict[str, float] | None = None,
                 band: tuple[float, float] | None = None,
                 mapping: Any = None) -> TransferModel:
    """A ``hid.transfer/1`` model from the first FRF of ``data`` (xm over the command).

    Parameters
    ----------
    data : str, os.PathLike, Session or FRF, or a list of them
        The FRF of measured displacement over the displacement command.
    known : dict of str to float
        The specimen: ``me`` (kg), ``ce`` (N s/m), ``ke`` (N/m).
    band : tuple of float, optional
        (lo, hi) Hz fitted; None for every line.
    mapping : dict, optional
        Roles and units of a MATLAB file's variables.

    Returns
    -------
    TransferModel
        The chosen fit; ``write(path)`` writes the file.
    """
    from hid.identification.second_order_fit import data_session

    specimen = _specimen(known)
    session = data_session(data, mapping)
    if not session.frfs:
        raise DataFormatError("no FRF in the data: give an FRF table of the measured "
                              "displacement over the command")
    frf = session.frfs[0].band(*band) if band else session.frfs[0]
    ok = np.isfinite(frf.response) & (np.abs(frf.response) > 0) & (frf.freq_hz > 0)
    f, h = frf.freq_hz[ok], frf.response[ok]
    fit, trials = choose_order(f, h, _weight(frf)[ok])
    return TransferModel(fit, specimen, trials)
