"""`hid benchmark vrths`: the community's virtual RTHS benchmark, runnable."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli.common import check_output, err, handle_errors, print_json, progress_bar, warn

NAME = "benchmark"
HELP = ("Run a shared benchmark problem. vrths: the virtual real-time hybrid simulation "
        "benchmark of Silva et al. (2020) (servo-hydraulic transfer system, 3-storey "
        "structure, 4 cases); prints J1-J9, PSI (the partition's, as the benchmark defines "
        "it) and the controlled loop's delay margin per case, with mean and worst over "
        "perturbed plants and how many stayed stable.")
EPILOG = ("Example: hid benchmark vrths --case 1 -o vrths.json  "
          "(add --perturb 20 --seed 1 for the robustness runs, --controller designed "
          "--save-controller ctl.toml for hid's own tracking controller; El Centro 1940 N-S is "
          "bundled; Kobe 1995 and Morgan Hill 1984 are not: pass them as two-column "
          "time/acceleration files in m/s^2 with --ground-motion)")


@handle_errors
def command(
    problem: str = typer.Argument(..., help="The benchmark: vrths."),
    case: list[int] = typer.Option([1], "--case", help="Case 1..4 (repeat for several)."),
    ground_motion: str = typer.Option("elcentro", "--ground-motion",
                                      help="elcentro (bundled), or a two-column time / "
                                      "acceleration file (m/s^2) or a PEER .AT2 file."),
    scale: float = typer.Option(None, "--scale", help="Intensity factor on the record "
                                "(default 0.4, the benchmark's)."),
    controller: str = typer.Option(None, "--controller", help="Controller file "
                                   "(hid.controller/1), or 'designed': hid designs one from "
                                   "each case's nominal plant model; default the "
                                   "benchmark's sample controller."),
    save_controller: Path = typer.Option(None, "--save-controller", help="With --controller "
                                         "designed: write each case's controller as "
                                         "STEM_caseN.toml and its C function STEM_caseN.c."),
    transfer: Path = typer.Option(None, "--transfer-system", help="Transfer-system file "
                                  "(hid.transfer/1: tf, ss, servohydraulic or the thesis's "
                                  "hydraulic form) replacing the benchmark's plant."),
    perturb: int = typer.Option(0, "--perturb", min=0, help="Number of random perturbed "
                                "plants per case (the benchmark asks for at least 20)."),
    seed: int = typer.Option(0, "--seed", min=0, help="Seed of the perturbations and noise."),
    scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler for the perturbed "
                                  "plants: tcp://HOST:PORT, local or synchronous (default: "
                                  "this machine, a local cluster when the run is long)."),
    no_noise: bool = typer.Option(False, "--no-noise", help="Switch the sensor noise off."),
    no_converters: bool = typer.Option(False, "--no-converters", help="Switch A/D and D/A "
                                       "saturation and quantisation off."),
    no_limits: bool = typer.Option(False, "--no-limits", help="Do not check the actuator "
                                   "limits (8900 N, +-7 mm, 300 mm/s)."),
    no_force_delay: bool = typer.Option(False, "--no-force-delay", help="Feed the measured "
                                        "force back in the same sample (no one-sample "
                                        "delay)."),
    output: Path = typer.Option(None, "-o", "--output", help="Result file to write (.json)."),
    json_out: bool = typer.Option(False, "--json", help="Print the result as JSON."),
    force: bool = typer.Option(False, "--force", help="Overwrite an existing output."),
) -> None:
    from hid.errors import HidError
    from hid.simulation.vrths import Realism, run_benchmark
    from hid.simulation.vrths_result import HEADER, LEGEND

    if problem != "vrths":
        raise HidError(f"benchmark '{problem}' is unknown; the one available is vrths")
    if output is not None:
        check_output(output, force, (".json",), "-o vrths.json")
    if save_controller is not None and (controller or "").lower() != "designed":
        raise HidError("--save-controller writes hid's designed controllers: give it with "
                       "--controller designed")
    realism = Realism(converters=not no_converters, noise=not no_noise, limits=not no_limits,
                      force_delay=not no_force_delay)
    with progress_bar("hid benchmark vrths") as update:   # a rich bar on a terminal
        res = run_benchmark(case, ground_motion=ground_motion, scale=scale,
                            controller=controller, perturb=perturb, seed=seed,
                            realism=realism, transfer_system=transfer,
                            save_controller=save_controller, force=force, progress=update,
                            scheduler=scheduler)
    if output is not None:
        res.write(output, force=force)
    if json_out:
        print_json(res.to_dict(histories=False))
    else:
        rows = [HEADER] + res.table()
        widths = [max(len(r[i]) for r in rows) for i in range(len(HEADER))]
        for r in rows:
            typer.echo("  ".join(c.rjust(w) for c, w in zip(r, widths, strict=True)))
        typer.echo(LEGEND)
    _case_lines(res)
    if output is not None:
        err(f"wrote {output}")
    if save_controller is not None:
        for c in res.cases:
            stem = save_controller.with_name(f"{save_controller.stem}_case{c['case']}")
            err(f"wrote {stem}.toml and {stem}.c")


def _case_lines(res) -> None:
    """Each case's designed-controller margins, UNSTABLE and limit lines on stderr."""
    for c in res.cases:
        for w in c.get("design", {}).get("warnings", []):
            warn(f"case {c['case']}: designed controller: {w}")
        if "design" in c:
            d = c["design"]["worst"]
            err(f"case {c['case']}: designed controller, worst feedback margins over "
                f"{c['design']['n_plants']} plants: gain {d['gain_margin_db']:.3g} dB, phase "
                f"{d['phase_margin_deg']:.3g} deg, delay {d['delay_margin_ms']:.3g} ms")
        nom = c["nominal"]
        if not nom["stable"]:
            err(f"UNSTABLE: case {c['case']} diverged with the nominal plant")
        for lim in nom["limits_exceeded"]:
            warn(f"case {c['case']}: actuator limit exceeded: " + lim)
        for channel, count in nom.get("saturated", {}).items():
            if count:
                warn(f"case {c['case']}: the {channel} converter saturated at +-3.8 V on "
                     f"{count} samples")
        pert = c.get("perturbed")
        if pert and pert["n_stable"] < pert["n"]:
            err(f"UNSTABLE: case {c['case']}: {pert['n'] - pert['n_stable']} of "
                f"{pert['n']} perturbed plants diverged")
