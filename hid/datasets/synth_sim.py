"""Exact continuous-time simulation of sampled lab runs (used by :mod:`hid.datasets.synth`).

Linear systems ``x' = A x + B u`` are simulated exactly for an input that is linear
between samples (first-order hold): the discrete transition matrices come from the
matrix exponential of an augmented matrix, and the recursion runs per mode of the
transition matrix as a first-order complex IIR filter (``scipy.signal.lfilter``), so
it is exact to rounding and fast. Outputs are evaluated at ``t_k - d`` for a channel
delay ``d`` that need not be a whole number of samples: the state is propagated
exactly from the last sample before ``t_k - d``.

Nonlinear runs (rubber-band stiffening, Coulomb friction) integrate the same state
space with an added interface force using an explicit Runge-Kutta 8(5,3) solver with
tight tolerances and dense output.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

import numpy as np
from scipy import integrate, linalg, signal

from hid.errors import SimulationError

#: largest condition number of the eigenvector matrix for the modal recursion; above it
#: the (slower) plain state recursion is used instead
MODAL_COND_MAX = 1e8
#: ODE tolerances for nonlinear runs (relative, and absolute per state scale)
ODE_RTOL = 1e-10
ODE_ATOL = 1e-13


def foh_matrices(A: np.ndarray, B: np.ndarray, tau: float,
                 dt: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(Phi, G0, G1) with x(t+tau) = Phi x(t) + G0 u_k + G1 u_{k+1} for FOH input.

    The input is ``u_k + (u_{k+1} - u_k) s / dt`` for ``0 <= s <= tau``.
    """
    n, m = B.shape
    M = np.zeros((n + 2 * m, n + 2 * m))
    M[:n, :n] = A
    M[:n, n:n + m] = B
    M[n:n + m, n + m:] = np.eye(m) / dt
    E = linalg.expm(M * tau)
    phi, ga, gb = E[:n, :n], E[:n, n:n + m], E[:n, n + m:]
    return phi, ga - gb, gb


def _states_modal(phi, g0, g1, u, x0):
    lam, V = np.linalg.eig(phi)
    if np.linalg.cond(V) > MODAL_COND_MAX:
        return None
    Vi = np.linalg.inv(V)
    drive = (Vi @ g0) @ u[:-1][None, :] + (Vi @ g1) @ u[1:][None, :]
    z0 = Vi @ x0
    z = np.empty((len(lam), len(u)), dtype=complex)
    z[:, 0] = z0
    if len(u) > 1:
        for i, li in enumerate(lam):
            z[i, 1:] = signal.lfilter([1.0], [1.0, -li], drive[i], zi=[li * z0[i]])[0]
    return (V @ z).real


def _states_loop(phi, g0, g1, u, x0):
    x = np.empty((len(x0), len(u)))
    x[:, 0] = x0
    for k in range(len(u) - 1):
        x[:, k + 1] = phi @ x[:, k] + g0[:, 0] * u[k] + g1[:, 0] * u[k + 1]
    return x


def simulate_foh(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                 u: np.ndarray, dt: float, x0: np.ndarray | None = None,
                 delays: Sequence[float] | None = None) -> np.ndarray:
    """Outputs ``y_j(t_k - delays[j])`` of a SISO-input system driven by FOH samples ``u``.

    ``C`` and ``D`` have one row per output (D a column of one input). Before t = 0 the
    input is zero and the state rests at ``x0``. Returns an array (n_outputs, len(u)).
    """
    A, B = np.atleast_2d(A), np.asarray(B, float).reshape(len(A), 1)
    C, D = np.atleast_2d(C), np.asarray(D, float).reshape(len(C))
    u = np.asarray(u, float)
    x0 = np.zeros(len(A)) if x0 is None else np.asarray(x0, float)
    phi, g0, g1 = foh_matrices(A, B, dt, dt)
    x = _states_modal(phi, g0, g1, u, x0)
    if x is None:
        x = _states_loop(phi, g0, g1, u, x0)
    delays = [0.0] * len(C) if delays is None else list(delays)
    y = np.empty((len(C), len(u)))
    for j, d in enumerate(delays):
        y[j] = _delayed_output(A, B, C[j], D[j], x, u, x0, dt, d)
    return y


