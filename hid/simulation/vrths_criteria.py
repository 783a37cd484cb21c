"""The vRTHS benchmark's evaluation criteria J1-J9 (companion code's order).

``sigma`` is the standard deviation. Tracking (target = numerical first-floor
displacement, xm = measured specimen displacement):

* J1 delay (ms): the lag of 0-49 samples maximising the correlation coefficient of the
  target and the lagged xm,
* J2 = 100 sigma(xm - target) / sigma(target), J3 = 100 max|xm - target| / max|target|.

Against the reference structure's own response ``x_ref`` to the same scaled record:
J4, J5 NRMS and peak error of floor 1 (xm), J6, J7 NRMS of floors 2 and 3, J8, J9 peak
errors of floors 2 and 3 (all in %).
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

#: lags (samples) J1 searches
MAX_LAG = 49
NAMES = tuple(f"J{i}" for i in range(1, 10))


def tracking_delay(target: np.ndarray, xm: np.ndarray, h: float, max_lag: int = MAX_LAG
                   ) -> float:
    """J1 (s): the lag in 0..max_lag of the highest correlation coefficient."""
    a_all, b_all = np.asarray(target, float), np.asarray(xm, float)
    n = len(a_all)
    # running sums give every segment's mean and variance exactly (no per-lag copies)
    ca, cb = np.r_[0.0, np.cumsum(a_all)], np.r_[0.0, np.cumsum(b_all)]
    ca2, cb2 = np.r_[0.0, np.cumsum(a_all ** 2)], np.r_[0.0, np.cumsum(b_all ** 2)]
    best, lag = -np.inf, 0
    for k in range(min(max_lag, n - 2) + 1):
        m = n - k
        sa, sb = ca[m], cb[n] - cb[k]
        va = ca2[m] - sa * sa / m
        vb = cb2[n] - cb2[k] - sb * sb / m
        if not (va > 0 and vb > 0):
            continue
        r = (a_all[:m] @ b_all[k:] - sa * sb / m) / np.sqrt(va * vb)
        if r > best:
            best, lag = r, k
    return lag * h


def nrms(x: np.ndarray, ref: np.ndarray) -> float:
    s = np.std(ref)
    return float(100 * np.std(x - ref) / s) if s > 0 else float("nan")


def peak(x: np.ndarray, ref: np.ndarray) -> float:
    m = np.max(np.abs(ref))
    return float(100 * np.max(np.abs(x - ref)) / m) if m > 0 else float("nan")


def criteria(target: np.ndarray, xm: np.ndarray, floors: np.ndarray, ref: np.ndarray,
             h: float) -> dict[str, float]:
    """J1 (ms) .. J9 (%). ``floors`` and ``ref`` are (n, 3): the hybrid and reference
    floor displacements (floor 1 of the hybrid is xm)."""
    return {
        "J1": 1e3 * tracking_delay(target, xm, h),
        "J2": nrms(xm, target), "J3": peak(xm, target),
        "J4": nrms(floors[:, 0], ref[:, 0]), "J5": peak(floors[:, 0], ref[:, 0]),
        "J6": nrms(floors[:, 1], ref[:, 1]), "J7": nrms(floors[:, 2], ref[:, 2]),
        "J8": peak(floors[:, 1], ref[:, 1]), "J9": peak(floors[:, 2], ref[:, 2]),
    }


@dataclass(frozen=True)
class Criteria(Mapping):
    """J1-J3 of a transfer-system run, and its floor errors against the reference.

    A 3-DOF structure tested at its first floor has the benchmark's J4-J9; any other
    has per-DOF NRMS and peak errors instead. ``to_dict()`` is the form of
    ``summary()["J"]`` (J1, J2, J3, then J4..J9 or ``nrms_u1``, ``peak_u1``, ...); the
    object is also a read-only Mapping of it (``J["J2"]``).

    Parameters
    ----------
    J1 : float
        Tracking delay, ms.
    J2 : float
        NRMS tracking error, %.
    J3 : float
        Peak tracking error, %.
    J4, J5, J6, J7, J8, J9 : float, optional
        The benchmark's floor errors, % (see the module doc); None when not defined.
    nrms_u : tuple of float, default ()
        NRMS error of each DOF against the reference, % (when J4-J9 are not defined).
    peak_u : tuple of float, default ()
        Peak error of each DOF against the reference, %.
    """

    J1: float
    J2: float
    J3: float
    J4: float | None = None
    J5: float | None = None
    J6: float | None = None
    J7: float | None = None
    J8: float | None = None
    J9: float | None = None
    nrms_u: tuple[float, ...] = ()
    peak_u: tuple[float, ...] = ()

    def to_dict(self) -> dict[str, Any]:
        """The criteria by name, as ``summary()["J"]`` gives them."""
        out = {n: getattr(self, n) for n in NAMES if getattr(self, n) is not None}
        for j, (nr, pk) in enumerate(zip(self.nrms_u, self.peak_u, strict=True)):
            out[f"nrms_u{j + 1}"] = nr
            out[f"peak_u{j + 1}"] = pk
        return out

    def __getitem__(self, key: str) -> float:
        return self.to_dict()[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self.to_dict())

    def __len__(self) -> int:
        return len(self.to_dict())
