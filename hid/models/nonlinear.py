"""Specimen physics for simulation: linear and nonlinear force laws F(x, v, a).

``x`` is the specimen deformation (the actuator displacement, m; positive = the actuator
pushes into the specimen, "compression"), ``v`` its velocity, ``a`` its acceleration.
Every specimen gives its force, its initial tangent stiffness (what a design or an
I-modification would assume) and, when it is linear, the equivalent
:class:`~hid.models.specimens.Specimen` (so the simulation can integrate it exactly).

* :class:`LinearSpecimen` - mass-spring-damper ``F = M a + C v + K x`` (a spring has M=C=0).
* :class:`StiffeningSpring` - section 7.3.2: tangent stiffness ``k1 (1 + 2|x|/x_ref)``.
  The thesis writes ``k1 (1 + 2|x|)`` with x in inches, so ``x_ref`` defaults to
  0.0254 m; integrating the tangent stiffness gives ``F = k1 x (1 + |x|/x_ref)``.
* :class:`Contact` - section 6.6.2 (experiment 2): a stiffness ``k`` (5670 N/m) that acts
  only in compression beyond an optional gap, free in tension.
* :class:`CoulombFriction` - section 6.6.3: an MR friction damper of about 9 N,
  **smoothed** as ``F = F_c tanh(v / v_s)`` (v_s = 1 mm/s) plus an optional viscous
  part, so the force is continuous and the integrator needs no stick-slip events.
* ``"bouc_wen"`` - the Bouc-Wen hysteresis of
  :class:`~hid.models.identified_specimens.BoucWen` (a specimen with memory,
  :mod:`hid.models.hysteresis`): ``k`` the structure's stiffness, ``alpha`` 0.5,
  ``beta = gamma = 250 1/m`` and ``n = 1`` unless given (z saturates at
  ``(beta + gamma)^(-1/n)`` = 2 mm).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hid.errors import SchemaError
from hid.models.specimens import Specimen

INCH = 0.0254


@dataclass(frozen=True)
class LinearSpecimen:
    """F = M a + C v + K x."""

    K: float = 0.0
    C: float = 0.0
    M: float = 0.0
    kind: str = "linear"

    def force(self, x: float, v: float = 0.0, a: float = 0.0) -> float:
        return self.K * x + self.C * v + self.M * a

    @property
    def initial_stiffness(self) -> float:
        return self.K

    def linear(self) -> Specimen | None:
        return Specimen(self.K, self.C, self.M)


@dataclass(frozen=True)
class StiffeningSpring:
    """Tangent stiffness k1 (1 + 2|x|/x_ref): F = k1 x (1 + |x|/x_ref)."""

    k1: float
    x_ref: float = INCH
    kind: str = "stiffening"

    def force(self, x: float, v: float = 0.0, a: float = 0.0) -> float:
        return self.k1 * x * (1.0 + abs(x) / self.x_ref)

    def tangent_stiffness(self, x: float) -> float:
        return self.k1 * (1.0 + 2.0 * abs(x) / self.x_ref)

    @property
    def initial_stiffness(self) -> float:
        return self.k1

    def linear(self) -> Specimen | None:
        return None


@dataclass(frozen=True)
class Contact:
    """One-sided contact: F = k (x - gap) for x > gap (compression), else 0."""

    k: float = 5670.0
    gap: float = 0.0
    kind: str = "contact"

    def force(self, x: float, v: float = 0.0, a: float = 0.0) -> float:
        d = x - self.gap
        return self.k * d if d > 0.0 else 0.0

    @property
    def initial_stiffness(self) -> float:
        return self.k if self.gap <= 0 else 0.0

    def linear(self) -> Specimen | None:
        return None


@dataclass(frozen=True)
class CoulombFriction:
    """Smoothed Coulomb friction F_c tanh(v/v_s) plus viscous c v."""

    F_c: float = 9.0
    v_s: float = 1e-3
    c: float = 0.0
    kind: str = "friction"

    def force(self, x: float, v: float = 0.0, a: float = 0.0) -> float:
        return self.F_c * math.tanh(v / self.v_s) + self.c * v

    @property
    def initial_stiffness(self) -> float:
        return 0.0

    def linear(self) -> Specimen | None:
        return None


@dataclass(frozen=True)
class SpecimenKind:
    """One specimen a rehearsal can name: how to build it and what it takes.

    ``build(k, **options)`` returns the specimen object (anything with ``force``,
    ``initial_stiffness``, ``linear`` and ``kind``, like the classes above, and
    ``tangent_stiffness`` for a gain schedule); ``k`` is the structure's
    physical stiffness, the (initial) stiffness of kinds that have one.
    """

    name: str
    build: Callable[..., Any]
    summary: str
    options: tuple[str, ...] = ()


_KINDS: dict[str, SpecimenKind] = {}


def register_specimen(name: str, build: Callable[..., Any], summary: str,
                      options: tuple[str, ...] = ()) -> SpecimenKind:
    """Make ``name`` a specimen that ``hid.simulate(specimen=name)`` and ``hid simulate
    --specimen name`` build: the one registration a new specimen needs.

    A kind the compiled kernel (:mod:`hid.simulation.compiled`) does not know runs on the
    Python path; the CLI's help and the error for an unknown name list every registered
    kind.
    """
    if not isinstance(name, str) or not name.isidentifier():
        raise SchemaError(f"register_specimen: name {name!r} must be an identifier")
    if not callable(build):
        raise SchemaError(f"register_specimen: build for '{name}' must be callable")
    kind = SpecimenKind(name, build, summary, tuple(options))
    _KINDS[name] = kind
    return kind


def specimen_kinds() -> tuple[str, ...]:
    """The names of every registered specimen, in registration order."""
    return tuple(_KINDS)


def make_specimen(kind: str, k: float = 0.0, **opts: float):
    """A specimen by name; ``k`` is the (initial) stiffness where the kind has one."""
    entry = _KINDS.get(kind) if isinstance(kind, str) else None
    if entry is None:
        raise SchemaError(f"unknown specimen '{kind}'; use one of {', '.join(_KINDS)}")
    return entry.build(k, **opts)


register_specimen("spring", lambda k, **o: LinearSpecimen(K=k),
                  "the structure's physical spring, linear")
register_specimen("msd", lambda k, **o: LinearSpecimen(K=k, C=o.get("c", 0.0),
                                                       M=o.get("m", 0.0)),
                  "mass-spring-damper F = M a + C v + K x", ("c", "m"))
register_specimen("stiffening", lambda k, **o: StiffeningSpring(k, o.get("x_ref", INCH)),
                  "stiffening spring of section 7.3.2, k1 (1 + 2|x|/x_ref)", ("x_ref",))
register_specimen("contact", lambda k, **o: Contact(k if k > 0 else 5670.0, o.get("gap", 0.0)),
                  "one-sided contact of experiment 2 (6.6.2)", ("gap",))
register_specimen("friction", lambda k, **o: CoulombFriction(o.get("F_c", 9.0),
                                                             o.get("v_s", 1e-3),
                                                             o.get("c", 0.0)),
                  "smoothed Coulomb friction damper of experiment 3 (6.6.3)",
                  ("F_c", "v_s", "c"))


def _bouc_wen(k: float, **o: float):
    from hid.models.identified_specimens import BoucWen

    return BoucWen(k, o.get("alpha", 0.5), o.get("beta", 250.0), o.get("gamma", 250.0),
                   o.get("n", 1.0))


register_specimen("bouc_wen", _bouc_wen,
                  "Bouc-Wen hysteresis alpha k x + (1 - alpha) k z (z: its memory, m; "
                  "defaults yield near 2 mm)", ("alpha", "beta", "gamma", "n"))
