"""Numerical substructures: N-DOF chains of masses, springs and dampers, or M, C, K.

A chain has mass i joined to mass i-1 (ground for i = 1) by spring k_i and dashpot c_i.
One spring may be marked physical: it is the specimen in the lab, removed from the
numerical K (and its dashpot from C) and replaced by the measured force (thesis eq 7.1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hid.errors import SchemaError

LB_S2_PER_IN = 175.126835  # kg per lb s^2/in
LB_PER_IN = 175.126835  # N/m per lb/in
LB_S_PER_IN = 175.126835  # N s/m per lb s/in


@dataclass(frozen=True)
class Structure:
    """M, C, K (SI) of the whole structure, the physical spring and where it acts.

    ``physical`` is the 0-based index of the physical spring in a chain (or None), and
    ``physical_dofs`` the DOFs it joins: (i,) to ground, or (i-1, i).
    """

    M: np.ndarray
    C: np.ndarray
    K: np.ndarray
    physical: int | None = None
    physical_stiffness: float = 0.0
    physical_damping: float = 0.0
    physical_dofs: tuple[int, ...] = ()
    influence: np.ndarray | None = None

    @property
    def n(self) -> int:
        return self.M.shape[0]

    @property
    def r(self) -> np.ndarray:
        """Ground-motion influence vector (ones for a chain)."""
        return np.ones(self.n) if self.influence is None else self.influence

    def physical_vector(self) -> np.ndarray:
        """b with the specimen deformation d = b @ u (actuator displacement)."""
        b = np.zeros(self.n)
        if len(self.physical_dofs) == 1:
            b[self.physical_dofs[0]] = 1.0
        elif len(self.physical_dofs) == 2:
            b[self.physical_dofs[1]], b[self.physical_dofs[0]] = 1.0, -1.0
        return b

    def numerical(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(M, C, K) with the physical spring and its dashpot removed."""
        b = self.physical_vector()
        return (self.M, self.C - self.physical_damping * np.outer(b, b),
                self.K - self.physical_stiffness * np.outer(b, b))

    def eigenfrequencies_hz(self) -> np.ndarray:
        w2 = np.linalg.eigvals(np.linalg.solve(self.M, self.K)).real
        return np.sort(np.sqrt(np.abs(w2))) / (2 * np.pi)


def chain(masses, stiffnesses, dampings=None, physical_spring: int | None = 1) -> Structure:
    """A chain structure; ``physical_spring`` is 1-based as in the structure file."""
    m = np.asarray(masses, float)
    k = np.asarray(stiffnesses, float)
    c = np.zeros_like(k) if dampings is None else np.asarray(dampings, float)
    n = len(m)
    if len(k) != n or len(c) != n:
        raise SchemaError(f"chain: {n} masses need {n} stiffnesses and dampings "
                          f"(got {len(k)} and {len(c)})")
    if np.any(m <= 0) or np.any(k < 0) or np.any(c < 0):
        raise SchemaError("chain: masses must be > 0, stiffnesses and dampings >= 0")
    K, C = np.zeros((n, n)), np.zeros((n, n))
    for i in range(n):
        for mat, val in ((K, k[i]), (C, c[i])):
            mat[i, i] += val
            if i > 0:
                mat[i - 1, i - 1] += val
                mat[i - 1, i] -= val
                mat[i, i - 1] -= val
    if physical_spring is None:
        return Structure(np.diag(m), C, K)
    if not 1 <= physical_spring <= n:
        raise SchemaError(f"physical_spring = {physical_spring} is out of range; the chain "
                          f"has springs 1 to {n}")
    j = physical_spring - 1
    dofs = (j,) if j == 0 else (j - 1, j)
    return Structure(np.diag(m), C, K, j, float(k[j]), float(c[j]), dofs)


def thesis_structure() -> Structure:
    """Figure 7.1's 3-DOF chain as in experiment 3 (section 7.5.3): m = 0.02 lb s^2/in,
    k = 23 lb/in, c = 0.1 lb s/in on each storey; the first spring is physical."""
    m, k, c = 0.02 * LB_S2_PER_IN, 23 * LB_PER_IN, 0.1 * LB_S_PER_IN
    return chain([m] * 3, [k] * 3, [c] * 3, physical_spring=1)
