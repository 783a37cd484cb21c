"""`hid simulate`: rehearse a test plan (hid.plan/1) in software; flags set single fields."""

from __future__ import annotations

import functools
from pathlib import Path

import typer

from hid.cli.common import (
    FLAGS,
    check_output,
    check_output_dir,
    err,
    handle_errors,
    partial_on_interrupt,
    print_json,
    progress_bar,
    warn,
)
from hid.cli.tracking_line import tracking_line as _tracking_line
from hid.errors import COMMAND_FLAGS, HidError

NAME = "simulate"
HELP = ("Rehearse a test plan (hid.plan/1: structure, integrator, actuator or transfer "
        "system, controller, specimen, excitation, realism, limits, seed) in software and "
        "write the time histories to MCAP.")
EPILOG = ("Example: hid simulate params.toml --design design.toml --set "
          "structure.file=hid/datasets/examples/structure.toml --ground-motion elcentro -o "
          "run.mcap --json  (from the repository root; params.toml and design.toml from the "
          "hid fit and hid design examples; a parameter file stands for the default plan "
          "with it as actuator.params). The README's rehearsal as a test plan: hid simulate "
          "hid/datasets/examples/rehearsal.toml -o run.mcap. Every plan field is set with "
          "--set KEY=VALUE (repeatable; the keys: hid.io.planfile.FIELDS), e.g. --set "
          "limits.current=8, --set monte_carlo.draws=100, --set "
          "controller.allow_unstable=true (a design flagged UNSTABLE is refused otherwise; a "
          "run that diverges prints UNSTABLE first, a hardware limit passed LIMIT). A "
          "servo-hydraulic (or any linear) transfer system with a controller file (plan "
          "fields transfer.system and transfer.controller) instead of the parameter file: "
          "hid simulate hid/datasets/examples/vrths_case1.toml -o run.mcap (the vRTHS "
          "benchmark's case 1, at 4096 Hz with its lab: converters, sensor noise, "
          "one-sample force delay; prints J1-J3). --set controller.amplifier=current runs "
          "a tracking test in current mode (--kp is then Kp_c, stimulus units per m; no -o). "
          "--write-plan PLAN.toml saves the plan a "
          "command line implies and does not run it; hid simulate PLAN.toml -o run.mcap "
          "then runs it bit for bit. The run file records its plan: hid simulate run.mcap "
          "--replay -o again.mcap reruns it exactly.")

#: the flags kept, and the plan key each sets (every other key: --set KEY=VALUE)
KEPT = {"--design": "controller.design", "--ground-motion": "excitation.ground_motion",
        "--reference": "excitation.reference", "--scale": "excitation.scale",
        "--kp": "controller.kp", "--seed": "seed", "--duration": "excitation.duration"}


@functools.cache
def sim_flags() -> dict[str, str]:
    """Argument (of simulate, or a plan key) -> how this command sets it."""
    from hid.io.planfile import FIELDS

    by_key = {v: k for k, v in KEPT.items()}
    out = dict(FLAGS)
    for key, f in FIELDS.items():
        out[key] = out[f.argument] = by_key.get(key, f"--set {key}=")
    # the transfer-system path's own arguments (shared with hid benchmark vrths)
    out.update({"controller": "--set transfer.controller=",
                "converters": "--set realism.converters=", "noise": "--set realism.lab_noise=",
                "force_delay": "--set realism.force_delay=", "pad": "--set transfer.pad=",
                "perturb": "--set transfer.perturb="})
    out.update({"transfer": "--set transfer.system=", "replay": "--replay",
                "--max-steps": "--set limits.max_steps=",
                "--max-samples": "--set limits.max_samples="})
    return out


COMMAND_FLAGS["simulate"] = sim_flags   # advice from other commands words simulate's


