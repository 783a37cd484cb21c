"""The current-amplifier model of a fit in one line, for the CLI summary and the report."""

from __future__ import annotations

from hid.models.params import ParameterSet


def amplifier_line(ps: ParameterSet) -> str | None:
    """``"current amplifier: PI current loop, f_ic = 200 Hz, f_ia = 20 Hz (fitted to is_c,
    F-test p = ...)"``, ``"current amplifier: ideal: not resolved (f_ic > ... Hz, 95 %)"``,
    or the held model; None when the fit saw no current monitor and held no amplifier."""
    d = ps.diagnostics or {}
    amp = d.get("current_amplifier") or {}
    held = d.get("amplifier_in_fit", "ideal current amplifier")
    if not amp:
        return None if held.startswith("ideal") else f"current amplifier: {held} (held)"
    if not amp.get("resolved"):
        return (f"current amplifier: ideal: not resolved by {amp.get('frf', 'is_c')} "
                f"(f_ic > {amp.get('f_ic_lower_hz', float('nan')):.4g} Hz, 95 %)")
    where = "in the joint fit" if amp.get("in_joint_fit") else "after the joint fit"
    p = (amp.get("f_test") or {}).get("p_value")
    test = f"; F-test PI vs P p = {p:.2g}" if p is not None else ""
    return (f"current amplifier: {amp.get('model')} (fitted to {amp.get('frf', 'is_c')} "
            f"{where}{test})")


__all__ = ["amplifier_line"]
