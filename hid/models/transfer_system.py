"""A linear transfer system given as data: what drives the specimen in a hybrid test.

A transfer system maps the command ``u`` (m) to the specimen displacement ``xm`` and the
specimen force ``fe``. Parameter file schema ``hid.transfer/1``, one of::

    kind = "tf"              # num, den of xm / u (descending powers of s) + [specimen]
    kind = "ss"              # A, B, C (rows: xm, fe), continuous; D must be zero
    kind = "servohydraulic"  # a1b0, a2, a3, b1, b2, gain + [specimen] (Silva et al. 2020)
    kind = "hydraulic"       # thesis eq 3.12-3.13: K_act, p, zeta_a, omega_a, Kp + [specimen]

``[specimen]`` gives me, ce, ke; with it ``fe = (me s^2 + ce s + ke) xm``, which must
be strictly proper (the A/D samples fe before the command of the same sample exists):
xm / u needs a relative degree of at least 3. The thesis form closes the servo loop
``u_valve = Kp (u - xm)`` around ``x = H_ux u_valve - H_fx fe``::

    xm / u = Kp K_act / (s (s + p) O(s) + (s + 2 zeta_a omega_a)(s + p) S(s) + Kp K_act)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from hid.errors import SchemaError
from hid.models.hydraulic import HydraulicActuator
from hid.models.polynomial import padd, pmul, trim
from hid.models.servohydraulic import ServoHydraulicPlant

SCHEMA = "hid.transfer/1"
KINDS = ("tf", "ss", "servohydraulic", "hydraulic")


@dataclass(frozen=True)
class TransferSystem:
    """Continuous state space u -> [xm, fe] (D = 0)."""

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    name: str = ""
    #: (me, ce, ke) of the specimen the file names (None for kind ss)
    specimen: tuple[float, float, float] | None = None

    def response(self, freq_hz: np.ndarray, row: int = 0) -> np.ndarray:
        n = self.A.shape[0]
        return np.array([(self.C[row] @ np.linalg.solve(2j * np.pi * f * np.eye(n) - self.A,
                                                         self.B))[0] for f in freq_hz])


def from_tf(num, den, me: float, ce: float, ke: float, where: str = "transfer") -> TransferSystem:
    """xm / u = num / den; fe = (me s^2 + ce s + ke) xm."""
    num, den = trim(np.asarray(num, float)), trim(np.asarray(den, float))
    fnum = trim(pmul(num, [me, ce, ke]))
    if len(fnum) >= len(den):
        raise SchemaError(f"{where}: xm/u has relative degree {len(den) - len(num)}; with the "
                          "specimen force it needs at least 3 (fe must be strictly proper)")
    # controllable canonical form: state [q, q', ..., q^(n-1)], den(s) q = u
    n = len(den) - 1
    a = den / den[0]
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1] = -a[1:][::-1]
    B = np.zeros((n, 1))
    B[-1, 0] = 1.0
    C = np.zeros((2, n))
    for row, b in enumerate((num, fnum)):
        C[row, :len(b)] = b[::-1] / den[0]
    return TransferSystem(A, B, C)


def hydraulic_tf(act: HydraulicActuator, kp: float, me: float, ce: float, ke: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    """xm / u of the thesis's hydraulic actuator under u_valve = Kp (u - xm)."""
    S = np.array([me, ce, ke])
    ux_num, ux_den = act.tf_ux()
    fx_num, _ = act.tf_fx()
    den = padd(ux_den, pmul(fx_num, [1.0, act.p], S), kp * ux_num)
    return kp * ux_num, den


def _specimen(doc: dict[str, Any], where: str) -> tuple[float, float, float]:
    sp = doc.get("specimen")
    if not isinstance(sp, dict) or not all(k in sp for k in ("me", "ce", "ke")):
        raise SchemaError(f"{where}: [specimen] with me, ce, ke is required")
    return float(sp["me"]), float(sp["ce"]), float(sp["ke"])


def transfer_from_dict(doc: dict[str, Any], where: str = "transfer") -> TransferSystem:
    if doc.get("schema") != SCHEMA:
        raise SchemaError(f"{where}: schema must be '{SCHEMA}' (found {doc.get('schema')!r}); "
                          "a transfer-system file has kind = tf, ss, servohydraulic or "
                          "hydraulic")
    kind = doc.get("kind")
    if kind not in KINDS:
        raise SchemaError(f"{where}: kind {kind!r} must be one of {', '.join(KINDS)}")
    name = str(doc.get("name", kind))
    if kind == "ss":
        try:
            A, B, C = (np.atleast_2d(np.asarray(doc[k], float)) for k in ("A", "B", "C"))
        except KeyError as exc:
            raise SchemaError(f"{where}: kind ss needs A, B and C (missing {exc})") from None
        n = A.shape[0]
        if A.shape != (n, n) or B.reshape(-1).size != n or C.shape != (2, n):
            raise SchemaError(f"{where}: A must be n x n, B n x 1 and C 2 x n (rows xm, fe)")
        if np.any(np.asarray(doc.get("D", 0.0), float) != 0):
            raise SchemaError(f"{where}: D must be zero (xm and fe are sampled before u)")
        return TransferSystem(A, B.reshape(n, 1), C, name)
    me, ce, ke = _specimen(doc, where)
    if kind == "tf":
        if "num" not in doc or "den" not in doc:
            raise SchemaError(f"{where}: kind tf needs num and den")
        ts = from_tf(doc["num"], doc["den"], me, ce, ke, where)
    elif kind == "servohydraulic":
        p = ServoHydraulicPlant.from_dict({**doc, "me": me, "ce": ce, "ke": ke}, where)
        ts = from_tf(*p.tf(), me, ce, ke, where)
    else:
        try:
            act = HydraulicActuator(*(float(doc[k]) for k in ("K_act", "p", "zeta_a",
                                                              "omega_a")))
            kp = float(doc["Kp"])
        except KeyError as exc:
            raise SchemaError(f"{where}: kind hydraulic needs K_act, p, zeta_a, omega_a, Kp "
                              f"(missing {exc})") from None
        ts = from_tf(*hydraulic_tf(act, kp, me, ce, ke), me, ce, ke, where)
    return TransferSystem(ts.A, ts.B, ts.C, name, (me, ce, ke))
