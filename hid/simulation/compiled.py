"""The general per-step hybrid loop, compiled (numba): nonlinear specimens, saturation, PID,
I-modification, extrapolation and a time-varying Kp, at 10^6 steps/s and more.

The step is :meth:`hid.simulation.hybrid.HybridLoop.step`, line for line, on the same flat
state vector (:class:`~hid.simulation.hybrid.Layout`), so the recorded histories are the
same columns; it is :mod:`hid.simulation.em_step`'s, which the single run (the flat-state
step of the one engine, :mod:`hid.simulation.loop_kernel`; the tracking test runs the
same step in tracking mode, :mod:`hid.simulation.tracking_compiled`) and the Monte-Carlo
batch (:mod:`hid.simulation.batch_kernel`) share: both take :func:`stack`'s arguments, a single
run being the batch of one draw. What is linear in the step is taken from the Python
objects by probing them with unit vectors (as :meth:`HybridLoop.lti` does): the
integrator's predictor ``u~ = P s`` and corrector ``s' = C_s s + C_u u~ + c_F F_fb + c_g
ag'`` (s = u, v, a, the restoring force and the ground acceleration), and the
controller's feedforward gains
(read off :func:`hid.models.control.coil_voltage`). The actuator's exact discretisation
(Phi, G0, G1 and the delay line) and its RK4 with a nonlinear specimen force are written
out as in :class:`~hid.simulation.actuator.DiscreteActuator`. The specimen laws of
:mod:`hid.models.nonlinear` are coded here by kind (linear, stiffening, contact,
friction); another specimen object has no compiled form (:func:`supported` is False)
and runs on the Python path.

Results equal the Python path's to rounding (the probed matrices sum in another order):
peaks agree to 1e-9 relative (tests/simulation/test_sim_compiled.py).
"""

from __future__ import annotations

import numpy as np

from hid.models.control import coil_voltage
from hid.models.nonlinear import Contact, CoulombFriction, LinearSpecimen, StiffeningSpring
from hid.simulation.hybrid import REGISTERS, HybridLoop
from hid.simulation.integrators import State

#: specimen kinds of the kernel
SPECIMEN_CODES = {LinearSpecimen: 0, StiffeningSpring: 1, Contact: 2, CoulombFriction: 3}
#: the recorded columns (full state indices) are checked for divergence every step
SCHEME_CODES = {"none": 0, "ff_r": 1, "ff_x": 2, "ff_if": 3}
#: steps per kernel call when progress is reported
PROGRESS_STEPS = 1 << 16
#: arguments of :func:`arguments` that are the same for every draw of a batch (integers,
#: flags and the layout); :func:`stack` stacks the others along a leading draw axis
#: the kernel's amplifier block of a tracking run (:mod:`hid.simulation.tracking_step`):
#: empty for the hybrid loop
NO_TRACKING = np.zeros(0)
SHARED = {7: "p", 8: "ideal", 9: "linear", 18: "code", 20: "h", 21: "lay", 22: "n"}


def supported(loop: HybridLoop) -> bool:
    """Whether the loop's specimen has a compiled force law (and numba is installed); a
    gain schedule (eq 7.13, its own state in the layout), a lossy coil (its branch
    states after [x, x', i]; the kernel steps three), the current clamp and end stops
    (:mod:`hid.simulation.saturation`) and the dynamic feedforward run on the Python path."""
    try:
        import numba  # noqa: F401
    except ImportError:  # pragma: no cover - numba is a dependency
        return False
    return (type(loop.spec) in SPECIMEN_CODES and loop.sched is None
            and (loop.dact is None or loop.dact.n == 3)
            and getattr(loop, "sat", None) is None   # the current clamp, end stops
            and getattr(loop, "dff", None) is None)  # the dynamic feedforward's filter


def _specimen_params(spec) -> tuple[int, np.ndarray]:
    code = SPECIMEN_CODES[type(spec)]
    if code == 0:
        p = (spec.K, spec.C, spec.M)
    elif code == 1:
        p = (spec.k1, spec.x_ref, 0.0)
    elif code == 2:
        p = (spec.k, spec.gap, 0.0)
    else:
        p = (spec.F_c, spec.v_s, spec.c)
    return code, np.array(p, float)


def _integrator_maps(loop: HybridLoop):
    """(P, C_s, C_u, c_F, c_g): the predictor and corrector as matrices (probed)."""
    st, n, Mr = loop.st, loop.st.n, loop.Mr
    ns = 3 * n + 2

    def state(x):
        return State(x[:n], x[n:2 * n], x[2 * n:3 * n], float(x[3 * n]), Mr * x[3 * n + 1])

    def corr(x, ut, f, g):
        s1 = st.correct(state(x), ut, f, Mr * g)
        return np.r_[s1.u, s1.v, s1.a, s1.r]

    eye = np.eye(ns)
    P = np.column_stack([st.predict(state(eye[j])) for j in range(ns)])
    zs, zu = np.zeros(ns), np.zeros(n)
    Cs = np.column_stack([corr(eye[j], zu, 0.0, 0.0) for j in range(ns)])
    Cu = np.column_stack([corr(zs, np.eye(n)[j], 0.0, 0.0) for j in range(n)])
    return P, Cs, Cu, corr(zs, zu, 1.0, 0.0), corr(zs, zu, 0.0, 1.0)


