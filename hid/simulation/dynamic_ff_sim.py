"""The designed dynamic force feedforward (:mod:`hid.design.dynamic_ff`) in the simulated
controller, and the tracking error with and without it from the time-domain runs.

The feedforward term beyond the static ff_if is ``(L / Bl) s H(s) F`` coil volts, ``H``
the designed Butterworth low-pass and ``F`` the measured interface force; it runs as the
controller export writes it (:func:`hid.design.controller_export.dynamic_filter_ss`:
Tustin's map at the controller step). Per step: ``u = coil_voltage(...) + C w + D F_m``,
``w <- A w + B F_m``, then the amplifier limit ``u_max`` on the sum. It belongs to the
ff_if scheme (the static term ``R F / Bl`` is that scheme's).

``gains.dynamic_ff`` names the filter: ``"design"`` designs it as ``hid design`` does
(:func:`~hid.design.dynamic_ff.design_dynamic_ff` on the run's actuator, specimen
stiffness, Kp, step and delay, with the parameter file's measured noises), or
``"ORDER@CUTOFF_HZ"`` (e.g. ``"2@40"``) gives a Butterworth low-pass directly.

A run with the filter is repeated without it; :func:`comparison` is the rms of the
tracking error ``r - x`` over the last half of both records (the steady part) and their
ratio.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from hid.arguments import named
from hid.errors import SimulationError

#: the tracking errors are compared over this last fraction of the record
STEADY_FRACTION = 0.5


@dataclass(frozen=True)
class DynamicFFRun:
    """The discrete filter of the dynamic term: ``w+ = A w + B F``, ``du = C w + D F``."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: float
    order: int
    cutoff_hz: float
    u_max: float | None = None     # the amplifier limit on the sum (attach moves it here)

    @property
    def n(self) -> int:
        return self.A.shape[0]

    def apply(self, u: float, w: np.ndarray, F: float, u_max: float | None):
        """(coil voltage with the dynamic term, the filter's next state); the sum is
        clipped at ``u_max`` (or the limit :func:`attach` moved here)."""
        u = u + float(self.C @ w) + self.D * F
        u_max = self.u_max if u_max is None else u_max
        if u_max is not None:
            u = min(max(u, -u_max), u_max)
        return u, self.A @ w + self.B * F


def _parse(spec: str) -> tuple[int, float] | None:
    """(order, cutoff) of ``"ORDER@CUTOFF_HZ"``; None for ``"design"``."""
    if spec == "design":
        return None
    try:
        n, fc = spec.split("@")
        n, fc = int(n), float(fc)
    except ValueError:
        n, fc = 0, 0.0
    if n not in (1, 2, 3, 4) or not 0 < fc < np.inf:
        raise SimulationError(named("gains.dynamic_ff"), f" = {spec!r}: give 'design' or "
                              "'ORDER@CUTOFF_HZ' (order 1-4, cutoff > 0 Hz, e.g. '2@40')")
    return n, fc


def make_dynamic_ff(spec: str | None, scheme: str, act, K: float, kp: float, dt: float,
                    delay: float | None, ps=None) -> DynamicFFRun | None:
    """The filter ``spec`` names (module doc) for the run, None for none; ``delay`` None
    is the actuator's tau_xs_v."""
    if spec is None:
        return None
    delay = act.delay("xs_v") if delay is None else delay
    from hid.design.controller_export import dynamic_filter_ss
    from hid.design.dynamic_ff import butterworth, design_dynamic_ff, measured_noise
    from hid.models.specimens import Specimen

    if scheme != "ff_if":
        raise SimulationError(named("gains.dynamic_ff"), ": the dynamic force feedforward "
                              f"extends the ff_if scheme, not '{scheme}'; set ",
                              named("gains.scheme"), " = 'ff_if'")
    how = _parse(spec)
    if how is None:
        f_noise, x_noise = measured_noise(ps) if ps is not None else (None, None)
        dff = design_dynamic_ff(act, Specimen(K), kp, dt, delay or None, f_noise, x_noise)
        if dff is None:
            raise SimulationError(named("gains.dynamic_ff"), " = 'design': no filter keeps "
                                  "the delay margin and the load-cell noise within bounds "
                                  "here (hid design says so too); give 'ORDER@CUTOFF_HZ' "
                                  "or leave it out")
        filt = dff.filter
    else:
        filt = butterworth(*how)

    class _Coil:                       # what dynamic_filter_ss reads of a design
        coil, filter = (act.R, act.L, act.Bl), filt

    A, B, C, D = dynamic_filter_ss(_Coil, dt)
    return DynamicFFRun(np.asarray(A, float), np.asarray(B, float)[:, 0],
                        np.asarray(C, float)[0], float(D[0, 0]), filt.order,
                        float(filt.cutoff_hz))


def attach(loop, dff: DynamicFFRun | None) -> None:
    """Give the hybrid loop (:class:`~hid.simulation.hybrid.HybridLoop`) the filter: its
    state joins the loop's flat state (slot ``fs``); the loop stays linear (the LTI fast
    path runs it) but the compiled kernel does not know it (the Python path runs it)."""
    if dff is None or loop.dact is None:
        return
    from hid.simulation.hybrid import Layout

    L = loop.lay
    loop.lay = Layout(L.n, L.p, L.d, L.ideal, g=L.g, s=L.s, f=dff.n)
    # the amplifier limits the sum, not the P law alone: the limit moves to the filter
    loop.dff = replace(dff, u_max=loop.ctrl.u_max)
    loop.ctrl = replace(loop.ctrl, u_max=None)


def error_rms(r: np.ndarray, x: np.ndarray) -> float:
    """rms of r - x over the last :data:`STEADY_FRACTION` of the record, m."""
    n = len(x)
    k = int(n * (1 - STEADY_FRACTION))
    e = np.asarray(r[:n], float)[k:] - np.asarray(x, float)[k:]
    return float(np.sqrt(np.mean(e ** 2))) if e.size else float("nan")


def comparison(dff: DynamicFFRun, with_: tuple, without: tuple, t_end: float) -> dict:
    """The JSON of the with/without comparison (time domain); ``with_`` and ``without``
    are each run's (r, x): in the hybrid test the target r is the run's own."""
    w, wo = error_rms(*with_), error_rms(*without)
    return {"order": dff.order, "cutoff_hz": dff.cutoff_hz, "error_rms_with_m": w,
            "error_rms_without_m": wo, "ratio": w / wo if wo > 0 else float("nan"),
            "window_s": [float(t_end * (1 - STEADY_FRACTION)), float(t_end)]}


def line(c: dict) -> str:
    """The report line of :func:`comparison`."""
    return (f"dynamic feedforward (Butterworth {c['order']}, {c['cutoff_hz']:.4g} Hz): "
            f"tracking error rms {c['error_rms_with_m'] * 1e3:.4g} mm with it, "
            f"{c['error_rms_without_m'] * 1e3:.4g} mm without (ratio {c['ratio']:.4g}, "
            f"time domain, t = {c['window_s'][0]:.3g}..{c['window_s'][1]:.3g} s)")


__all__ = ["DynamicFFRun", "make_dynamic_ff", "attach", "comparison", "error_rms", "line"]
