"""The time histories of a hybrid run, one documented attribute each (SI units).

In the manner of python-control's ``TimeResponseData``: ``res.histories.x_meas`` is the
measured actuator displacement, ``res.histories.u[:, 2]`` the third DOF's relative
displacement. A history a run does not have (the coil of a transfer-system run, the
command of an electromagnetic one) is None. For the code that names histories by
string (the run-file writer, old notebooks) a :class:`Histories` is also a read-only
Mapping of the histories it has: ``H["u"]``, ``"u_coil" in H``, ``H.keys()``,
``dict(H)``.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from dataclasses import dataclass, fields, replace

import numpy as np


@dataclass(frozen=True, eq=False, repr=False, kw_only=True)
class Histories(Mapping):
    """Time histories of one run on the controller step (SI), by attribute.

    ``u``, ``v``, ``a`` are (steps x DOFs); every other history is one value per step,
    or None when this run does not record it. The loop registers ``r`` .. ``u_coil``
    are those of :data:`hid.simulation.hybrid.REGISTERS`.

    Parameters
    ----------
    u : numpy.ndarray
        Displacement of each DOF relative to the ground, m (steps x DOFs).
    v : numpy.ndarray
        Velocity of each DOF relative to the ground, m/s (steps x DOFs).
    a : numpy.ndarray
        Acceleration of each DOF relative to the ground, m/s^2 (steps x DOFs).
    r : numpy.ndarray, optional
        Target displacement from the integrator, m.
    r_sent : numpy.ndarray, optional
        Command sent to the actuator (after extrapolation), m.
    x : numpy.ndarray, optional
        Applied actuator displacement, m.
    v_act : numpy.ndarray, optional
        Actuator velocity, m/s.
    x_meas : numpy.ndarray, optional
        Measured actuator displacement (with sensor noise), m.
    F : numpy.ndarray, optional
        Interface (specimen) force, N.
    F_meas : numpy.ndarray, optional
        Measured interface force (with load-cell noise), N.
    F_fb : numpy.ndarray, optional
        Force fed back to the numerical model (with the I-modification), N.
    i : numpy.ndarray, optional
        Coil current, A (electromagnetic actuator only).
    u_coil : numpy.ndarray, optional
        Coil voltage commanded over the step ending here, V (electromagnetic only).
    command : numpy.ndarray, optional
        Command to the transfer system (controller output after the D/A), m
        (transfer-system runs only).
    ag : numpy.ndarray, optional
        Ground acceleration, m/s^2 (the hybrid run's histories only).
    F_ideal : numpy.ndarray, optional
        Force the specimen would give at the target r (perfect tracking), N.
    E_err : numpy.ndarray, optional
        Cumulative energy added by the tracking error, -int (F_fb - F_ideal) dr, J
        (eq 7.2); None when the specimen's own force is unknown.
    """

    u: np.ndarray
    v: np.ndarray
    a: np.ndarray
    r: np.ndarray | None = None
    r_sent: np.ndarray | None = None
    x: np.ndarray | None = None
    v_act: np.ndarray | None = None
    x_meas: np.ndarray | None = None
    F: np.ndarray | None = None
    F_meas: np.ndarray | None = None
    F_fb: np.ndarray | None = None
    i: np.ndarray | None = None
    u_coil: np.ndarray | None = None
    command: np.ndarray | None = None
    ag: np.ndarray | None = None
    F_ideal: np.ndarray | None = None
    E_err: np.ndarray | None = None

    @property
    def n_steps(self) -> int:
        """Number of recorded steps."""
        return len(self.u)

    @property
    def n_dof(self) -> int:
        """Number of DOFs of ``u``, ``v``, ``a``."""
        return int(np.shape(self.u)[1]) if np.ndim(self.u) == 2 else 0

    def truncated(self, n: int) -> Histories:
        """The same histories cut to their first ``n`` steps.

        Parameters
        ----------
        n : int
            Steps to keep.

        Returns
        -------
        Histories
            A new object; the arrays are views of this one's.
        """
        return replace(self, **{name: value[:n] for name, value in self.items()})

    # -- read-only Mapping of the histories present ---------------------------------

    def _names(self) -> list[str]:
        return [f.name for f in fields(self) if getattr(self, f.name) is not None]

    def __getitem__(self, name: str) -> np.ndarray:
        value = getattr(self, name, None) if name in _FIELDS else None
        if value is None:
            raise KeyError(name)
        return value

    def __iter__(self) -> Iterator[str]:
        return iter(self._names())

    def __len__(self) -> int:
        return len(self._names())

    def __repr__(self) -> str:
        return (f"Histories({self.n_steps} steps, {self.n_dof} DOFs: "
                f"{', '.join(self._names())})")


#: the attribute names of :class:`Histories`, in order
_FIELDS = frozenset(f.name for f in fields(Histories))

__all__ = ["Histories"]
