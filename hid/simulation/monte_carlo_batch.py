"""The draws of a Monte-Carlo chunk that run on the general compiled path, as one call of
:func:`hid.simulation.batch_kernel.batch_kernel` per group of like loops.

A draw's loop (built by :func:`hid.simulation.monte_carlo.draw_loop`) joins a batch when
it takes the compiled per-step path (a nonlinear loop whose specimen has a compiled law,
:func:`hid.simulation.compiled.supported`, with an actuator model, unless the run asks
for the Python reference with ``fast=False``). Loops batch together when their integer
structure (layout, delay line, RK4 substeps, specimen kind) is the same; their matrices
(each draw's actuator) are stacked along a draw axis. Linear loops run on the linear fast
path without histories (:mod:`hid.simulation.lti_peaks`), one call per group with the
same core states. The rest (the Python reference, a gain schedule) run one by one.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from hid.simulation import compiled
from hid.simulation.batch_kernel import batch_kernel

#: a linear loop whose spectral radius exceeds 1 by more than this is unstable (as
#: hid.simulation.monte_carlo.RADIUS_TOL)
RADIUS_TOL = 1e-7


def batchable(loop, fast: bool | None) -> bool:
    """Whether ``loop`` runs on the compiled per-step path (and so in a batch)."""
    return (fast is not False and not loop.linear and loop.dact is not None
            and compiled.supported(loop))


def _key(args: tuple) -> tuple:
    dpar = args[17]
    return (*(int(args[i]) if i != 20 else float(args[i]) for i in (7, 8, 9, 18, 20, 22)),
            tuple(args[21]), int(dpar[0]), float(dpar[1]), int(dpar[3]))


def run_batch(case: Any, loops: dict[int, Any], values: np.ndarray,
              unstable: np.ndarray) -> set[int]:
    """Run the batchable ``loops`` (draw index -> loop) of ``case`` and write each draw's
    quantities (as :func:`hid.simulation.monte_carlo.run_draw`: peaks of u_j, peak
    force, rms and peak tracking error, spectral radius NaN) into ``values[i]`` and its
    verdict into ``unstable[i]``. Returns the indices done."""
    groups: dict[tuple, list[tuple[int, Any, tuple]]] = {}
    linear = {i: loop for i, loop in loops.items() if loop.linear}
    if linear:
        _run_linear(case, linear, values, unstable)
    for i, loop in loops.items():
        if batchable(loop, case.fast):
            args = compiled.arguments(loop)
            groups.setdefault(_key(args), []).append((i, loop, args))
    done: set[int] = set(linear)
    for members in groups.values():
        _run_group(case, members, values, unstable)
        done.update(i for i, _, _ in members)
    return done


def _run_linear(case, loops: dict[int, Any], values: np.ndarray,
                unstable: np.ndarray) -> None:
    """The linear loops: peaks without histories (:mod:`hid.simulation.lti_peaks`), one
    compiled call per group of loops with the same core states; the spectral radius
    beside the run (an unstable loop is UNSTABLE even before it diverges)."""
    from hid.simulation.hybrid import spectral_radius
    from hid.simulation.lti_peaks import run_peaks, split

    first = next(iter(loops.values()))
    L, n = first.lay, first.lay.n
    W = first.inputs(case.ag, *case.noise)
    u = np.arange(L.sl["u"].start, L.sl["u"].stop)
    groups: dict[tuple, list] = {}
    for i, loop in loops.items():
        A, B, z0 = loop.lti()
        groups.setdefault(tuple(split(A, u)[0]), []).append((i, (A, B, z0 * case.ag[0])))
    for members in groups.values():
        systems = [s for _, s in members]
        peaks, rms, stop = run_peaks(systems, W, case.limit, u, L.idx("F"), L.idx("r"),
                                     L.idx("x"))
        for k, (i, (A, _, _)) in enumerate(members):
            radius = spectral_radius(A)
            values[i] = np.r_[peaks[k, :n + 1], rms[k], peaks[k, n + 1], radius]
            unstable[i] = stop[k] >= 0 or radius > 1 + RADIUS_TOL


def _run_group(case, members: list, values: np.ndarray, unstable: np.ndarray) -> None:
    first = members[0][1]
    L = first.lay
    W = np.ascontiguousarray(first.inputs(case.ag, *case.noise), float)
    check = np.r_[np.arange(L.sl["u"].start, L.sl["u"].stop), L.idx("x")].astype(np.int64)
    z = np.array([loop.initial(case.ag[0]) for _, loop, _ in members])
    kp = np.array([loop.ctrl.kp for _, loop, _ in members], float)
    stacked = compiled.stack([args for _, _, args in members])
    D, n = len(members), L.n
    peaks, sse = np.zeros((D, n + 2)), np.zeros(D)
    stop = np.full(D, -1, np.int64)
    batch_kernel(z, W, kp, float(case.limit), check, peaks, sse, stop, *stacked)
    rows = np.where(stop >= 0, stop + 1, len(case.ag))
    for k, (i, _, _) in enumerate(members):
        values[i] = np.r_[peaks[k, :n + 1], np.sqrt(sse[k] / rows[k]), peaks[k, n + 1],
                          np.nan]
        unstable[i] = stop[k] >= 0