def _layout(loop: HybridLoop) -> np.ndarray:
    L = loop.lay
    names = ["u", "rint", "ag", "rh", "q", "xh", "sh", "eint", "eprev"]
    return np.array([L.sl[k].start for k in names] + [L.idx(r) for r in REGISTERS], np.int64)


def controller_array(c, R: float, Bl: float) -> np.ndarray:
    """The kernel's controller: scheme, Ki, Kd, K_I, u_max and the feedforward gains of
    the ControllerSpec ``c`` (read off coil_voltage)."""
    gains = [coil_voltage(c.scheme, 0.0, 1.0, 0.0, 0.0, c.k_ff, R, Bl),
             coil_voltage(c.scheme, 0.0, 0.0, 1.0, 0.0, c.k_ff, R, Bl),
             coil_voltage(c.scheme, 0.0, 0.0, 0.0, 1.0, c.k_ff, R, Bl)]
    return np.array([SCHEME_CODES[c.scheme], c.ki, c.kd, c.k_i,
                     np.inf if c.u_max is None else c.u_max, *gains], float)


def arguments(loop: HybridLoop) -> tuple:
    """The kernel's arrays and scalars for ``loop`` (everything but the run's inputs)."""
    d = loop.dact
    P, Cs, Cu, cF, cg = _integrator_maps(loop)
    code, sp = _specimen_params(loop.spec)
    ctrl = controller_array(loop.ctrl, loop.R, loop.Bl)
    if d is None:
        act = (np.zeros((3, 3)), np.zeros(3), np.zeros(3), np.zeros((3, 3)), np.zeros(3),
               np.zeros(3), np.array([0.0, 0.0, 1.0, 1.0]))
    else:
        act = (d.Phi, d.G0, d.G1, d.A, d.B_s, d.B_F,
               np.array([d.d, d.f, d.G_v, d.substeps], float))
    return (P, Cs, Cu, cF, cg, loop.st.b.copy(), loop.wts.copy(), loop.p, d is None,
            bool(loop.exact_plant), ctrl, *act, code, sp,
            loop.h, _layout(loop), loop.st.n)


def stack(args: list[tuple]) -> list:
    """The kernels' arguments for a batch of loops' :func:`arguments` (one loop: a single
    run): the :data:`SHARED` ones from the first, the others stacked along a draw axis.
    The loops must share the shared ones (:mod:`hid.simulation.monte_carlo_batch` groups
    them so)."""
    first = args[0]
    out = [first[j] if j in SHARED else np.array([a[j] for a in args], float)
           for j in range(len(first))]
    out[21] = np.asarray(first[21], np.int64)
    out[18] = int(first[18])
    return out


def per_step(loop: HybridLoop, ag, W, limit: float, check, keep, fast: bool | None,
             progress=None):
    """The per-step run of :func:`hid.simulation.simulate.simulate`: compiled unless
    ``fast`` is False (the Python reference) or the specimen has no compiled law."""
    if fast is not False and supported(loop):
        return run_compiled(loop, ag, W, limit, check, keep, progress=progress)
    Z, k = loop.run_loop(ag, W, limit, check, progress=progress)
    return Z[:, keep], k


def run_compiled(loop: HybridLoop, ag: np.ndarray, W: np.ndarray, limit: float,
                 check: np.ndarray, keep: np.ndarray | None = None,
                 kp: np.ndarray | None = None, progress=None):
    """Run the loop compiled: (Z[:, keep], index of divergence or None), as
    :meth:`HybridLoop.run_loop` then ``[:, keep]``.

    Parameters
    ----------
    loop : HybridLoop
        The assembled loop (its specimen must be :func:`supported`).
    ag, W : numpy.ndarray
        The ground acceleration (m/s^2) and the step inputs (:meth:`HybridLoop.inputs`).
    limit : float
        The divergence limit on the ``check`` states (m).
    check, keep : numpy.ndarray
        Indices of the full state checked for divergence, and recorded (default all).
    kp : numpy.ndarray, optional
        Kp at every step (V/m; ``kp[n]`` is used in the step into t_n, length len(ag));
        None for the controller's constant Kp.
    progress : callable, optional
        ``progress(fraction)`` every :data:`PROGRESS_STEPS` steps.

    Returns
    -------
    tuple
        (recorded states, step index of divergence or None).
    """
    from hid.simulation.loop_kernel import kernel, no_modal

    N = len(ag)
    keep = np.arange(loop.lay.size) if keep is None else np.asarray(keep, np.int64)
    kps = np.full(N, loop.ctrl.kp) if kp is None else np.asarray(kp, float)
    if kps.shape != (N,):
        from hid.errors import SimulationError

        raise SimulationError(f"kp: {kps.shape[0]} gains for {N} steps; give one per step")
    args = stack([arguments(loop)])
    Z = np.empty((N, len(keep)))
    z = loop.initial(ag[0])[None, :].copy()      # the batch of one draw
    Z[0] = z[0, keep]
    W = np.ascontiguousarray(W, float)
    check = np.asarray(check, np.int64)
    step = N if progress is None else PROGRESS_STEPS
    for n0 in range(1, N, step):
        n1 = min(N, n0 + step)
        k = kernel(no_modal(), (z, W, kps, NO_TRACKING, *args), False, n0, n1, float(limit),
                   1, check, keep, Z)
        if k >= 0:
            return Z[:k + 1], int(k)
        if progress is not None:
            progress(n1 / N)
    return Z, None
