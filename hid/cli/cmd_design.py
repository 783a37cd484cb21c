"""`hid design`: gain limits, feedforward, delay robustness and hybrid bounds."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import typer

from hid.cli.common import (
    check_output,
    err,
    handle_errors,
    parse_range,
    partial_on_interrupt,
    print_json,
    warn,
    words,
)

NAME = "design"
HELP = ("Design the displacement loop for an identified actuator and a specimen: safe Kp "
        "range per feedforward scheme, feedforward gains, delay margin, hybrid-loop bounds "
        "and a recommendation; writes a hid.design/1 file.")
EPILOG = ("Example: hid design params.toml --structure hid/datasets/examples/structure.toml "
          "--stiffness-error 10 --dt 1e-3 -o design.toml  (from the repository root; "
          "params.toml from the hid fit example; the specimen is the structure's physical "
          "spring unless --stiffness is given). What is physical: the marked spring only, its "
          "dashpot numerical (eq 7.1) unless the structure file gives physical_damping; with "
          "suspension_in_spring = true (default, as in the thesis) the marked spring holds "
          "the actuator's own k. Kp is --kp-fraction of the lowest limit computed "
          "(continuous, sampled at --dt, with --delay, hybrid interval); a recommended loop "
          "that is unstable is printed with an UNSTABLE line and flagged in the file, which "
          "hid simulate --design then refuses unless --set controller.allow_unstable=true.")


@handle_errors
def command(
    params: Path = typer.Argument(None, help="Parameter file (hid.params/1); not with "
                                  "--transfer-system."),
    transfer: Path = typer.Option(None, "--transfer-system", help="Design a discrete "
                                  "tracking controller for this transfer system "
                                  "(hid.transfer/1) instead: filtered model-inverse "
                                  "feedforward + PI; -o writes a hid.controller/1 file and "
                                  "its C function beside it (.c)."),
    rate: float = typer.Option(4096.0, "--rate", help="With --transfer-system: controller "
                               "rate, Hz (the vRTHS benchmark's 4096)."),
    cutoff: float = typer.Option(200.0, "--cutoff", help="With --transfer-system: the "
                                 "feedforward's low-pass cutoff, Hz."),
    stiffness: float = typer.Option(None, "--stiffness", help="Specimen stiffness K, N/m "
                                    "(0 = free motion; the actuator's own k is added); "
                                    "default with --structure: its physical spring."),
    stiffness_range: str = typer.Option(None, "--stiffness-range",
                                        help="LO:HI range the stiffness may take, N/m."),
    scheme: str = typer.Option("all", "--scheme", help="none | ff_r | ff_x | ff_if | all."),
    kp: float = typer.Option(None, "--kp", help="Proportional gain, coil V/m (eq 3.21)."),
    kp_fraction: float = typer.Option(None, "--kp-fraction",
                                      help="Kp as a fraction of Kp_max (default 0.8)."),
    dt: float = typer.Option(None, "--dt", help="Controller step, s (sampled-loop limits)."),
    delay: float = typer.Option(None, "--delay", help="Loop delay, s (default: tau_xs_v)."),
    stiffness_error: float = typer.Option(None, "--stiffness-error",
                                          help="Stiffness uncertainty, percent."),
    stiffness_estimate: float = typer.Option(None, "--stiffness-estimate",
                                             help="Stiffness K_e the feedforward (ff_r, ff_x) "
                                             "and the I-modification assume, N/m "
                                             "(E_F = K_e/K, any value > 0)."),
    structure: Path = typer.Option(None, "--structure", help="Structure file for the hybrid "
                                   "loop (hid.structure/1)."),
    specimen_mass: float = typer.Option(0.0, "--specimen-mass", help="Specimen mass, kg."),
    specimen_damping: float = typer.Option(0.0, "--specimen-damping",
                                           help="Specimen damping, N s/m."),
    output: Path = typer.Option(None, "-o", "--output", help="Design file to write."),
    json_out: bool = typer.Option(False, "--json", help="Print the summary as JSON."),
    force: bool = typer.Option(False, "--force", help="Overwrite the output file."),
    reference: str = typer.Option(None, "--reference", help="A planned tracking test "
                                  "(square:a=0.001,f=0.25,T=8, sine:..., chirp:..., or a "
                                  "file) to check against the limits: which command scale "
                                  "or Kp keeps it inside them."),
    current_limit: float = typer.Option(None, "--current-limit", help="Amplifier current "
                                        "limit (A); over the parameter file's [limits]."),
    voltage_limit: float = typer.Option(None, "--voltage-limit", help="Amplifier coil-"
                                        "voltage limit (V)."),
    stroke_limit: float = typer.Option(None, "--stroke-limit", help="Stroke limit |x| (m)."),
    velocity_limit: float = typer.Option(None, "--velocity-limit", help="Velocity limit "
                                         "(m/s)."),
    force_limit: float = typer.Option(None, "--force-limit", help="Load-cell force limit "
                                      "(N)."),
    simulated_bounds: bool = typer.Option(False, "--simulated-bounds", help="With "
                                          "--structure: also find the hybrid loop's Kp "
                                          "bounds by bisection on the sampled, delayed "
                                          "time-stepping loop at --dt (default 1e-3 s) "
                                          "beside the analytic ones (thesis Table 7-1)."),
    monte_carlo: int = typer.Option(None, "--monte-carlo", help="Rehearse the design over N "
                                    "draws of the fit's uncertainty (std + correlation or "
                                    "[covariance]): limit distributions and P(unstable)."),
    seed: int = typer.Option(0, "--seed", help="Seed of the draws (same seed, same answer "
                             "on any number of workers)."),
    scheduler: str = typer.Option(None, "--scheduler", help="Dask scheduler for the draws: "
                                  "tcp://HOST:PORT, local or synchronous (default: this "
                                  "machine, a local cluster when the run is long)."),
    report: Path = typer.Option(None, "--report", help="With --monte-carlo: write an HTML "
                                "report of the design and the draws (histograms, boundary)."),
) -> None:
    o = SimpleNamespace(**locals())   # the options by name
    from hid.errors import DesignError

    if transfer is not None:
        if params is not None:
            raise DesignError("give a parameter file or --transfer-system, not both")
        _transfer_design(transfer, rate, cutoff, output, json_out, force)
        return
    _check_args(o)
    res, mc = _design(o)
    _outputs(o, res, mc)


def _check_args(o: SimpleNamespace) -> None:
    """The combinations of options ``hid design`` refuses, and outputs not to overwrite."""
    from hid.errors import DesignError

    if o.params is None:
        raise DesignError("give a parameter file (hid.params/1), or --transfer-system FILE "
                          "for a tracking controller")
    if o.kp is not None and o.kp_fraction is not None:
        raise DesignError("give either --kp or --kp-fraction, not both")
    inputs = [o.params, o.structure]
    if o.output is not None:
        check_output(o.output, o.force, example="-o design.toml", inputs=inputs)
        check_output(o.output.with_suffix(".c"), o.force, example="-o design.toml",
                     inputs=inputs)
    if o.report is not None:
        if o.monte_carlo is None:
            raise DesignError("--report needs --monte-carlo N (hid report design.toml reports "
                              "a design file)")
        check_output(o.report, o.force, example="--report mc.html", inputs=inputs)


def _design(o: SimpleNamespace):
    """The one library call: (the design, the Monte-Carlo rehearsal or None)."""
    from hid.design.design import design

    rng = parse_range(o.stiffness_range, "--stiffness-range") if o.stiffness_range else None
    args = dict(stiffness=o.stiffness, stiffness_range=rng, scheme=o.scheme, kp=o.kp,
                kp_fraction=0.8 if o.kp_fraction is None else o.kp_fraction, dt=o.dt,
                delay=o.delay, stiffness_error=o.stiffness_error, structure=o.structure,
                specimen_mass=o.specimen_mass, specimen_damping=o.specimen_damping,
                stiffness_estimate=o.stiffness_estimate)
    if o.monte_carlo is None:
        return design(o.params, **args), None
    from hid.cli.progress import progress
    from hid.design.monte_carlo import design_monte_carlo

    with partial_on_interrupt(o.json_out, _mc_text):
        mc = design_monte_carlo(o.params, o.monte_carlo, o.seed, o.scheduler, progress(),
                                **args)
    return mc.design, mc


def _outputs(o: SimpleNamespace, res, mc) -> None:
    """Warnings, the design file and its C function, the limits check, the report, and
    the JSON or text on stdout."""
    from hid.io.designfile import write_design

    for w in ([mc.warning()] if mc is not None and mc.p_unstable > 0 else []) + res.warnings:
        warn(w, "" if w.startswith("UNSTABLE") else "warning")
    table = _bounds(o.params, o.structure, o.dt, o.delay) if o.simulated_bounds else None
    if o.output is not None:
        write_design(res, o.output, o.force)
        err(f"wrote {o.output}")
        _write_c(res, o.output.with_suffix(".c"), o.force)
    plan = _plan(o.params, res, o.reference, {
        "current": o.current_limit, "voltage": o.voltage_limit, "stroke": o.stroke_limit,
        "velocity": o.velocity_limit, "force": o.force_limit})
    if plan is not None:
        warn(plan.advice(), "" if plan.exceeded else "note")
    if o.report is not None:
        from hid.reports.report import report as write_report

        write_report([mc], o.report, o.force)
        err(f"wrote {o.report}")
    if o.json_out:
        print_json({**(res.summary() if mc is None else mc.summary()),
                    **({"limits_check": plan.to_dict()} if plan else {}),
                    **({} if table is None else {"simulated_bounds": table.summary()})})
    else:
        typer.echo(_text(res) + ("" if table is None else "\n" + _table_text(table))
                   + ("" if mc is None else "\n" + _mc_text(mc)))


def _bounds(params, structure, dt, delay):
    """Table 7-1 for the design's structure (hid.simulation.sampled_bounds)."""
    from hid.errors import DesignError
    from hid.simulation.sampled_bounds import kp_bounds_table

    if structure is None:
        raise DesignError("--simulated-bounds needs --structure FILE (the hybrid loop)")
    return kp_bounds_table(params, structure, dt=1e-3 if dt is None else dt, delay=delay)


