"""The thesis's Simulink hybrid model (section 7.3, Fig 7.2), rebuilt for the stability bounds.

Independent of hid's loop code: only scipy and the structure's matrices. What the thesis did:

* the actuator enters as its *continuous closed loop* X/R (section 3.4 model, P controller,
  eq 7.7's FF_r command ``ff_r r`` with ``ff_r = 1 + k R / (Bl Kp)``): the controller is not
  sampled;
* that closed loop is discretised with Tustin (eq 7.4, ``s -> 2/h (z-1)/(z+1)``), giving
  eq 7.5/7.6 -- whose printed b_i lack the damping terms 4 h L c and 2 h^2 R c
  (:func:`eq_7_6` restores them; they equal the printed ones at c = 0);
* the numerical substructure is integrated with Newmark's constant average acceleration
  (section 7.2), the measured force ``k_1 x`` on its first storey (eq 7.3);
* the discrete transfer function has direct feedthrough (a_1/b_1 != 0) and so has CAA, so
  the loop is algebraic; Simulink solves it (``coupling="implicit"``). ``"lagged"`` feeds
  the previous step's force instead, the other way to break it.

:func:`one_step_map` is the loop's linear one-step map, state ``[u, v, a, s, x]`` (storeys'
displacements, velocities, accelerations; the discrete actuator's states; its output).
"""

from __future__ import annotations

import numpy as np
from scipy.signal import cont2discrete


def actuator_closed_loop(kp, scheme, act, k_spec):
    """(A, B, C, D) of X/R: m x'' + c x' + k x = Bl i, L i' + R i + Bl x' = Kp (ff r - x)."""
    m, c, Bl, L, R = act["m"], act["c"], act["Bl"], act["L"], act["R"]
    ff = 1.0 + k_spec * R / (Bl * kp) if scheme == "ff_r" else 1.0
    A = np.array([[0.0, 1.0, 0.0],
                  [-k_spec / m, -c / m, Bl / m],
                  [-kp / L, -Bl / L, -R / L]])
    B = np.array([[0.0], [0.0], [kp * ff / L]])
    return A, B, np.array([[1.0, 0.0, 0.0]]), np.zeros((1, 1))


def eq_7_6(kp, act, k_spec, h):
    """(a_1..a_4, b_1..b_4) of eq 7.5/7.6, derived: Tustin of Kp Bl / den(s), with
    den = L m s^3 + (L c + R m) s^2 + (L k + R c + Bl^2) s + (R k + Bl Kp) (no FF factor)."""
    m, c, Bl, L, R = act["m"], act["c"], act["Bl"], act["L"], act["R"]
    d3, d2, d1, d0 = L * m, L * c + R * m, L * k_spec + R * c + Bl ** 2, R * k_spec + Bl * kp
    # h^3 (z+1)^3 den(2/h (z-1)/(z+1)), coefficients of z^3 .. z^0
    b = (8 * d3 * np.array([1, -3, 3, -1]) + 4 * h * d2 * np.array([1, -1, -1, 1])
         + 2 * h * h * d1 * np.array([1, 1, -1, -1]) + h ** 3 * d0 * np.array([1, 3, 3, 1]))
    a = Bl * kp * h ** 3 * np.array([1.0, 3.0, 3.0, 1.0])
    return a, b


def one_step_map(kp, scheme, act, structure, h, coupling="implicit", method="bilinear"):
    """Phi with z_{n+1} = Phi z_n: CAA on the numerical substructure, discrete X/R actuator."""
    M, Cn, Kn = structure.numerical()
    b = structure.physical_vector()
    k1 = structure.physical_stiffness
    Ad, Bd, Cd, Dd, _ = cont2discrete(actuator_closed_loop(kp, scheme, act, k1), h,
                                      method=method)
    n, na = len(b), Ad.shape[0]
    iu, iv, ia = slice(0, n), slice(n, 2 * n), slice(2 * n, 3 * n)
    js, ix, N = slice(3 * n, 3 * n + na), 3 * n + na, 3 * n + na + 1
    E, F, eye = np.zeros((N, N)), np.zeros((N, N)), np.eye(n)
    # equilibrium at t_n+1: M a + C_n v + K_n u = -b k_1 x (x at n+1, or at n if lagged)
    E[iu, iu], E[iu, iv], E[iu, ia] = Kn, Cn, M
    if coupling == "implicit":
        E[iu, ix] = k1 * b
    elif coupling == "lagged":
        F[iu, ix] = -k1 * b
    else:
        raise ValueError(coupling)
    # CAA: u+ = u + h v + h^2/4 (a + a+), v+ = v + h/2 (a + a+)
    E[iv, iu], E[iv, ia] = eye, -h * h / 4 * eye
    F[iv, iu], F[iv, iv], F[iv, ia] = eye, h * eye, h * h / 4 * eye
    E[ia, iv], E[ia, ia] = eye, -h / 2 * eye
    F[ia, iv], F[ia, ia] = eye, h / 2 * eye
    # actuator: s+ = Ad s + Bd r, x+ = Cd s+ + Dd r+, r = b . u (the command)
    E[js, js], F[js, js], F[js, iu] = np.eye(na), Ad, Bd @ b[None, :]
    E[ix, js], E[ix, iu], E[ix, ix] = -Cd[0], -Dd[0, 0] * b, 1.0
    return np.linalg.solve(E, F)


def spectral_radius(*args, **kw) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(one_step_map(*args, **kw)))))


def bounds(scheme, act, structure, h, kp_grid, rtol=1e-7, **kw):
    """The Kp values on ``kp_grid``'s span where the spectral radius crosses 1, bisected."""
    def stable(kp):
        return spectral_radius(kp, scheme, act, structure, h, **kw) < 1.0 + 1e-9

    ok = [stable(k) for k in kp_grid]
    edges = []
    for i in range(len(kp_grid) - 1):
        if ok[i] == ok[i + 1]:
            continue
        lo, hi = kp_grid[i], kp_grid[i + 1]
        while hi - lo > rtol * lo:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if stable(mid) == ok[i] else (lo, mid)
        edges.append(0.5 * (lo + hi))
    return np.array(edges)