def _delayed_output(A, B, c, d_, x, u, x0, dt, delay):
    """c x(t_k - delay) + d u(t_k - delay), exactly, from the grid states."""
    if delay < 0:
        raise SimulationError(f"channel delay {delay} s is negative")
    n = len(u)
    m = int(np.floor(delay / dt + 1e-12))
    frac = delay / dt - m
    if frac < 1e-12:  # whole samples: shift the grid output
        yg = c @ x + d_ * u
        rest = c @ x0
        out = np.full(n, rest)
        if m < n:
            out[m:] = yg[:n - m]
        return out
    tau = (1.0 - frac) * dt
    phi, g0, g1 = foh_matrices(A, B, tau, dt)
    j = np.arange(n) - m - 1  # sample before t_k - delay
    ok = j >= 0
    jj = j[ok]
    u1 = u[jj + 1]  # jj + 1 <= n - 1 - m < n
    xs = phi @ x[:, jj] + g0 @ u[jj][None, :] + g1 @ u1[None, :]
    ui = u[jj] + (u1 - u[jj]) * tau / dt
    out = np.full(n, c @ x0)
    out[ok] = c @ xs + d_ * ui  # before t = 0: at rest at x0 with zero input
    return out


def freq_response(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                  freq_hz: np.ndarray) -> np.ndarray:
    """C (jw I - A)^-1 B + D for each output row of C and each frequency: (n_out, n_f)."""
    A, B = np.atleast_2d(A), np.asarray(B, float).reshape(len(A), 1)
    C, D = np.atleast_2d(C), np.asarray(D, float).reshape(len(C))
    eye = np.eye(len(A))
    out = np.empty((len(C), len(freq_hz)), dtype=complex)
    for k, f in enumerate(np.asarray(freq_hz, float)):
        out[:, k] = (C @ np.linalg.solve(2j * np.pi * f * eye - A, B))[:, 0] + D
    return out


def simulate_nonlinear(A: np.ndarray, B: np.ndarray, C: np.ndarray, D: np.ndarray,
                       u: np.ndarray, dt: float, force: Callable[[np.ndarray], float],
                       x0: np.ndarray | None = None, delays: Sequence[float] | None = None,
                       ) -> np.ndarray:
    """Like :func:`simulate_foh` with an extra interface force ``force(state)``.

    ``B`` has two columns [stimulus, F] as in ``EMActuator.state_space``; ``D`` too.
    """
    A, B = np.atleast_2d(A), np.atleast_2d(B)
    C, D = np.atleast_2d(C), np.atleast_2d(D)
    u = np.asarray(u, float)
    n = len(u)
    x0 = np.zeros(len(A)) if x0 is None else np.asarray(x0, float)
    t_grid = np.arange(n) * dt

    def rhs(t: float, x: np.ndarray) -> np.ndarray:
        s = np.interp(t, t_grid, u, left=0.0, right=u[-1])
        return A @ x + B[:, 0] * s + B[:, 1] * force(x)

    scale = np.maximum(np.abs(x0), 1e-9)
    sol = integrate.solve_ivp(rhs, (0.0, t_grid[-1]), x0, method="DOP853", dense_output=True,
                              rtol=ODE_RTOL, atol=ODE_ATOL * np.maximum(scale, 1e-3),
                              max_step=dt)
    if not sol.success:
        raise SimulationError(f"nonlinear synthesis failed: {sol.message}")
    delays = [0.0] * len(C) if delays is None else list(delays)
    y = np.empty((len(C), n))
    for j, d in enumerate(delays):
        t = t_grid - d
        ok = t >= 0
        xs = np.repeat(x0[:, None], n, axis=1)
        xs[:, ok] = sol.sol(t[ok])
        s = np.where(ok, np.interp(t, t_grid, u, left=0.0), 0.0)
        f = np.array([force(xs[:, k]) for k in range(n)]) if np.any(D[j, 1:]) else 0.0
        y[j] = C[j] @ xs + D[j, 0] * s + (D[j, 1] * f if np.any(D[j, 1:]) else 0.0)
    return y
