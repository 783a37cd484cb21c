"""`hid simulate` with ``--set controller.amplifier=current``: the current-mode tracking
test (:mod:`hid.simulation.current_mode_plan`), printed as the voltage-mode one."""

from __future__ import annotations

from pathlib import Path

from hid.cli.common import err, print_json, warn
from hid.cli.tracking_line import tracking_line
from hid.errors import HidError

#: why -o and --csv are refused in current mode (one line; says what works)
NO_RUN_FILE = ("a current-mode run (--set controller.amplifier=current) records the "
               "displacement, coil current and stimulus only, not the histories a run file "
               "holds (velocity, coil voltage, force); leave out {flag} (the summary prints; "
               "--json gives the numbers), or write a run file in voltage mode (--set "
               "controller.amplifier=voltage)")


def run(plan, output: Path | None, csv: Path | None, json_out: bool) -> None:
    """Check the plan, refuse a run file, run it, print the result."""
    from hid.simulation.current_mode_plan import check_current_mode
    from hid.simulation.testplan import simulate_plan

    plan.check()
    check_current_mode(plan.values, plan.source)
    for flag, value in (("-o", output), ("--csv", csv)):
        if value is not None:
            raise HidError(NO_RUN_FILE.format(flag=flag))
    res = simulate_plan(plan)
    for w in res.warnings:
        warn(w, "" if w.startswith(("UNSTABLE", "LIMIT")) else "warning")
    if json_out:
        print_json(res.summary())
        return
    for line in lines(res.summary()):
        err(line)


def lines(s: dict) -> list[str]:
    """The tracking metrics line (as the voltage mode's) and the amplifier model line."""
    return [tracking_line(s),
            f"current mode: Kp_c = {s['kp_c']:.4g} per m, {s['amplifier']}; sampled loop "
            f"spectral radius {s['spectral_radius']:.6g}"
            f"{'' if s['stable'] else ' (UNSTABLE: > 1)'}"]
