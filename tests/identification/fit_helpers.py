"""Synthetic truth for the identification tests, independent of hid's transfer functions.

Responses come from the state space of :class:`EMActuator` (``C (jwI - A)^-1 B + D`` in
modal form), not from ``EMActuator.tf``; periodic signals are exact
steady states (inverse FFT of the line spectrum); FRF tables get complex Gaussian noise
of a stated variance.
"""

import numpy as np

from hid.data.recording import FRF, Channel, Recording
from hid.models import thesis_actuator

OUT = {"displacement": 0, "velocity": 1, "acceleration": 2, "current": 3}
ROLE = {"x": "displacement", "v": "velocity", "a": "acceleration", "i": "current",
        "s": "stimulus", "u": "voltage"}
MODE = {"c": "current", "v": "voltage"}


def ss_response(act, mode, role, w):
    """Frequency response stimulus -> role from the state space (scipy.signal)."""
    A, B, C, D = act.state_space(mode)
    i = OUT[role]
    lam, V = np.linalg.eig(A)  # modal form: C V (jw - lam)^-1 V^-1 B + D
    cv, vb = C[i] @ V, np.linalg.solve(V, B[:, 0])
    w = np.atleast_1d(np.asarray(w, float))
    return (cv * vb / (1j * w[:, None] - lam[None, :])).sum(axis=1) + D[i, 0]


def true_path(act, path, f, tau=0.0, added_mass=0.0):
    """A path's response from the state space; ui_v from G_v / (i/s)."""
    a = act.with_specimen(M=added_mass)
    w = 2 * np.pi * np.asarray(f, float)
    mode = MODE[path[3]]
    if path == "ui_v":
        h = a.G_v / ss_response(a, "voltage", "current", w)
    elif path[1] == "i":
        h = ss_response(a, mode, ROLE[path[0]], w) / ss_response(a, mode, "current", w)
    else:
        h = ss_response(a, mode, ROLE[path[0]], w)
    return h * np.exp(-1j * w * tau)


def noisy_frf(act, path, f, rel, rng, tau=0.0, added_mass=0.0, name=None):
    """FRF table with complex Gaussian noise of std rel*|H| per line (variance stated)."""
    h = true_path(act, path, f, tau, added_mass)
    var = (rel * np.abs(h)) ** 2
    noise = np.sqrt(var / 2) * (rng.standard_normal(len(f)) + 1j * rng.standard_normal(len(f)))
    frf = FRF(f, h + noise, ROLE[path[1]], ROLE[path[0]], MODE[path[3]], None, var,
              name or path, {"added_mass": added_mass})
    return frf


def multisine(n, fs, f_lo, f_hi, rng, rms=0.1, odd=True, detection=False):
    """Random-phase (odd) multisine of one period of n samples.

    ``detection`` leaves out every fourth odd line, where odd-order distortion shows.
    """
    k = np.arange(1, n // 2)
    f = k * fs / n
    k = k[(f >= f_lo) & (f <= f_hi)]
    if odd:
        k = k[k % 2 == 1]
    if detection:
        k = k[(k // 2) % 4 != 3]
    X = np.zeros(n // 2 + 1, complex)
    X[k] = np.exp(1j * rng.uniform(0, 2 * np.pi, len(k)))
    x = np.fft.irfft(X, n)
    return x / np.std(x) * rms


def periodic_outputs(act, mode, u, fs, delays):
    """Exact periodic steady-state outputs (u is a whole number of periods)."""
    n = len(u)
    U = np.fft.rfft(u)
    w = 2 * np.pi * np.fft.rfftfreq(n, 1 / fs)
    out = {}
    A, B, C, D = act.state_space(mode)
    for role, i in OUT.items():
        h = np.empty(len(w), complex)
        h[1:] = ss_response(act, mode, role, w[1:])
        h[0] = C[i] @ np.linalg.solve(-A, B[:, 0]) + D[i, 0]
        out[role] = np.fft.irfft(h * np.exp(-1j * w * delays.get(role, 0.0)) * U, n)
    return out


def recording(act, mode, u, fs, noise, rng, delays, roles=("displacement", "current"),
              stimulus="multisine", name="run", metadata=None):
    """A Recording of the periodic response with white sensor noise (std per role)."""
    y = periodic_outputs(act, mode, u, fs, delays)
    ch = [Channel("stimulus", "stimulus", u, "V", "V")]
    for r in roles:
        ch.append(Channel(r, r, y[r] + rng.normal(0, noise[r], len(u)), "m", "m"))
    return Recording(name, fs, ch, mode, stimulus, metadata=dict(metadata or {}))


def decay_signal(t, x0, wn, zeta, offset=0.0, drift=0.0):
    """Released from rest at x0: x = x0 e^{-a t}(cos wd t + a/wd sin wd t) + offset + drift t."""
    a = zeta * wn
    wd = wn * np.sqrt(1 - zeta ** 2)
    return x0 * np.exp(-a * t) * (np.cos(wd * t) + a / wd * np.sin(wd * t)) + offset + drift * t


def thesis():
    return thesis_actuator()


def coulomb_decay(t, x0, wn, step):
    """Exact dry-friction decay: half cycles about +-step (= F/k) until it sticks."""
    x = np.empty_like(t)
    xs, t0 = x0, 0.0
    while abs(xs) > step:
        c = step * np.sign(xs)
        sel = (t >= t0) & (t < t0 + np.pi / wn)
        x[sel] = c + (xs - c) * np.cos(wn * (t[sel] - t0))
        xs, t0 = 2 * c - xs, t0 + np.pi / wn
    x[t >= t0] = xs
    return x