def _table_text(table) -> str:
    lines = [f"  Kp bounds of the hybrid loop (V/m), analytic | simulated at dt = "
             f"{table.dt:g} s with {table.delay * 1e3:.3g} ms delay:"]
    for name, r in table.rows.items():
        (a, b), (c, d) = r.analytic_bounds, r.simulated_bounds
        lines.append(f"    {name:6s} {a:.4g}-{b:.4g} | {c:.4g}-{d:.4g}")
    return "\n".join(lines)


def _write_c(res, path: Path, force: bool) -> None:
    """The discrete controller as C beside the design file (needs --dt and G_v)."""
    from hid.design.controller_export import export_controller

    if res.actuator != "electromagnetic" or res.dt is None or not res.amplifier_gain:
        warn("no C controller written: it needs --dt (the controller step) and G_v in the "
             "parameter file", "note")
        return
    export_controller(res, path, force=force)
    err(f"wrote {path} (the discrete controller as C: hid_controller_step)")


def _transfer_design(transfer: Path, rate: float, cutoff: float, output: Path | None,
                     json_out: bool, force: bool) -> None:
    """``hid design --transfer-system``: one call to the tracking-controller design."""
    from hid.design.tracking_controller import design_tracking_controller

    if output is not None:
        check_output(output, force, (".toml",), "-o controller.toml", inputs=[transfer])
    res = design_tracking_controller(transfer, rate_hz=rate, cutoff_hz=cutoff)
    for w in res.warnings:
        warn(w, "" if w.startswith(("UNSTABLE", "LIMIT")) else "warning")
    if output is not None:
        toml, c = res.write(output, force)
        err(f"wrote {toml} and {c}")
    if json_out:
        print_json(res.summary())
        return
    m = res.nominal
    typer.echo(f"tracking controller at {res.rate_hz:g} Hz: model-inverse feedforward "
               f"(Bessel {res.cutoff_hz:g} Hz, lead {res.lead_s * 1e3:.3g} ms) + PI (kp "
               f"{res.kp:g}, ki {res.ki:g} 1/s); predicted tracking delay "
               f"{res.predicted_delay_ms:.3g} ms")
    typer.echo(f"feedback loop {'stable' if m.stable else 'UNSTABLE'}: gain margin "
               f"{m.gain_margin_db:.3g} dB, phase margin {m.phase_margin_deg:.3g} deg, delay "
               f"margin {m.delay_margin_ms:.3g} ms")