@handle_errors(flags=sim_flags)
def command(
    plan: Path = typer.Argument(None, help="Test plan (hid.plan/1); or a parameter file "
                                "(hid.params/1) for the default plan with that actuator; "
                                "with --replay a run file."),
    output: Path = typer.Option(None, "-o", "--output", help="MCAP file to write."),
    design: Path = typer.Option(None, "--design", help="Design file (hid.design/1)."),
    ground_motion: str = typer.Option(None, "--ground-motion", help="elcentro, a .AT2 or "
                                      ".csv file, sine:f=1,a=0.5,T=10, square:..., "
                                      "multisine:f=0.5-20,a=0.5,T=20."),
    reference: str = typer.Option(None, "--reference", help="A tracking test of the "
                                  "actuator alone: square:a=0.001,f=0.25,T=8, sine:..., "
                                  "chirp:a=...,f=1-50,T=20 (a in m) or a recording file."),
    scale: float = typer.Option(None, "--scale", help="Scale factor on the ground motion."),
    kp: float = typer.Option(None, "--kp", help="Proportional gain, coil V per m "
                         "(current mode: Kp_c, stimulus units per m)."),
    seed: int = typer.Option(None, "--seed", min=0, help="Seed of the noise and the draws."),
    duration: float = typer.Option(None, "--duration", help="Simulate only this long (s)."),
    sets: list[str] = typer.Option(None, "--set", help="KEY=VALUE: set one plan field, e.g. "
                                   "structure.dt=1e-3 (repeatable)."),
    write_plan: Path = typer.Option(None, "--write-plan", help="Save the plan this command "
                                    "line implies to this file and do not run it."),
    replay: bool = typer.Option(False, "--replay", help="Rerun the plan a run file recorded."),
    csv: Path = typer.Option(None, "--csv", help="Also write CSV files into this directory."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    force: bool = typer.Option(False, "--force", help="Overwrite existing outputs."),
) -> None:
    from hid.cli.progress import progress
    from hid.simulation.testplan import TestPlan, simulate_plan

    flags = {"--design": design, "--ground-motion": ground_motion, "--reference": reference,
             "--scale": scale, "--kp": kp, "--seed": seed, "--duration": duration}
    the_plan = _with_fields(TestPlan.load(plan, replay), flags, sets or [])
    if write_plan is not None:
        check_output(write_plan, force, (".toml",), "--write-plan plan.toml",
                     inputs=the_plan.inputs())
        out = the_plan.write(write_plan, force)
        err(f"wrote {out} (not run; run it with: hid simulate {out} -o run.mcap)")
        return
    if the_plan["controller.amplifier"] == "current":
        from hid.cli.simulate_current import run

        return run(the_plan, output, csv, json_out)
    if output is None:
        raise HidError("give the run file to write: -o run.mcap (or --write-plan PLAN.toml "
                       "to save the plan without running it)")
    inputs = [*the_plan.inputs(), plan]
    check_output(output, force, (".mcap",), "-o run.mcap", inputs=inputs)
    check_output_dir(csv, "--csv", inputs=inputs, force=force, outputs=[output])
    with progress_bar("simulating") as update, partial_on_interrupt(json_out, _mc_text):
        out = simulate_plan(the_plan, on_warning=warn, progress=update,
                            draw_progress=progress("rehearsals"))
    mc, res = (out, out.nominal) if hasattr(out, "nominal") else (None, out)
    _warn_all(res, mc)
    res.write(output, force=force, csv_dir=csv)
    if json_out:
        print_json(res.summary() if mc is None else mc.summary())
        return
    if mc is not None:
        err(_mc_text(mc))
    line, *more = _run_lines(res, the_plan)
    if getattr(res, "dynamic_ff", None):
        from hid.simulation.dynamic_ff_sim import line as dff_line

        more.append(dff_line(res.dynamic_ff))
    for text in (f"{line}; wrote {output}", *more):
        err(text)


def _with_fields(plan, flags: dict, sets: list[str]):
    """``plan`` with each flag given and each ``--set KEY=VALUE`` applied (in order)."""
    from hid.io.planfile import FIELDS, check_value, parse_value

    for flag, value in flags.items():
        if value is not None:
            key = KEPT[flag]
            if FIELDS[key].kind in ("path", "source"):
                value = str(value)
            plan = plan.set(key, check_value(key, value, flag))
    for item in sets:
        key, eq, text = item.partition("=")
        key = key.strip()
        if not eq or not key:
            raise HidError(f"--set {item!r}: give KEY=VALUE, e.g. --set structure.dt=1e-3")
        plan = plan.set(key, parse_value(key, text.strip(), f"--set {key}"))
    return plan


def _warn_all(res, mc) -> None:
    """Every problem of the run on stderr (UNSTABLE and LIMIT lines bare)."""
    if mc is not None and mc.p_unstable > 0:
        warn(mc.warning(), "")
    if res.message:
        warn(res.message, "" if res.message.startswith(("UNSTABLE", "LIMIT")) else "warning")
    for w in getattr(res, "late_warnings", ()):
        warn(w)
    for e in getattr(res, "limits_exceeded", ()):
        if e.message() != res.message:
            warn(e.message(), "")


def _run_lines(res, plan) -> list[str]:
    """The lines of a run: transfer-system J's (and the perturbed plants), a tracking
    test's metrics, or the hybrid run's peaks and tracking."""
    if plan["transfer.system"] is not None:
        p = getattr(res, "perturbed", None)
        if not p:
            return [res.headline()]
        w = p["worst"]
        return [res.headline(), f"perturbed plants: {p['n_stable']}/{p['n']} stable; worst "
                f"J1 {w.get('J1', float('nan')):.3g} ms, J2 {w.get('J2', float('nan')):.3g} %"]
    s = res.summary()
    if plan["excitation.reference"] is not None:
        return [_tracking_line(s)]
    tr = s["tracking"]
    return [(f"{'stable' if s['stable'] else 'UNSTABLE'}; peak displacement "
            f"{', '.join(f'{v:.4g}' for v in s['peak_displacement'])} m; tracking rms "
            f"{tr['rms_error']:.3g} m, peak {tr['peak_error']:.3g} m, delay "
            f"{tr['delay'] * 1e3:.2f} ms; energy error {s['energy_error']:.3g} J"
            f"{'; LIMIT passed' if s['limits_exceeded'] else ''}")]


def _mc_text(mc) -> str:
    lo, hi = mc.p_unstable_ci
    lines = [f"Monte-Carlo: {mc.n_valid} rehearsals over {', '.join(mc.names)} (seed "
             f"{mc.seed}, {mc.where}): P(unstable) {mc.p_unstable:.4f} (95 % {lo:.4f}-"
             f"{hi:.4f})"]
    for name, s in mc.quantities.items():
        if s.count:
            q = s.quantiles
            lines.append(f"  {name:16s} mean {s.mean:.4g} std {s.std:.3g} {s.unit}"
                         + (f"  5-95 % {q['q05']:.4g}-{q['q95']:.4g}" if q else ""))
    lines += [f"  note: {n}" for n in mc.notes]
    return "\n".join(lines)
