"""The grouped options of :func:`hid.design.design.design`.

Instead of a dozen flat keywords, ``design`` also takes three frozen option objects, each
one idea: the :class:`DesignSpecimen` (stiffness, its range and uncertainty, mass,
damping), the :class:`DesignGains` (scheme, Kp or the fraction of the binding limit) and
the :class:`DesignLoop` (controller step, loop delay)::

    design(params, specimen=DesignSpecimen(stiffness=4028.0, mass=0.2),
           gains=DesignGains(scheme="ff_if"), loop={"dt": 1e-3})

Each group is also accepted as a plain dict of its fields. The flat keywords
(``stiffness=``, ``kp=``, ``dt=``...) stay as conveniences; a group and a flat keyword of
the same group together are refused. An unknown key or a value out of range is a
:class:`~hid.errors.DesignError` naming the argument (``specimen.mass``, ``gains.kp``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from hid.errors import DesignError
from hid.option_groups import resolve_groups


@dataclass(frozen=True)
class DesignSpecimen:
    """The specimen the loop is designed for (SI).

    Parameters
    ----------
    stiffness : float, optional
        The specimen's stiffness K, N/m (0 = free motion); None takes the structure's
        physical spring.
    stiffness_range : tuple of float, optional
        (lo, hi) the stiffness may take, N/m; None for the nominal only.
    mass : float, default 0.0
        Specimen mass, kg.
    damping : float, default 0.0
        Specimen damping, N s/m.
    stiffness_error : float, optional
        The feedforward stiffness uncertainty, percent (0..100); None for none.
    stiffness_estimate : float, optional
        The stiffness K_e the feedforward and the I-modification assume, N/m; None
        assumes K exactly.
    """

    stiffness: float | None = None
    stiffness_range: tuple[float, float] | None = None
    mass: float = 0.0
    damping: float = 0.0
    stiffness_error: float | None = None
    stiffness_estimate: float | None = None


@dataclass(frozen=True)
class DesignGains:
    """The controller to design.

    Parameters
    ----------
    scheme : str, default "all"
        ``none``, ``ff_r``, ``ff_x``, ``ff_if``, or ``all`` (recommend ff_if).
    kp : float, optional
        The proportional gain, V/m; None takes ``kp_fraction`` of the binding limit.
    kp_fraction : float, default 0.8
        The fraction (0..1) of the binding Kp limit.
    """

    scheme: str = "all"
    kp: float | None = None
    kp_fraction: float = 0.8


@dataclass(frozen=True)
class DesignLoop:
    """The sampled, delayed loop the limits are computed for.

    Parameters
    ----------
    dt : float, optional
        The controller step, s; None for continuous-only limits.
    delay : float, optional
        The loop delay, s; None takes the parameter file's ``tau_xs_v``.
    """

    dt: float | None = None
    delay: float | None = None


#: flat keyword of :func:`~hid.design.design.design` -> (group argument, field)
FLAT = {"stiffness": ("specimen", "stiffness"),
        "stiffness_range": ("specimen", "stiffness_range"),
        "specimen_mass": ("specimen", "mass"), "specimen_damping": ("specimen", "damping"),
        "stiffness_error": ("specimen", "stiffness_error"),
        "stiffness_estimate": ("specimen", "stiffness_estimate"),
        "scheme": ("gains", "scheme"), "kp": ("gains", "kp"),
        "kp_fraction": ("gains", "kp_fraction"), "dt": ("loop", "dt"),
        "delay": ("loop", "delay")}
#: group argument -> its option class
GROUPS = {"specimen": DesignSpecimen, "gains": DesignGains, "loop": DesignLoop}


def resolve(flat: dict[str, Any], groups: dict[str, Any]) -> tuple[dict[str, Any],
                                                                   dict[str, str]]:
    """The flat values the design runs on, and the argument each came from
    (:func:`hid.option_groups.resolve_groups`)."""
    return resolve_groups(flat, groups, GROUPS, FLAT, DesignError)
