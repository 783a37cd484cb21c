"""The one summary line of a tracking run (voltage or current mode) in `hid simulate`."""

from __future__ import annotations


def tracking_line(s: dict) -> str:
    """One line of a tracking run: verdict, step metrics, delay, error, LIMIT."""
    tr, fmt = s["tracking"], (lambda v, k=1.0: "-" if v is None else f"{v * k:.4g}")
    pe = s.get("prediction_error")
    return (f"{'stable' if s['stable'] else 'UNSTABLE'} tracking; overshoot "
            f"{fmt(tr['overshoot_pct'])} %, steady-state ratio {fmt(tr['steady_state_ratio'])}"
            f", rise {fmt(tr['rise_time_s'], 1e3)} ms, settling {fmt(tr['settling_time_s'])} s, "
            f"delay {fmt(tr['delay_s'], 1e3)} ms, NRMS error {fmt(tr['nrms_error_pct'])} %"
            + (f"; vs measured: rms {fmt(pe['rms_m'], 1e3)} mm ({fmt(pe['nrms_pct'])} %)"
               if pe else "")
            + ("; LIMIT: " + ", ".join(e["quantity"] for e in s["limits_exceeded"])
               if s["limits_exceeded"] else ""))