def _plan(params, res, reference, limits: dict):
    """The planned test against the limits (hid.simulation.plan.check_plan), or None."""
    from hid.cli.common import check_number
    from hid.errors import HidError

    for name, val in limits.items():
        check_number(val, f"--{name}-limit", 0, None, lo_open=True)
    given = {k: v for k, v in limits.items() if v is not None}
    if reference is None:
        if given:
            raise HidError("the limits are checked against a planned test: give --reference "
                           "WAVE (for example square:a=0.001,f=0.25,T=8) too")
        return None
    from hid.simulation.plan import check_plan

    return check_plan(params, res, reference, given or None, dt=res.dt)


def _mc_text(mc) -> str:
    lo, hi = mc.p_unstable_ci
    lines = [f"Monte-Carlo: {mc.n_valid} draws of {', '.join(mc.names)} (seed {mc.seed}, "
             f"{mc.where}); verdict {mc.verdict}",
             f"  P(unstable) {mc.p_unstable:.4f} (95 % {lo:.4f}-{hi:.4f}); first-order "
             f"{mc.p_unstable_delta:.4f}"]
    for name, s in mc.limits.items():
        if s.count:
            q = s.quantiles
            lines.append(f"  {name:22s} mean {s.mean:.4g} std {s.std:.3g} {s.unit}"
                         + (f"  5-95 % {q['q05']:.4g}-{q['q95']:.4g}" if q else "")
                         + f"  (first-order {s.delta_mean:.4g} std {s.delta_std:.3g})")
    lines += [f"  note: {n}" for n in mc.notes]
    return "\n".join(lines)


