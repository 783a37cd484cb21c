"""The recommended Kp below every limit hid computed, and the UNSTABLE verdicts.

Limits of one scheme for the case at hand (``SchemeDesign.limits``), each in coil V/m:

* ``continuous`` — Routh, over the stiffness range and the feedforward-error band;
* ``sampled`` — ZOH at the controller step ``dt``;
* ``sampled_delay`` — ZOH at ``dt`` with the loop delay rounded up to whole steps
  (when that is at most :data:`MAX_DELAY_STEPS`; longer delays are covered by ``delay``);
* ``delay`` — the continuous loop with the pure delay (phase condition);
* ``hybrid`` — the upper end of the hybrid loop's stable Kp interval (with a structure).

:func:`choose_kp` takes ``fraction`` of the binding (lowest) upper limit, kept above the
lower limits; :func:`unstable_line` words the ``UNSTABLE`` warning with what to do.
"""

from __future__ import annotations

import math

from hid.errors import Advice, joined

#: the sampled limit with the delay is computed exactly up to this many whole steps
MAX_DELAY_STEPS = 1
#: words for the limits in messages
LIMIT_NAMES = {"continuous": "continuous-loop", "sampled": "sampled-loop (ZOH at dt)",
               "sampled_delay": "sampled-loop with the delay", "delay": "loop-delay",
               "hybrid": "hybrid-loop interval"}
#: the prefix of every warning about an unstable loop (the word users must see)
UNSTABLE = "UNSTABLE"


def finite(v) -> bool:
    return v is not None and math.isfinite(v)


def binding(limits: dict[str, float]) -> tuple[str, float]:
    """(name, value) of the lowest finite upper limit; ("", nan) when none."""
    ok = {k: v for k, v in limits.items() if finite(v)}
    if not ok:
        return "", float("nan")
    name = min(ok, key=ok.get)
    return name, float(ok[name])


def choose_kp(limits: dict[str, float], lower: float, fraction: float) -> float:
    """``fraction`` x the binding upper limit; when that is not above ``lower``, the
    middle of (lower, binding); nan when no Kp lies between them."""
    _, top = binding(limits)
    lo = lower if finite(lower) else 0.0
    if not finite(top) or top <= lo:
        return float("nan")
    kp = fraction * top
    return kp if kp > lo else 0.5 * (lo + top)


def fraction_text(kp: float, limits: dict[str, float]) -> str:
    """'80 % of the binding sampled (ZOH at dt) limit 1234 V/m'."""
    name, top = binding(limits)
    if not finite(top):
        return "no upper limit was computed"
    return (f"{100 * kp / top:.0f} % of the binding limit, the {LIMIT_NAMES.get(name, name)} "
            f"Kp_max {top:.4g} V/m")


def violated(kp: float, limits: dict[str, float], lower: float) -> list[str]:
    """Names of the limits ``kp`` breaks (at or above an upper one, at or below lower)."""
    bad = [LIMIT_NAMES.get(k, k) for k, v in limits.items() if finite(v) and kp >= v]
    if finite(lower) and kp <= lower:
        bad.append(f"lower limit {lower:.4g} V/m")
    return bad


def unstable_line(what: str, todo: list[str]) -> str:
    """``UNSTABLE: <what>. What to do: a; b; c.``"""
    tail = [" What to do: ", joined("; ", todo), "."] if todo else []
    return Advice(f"{UNSTABLE}: {what}.", *tail)