def _text(res) -> str:
    lines = [words(w) for w in res.warnings if w.startswith("UNSTABLE")]
    lines.append(f"specimen K = {res.stiffness:g} N/m; Kp in coil V/m")
    for name, d in res.schemes.items():
        lo = "" if d.kp_min != d.kp_min else f"Kp_min {d.kp_min:.4g}  "
        disc = d.kp_max_discrete
        sampled = (f"  sampled {disc.zoh:.4g} ({disc.zoh_delay:.4g} with a 1-step "
                   "delay)" if disc is not None else "")
        unit = d.summary()["ff_gain_unit"]
        lines.append(f"  {name:6s} {lo}Kp_max {d.kp_max:.4g}{sampled}  kp {d.kp:.4g}  "
                     f"ff {d.ff_gain:.4g}{' ' + unit if unit else ''}  {d.note}".rstrip())
    if res.hybrid is not None:
        h = res.hybrid
        iv = ", ".join(f"{lo:.4g}-{hi:.4g}{' (sliver: the actuator barely moves)' if s else ''}"
                       for (lo, hi), s in zip(h.kp_intervals, h.kp_slivers(), strict=True))
        lines.append(f"  hybrid ({h.scheme}, K_I = {h.k_i:.4g} N/m): stable Kp {iv or 'none'} "
                     f"V/m; {'stable' if h.max_real_at_design < 0 else 'UNSTABLE'} at "
                     f"Kp = {h.kp:.4g}")
    if res.recommendation is not None:
        lines.append(res.recommendation.text(words))
    return "\n".join(lines)
