"""`hid fit`: recordings, FRF tables or a session -> a parameter file with uncertainties."""

from __future__ import annotations

from pathlib import Path

import typer

from hid.cli import readopts
from hid.cli.common import (
    check_output,
    err,
    handle_errors,
    parse_assignments,
    parse_range,
    print_json,
    warn,
    words,
)

NAME = "fit"
HELP = ("Fit m, c_m, K_d, k, Bl, L, R, G_c, G_v and per-path delays to decays, recordings "
        "and FRF tables at once, with standard errors, correlations and identifiability. "
        "Plant models (--plant): 'actuator' (default) is the thesis's electrodynamic "
        "voice-coil actuator with its amplifier (Thiele-Small for loudspeaker data) or, "
        "with --actuator hydraulic, a servo-hydraulic one; 'second-order' is any "
        "mass-spring-damper driven by a force or a voltage through a gain (no coil, e.g. "
        "the Silverbox), fitted from one FRF, free decay or input/output record: fn, "
        "zeta and the static gain with 95 % intervals, written as hid.plant/1; "
        "'transfer' is a transfer system's xm/u from an FRF of measured displacement over "
        "command (rational model, order by BIC), written as hid.transfer/1 with the "
        "specimen given by --known me=.. --known ce=.. --known ke=..")
EPILOG = ("Example: hid fit session.mcap -o params.toml --band 0.2:40  (session.mcap from the "
          "hid ingest or hid synth example; known values and masses in SI or with a unit: "
          "--known R=3.58 --added-mass imp.zma='8.017 g'). A loudspeaker: hid fit free.zma "
          "m8g.zma -o ts.toml --added-mass m8g.zma='8 g' --sd '132 cm^2' (Thiele-Small "
          "table; coil and creep model chosen by BIC)")


@handle_errors
def command(
    data: list[Path] = typer.Argument(..., help="Recordings, FRF tables or a session MCAP."),
    output: Path = typer.Option(..., "-o", "--output", help="Parameter file to write (TOML)."),
    known: list[str] = typer.Option(None, "--known", help="Fix a parameter: NAME=VALUE (SI)."),
    band: str = typer.Option(None, "--band", help="Fit band LO:HI in Hz, e.g. 0.5:40; decays "
                             "are band-passed (zero phase) to it, to pick one mode."),
    mapping: list[str] = readopts.map_option(),
    fs: float = readopts.fs_option(),
    added_mass: list[str] = typer.Option(
        None, "--added-mass", help="FILE=MASS: mass (kg, or '8.017 g') added in that file."),
    params_in: Path = typer.Option(None, "--params", help="Start from (and keep 'known' "
                                   "values of) this parameter file."),
    actuator: str = typer.Option(None, "--actuator", help="electromagnetic or hydraulic."),
    extended_coil: bool = typer.Option(False, "--extended-coil",
                                       help="Fit the extended coil model (L2, R2); the "
                                       "same as --coil L2R2."),
    coil: str = typer.Option("auto", "--coil", help="Coil model: auto (chosen by an "
                             "information criterion for impedance data), L, L2R2, LK "
                             "(L2 s || K_e sqrt(s)), L2R2K (L2 s || R2 || K_e sqrt(s)) or "
                             "semi (semi-inductance)."),
    creep: bool = typer.Option(None, "--creep/--no-creep", help="Fit (or not) the LOG "
                               "suspension creep model; default: let the criterion decide."),
    fit_delays: bool = typer.Option(None, "--fit-delays/--no-fit-delays", help="Fit path "
                                    "delays of FRF tables too (default: only of FRFs "
                                    "estimated from recordings, which have a time base)."),
    sd: str = typer.Option(None, "--sd", help="Cone area for Vas: m^2 or with a unit, "
                           "e.g. '132 cm^2'."),
    strict: bool = typer.Option(False, "--strict", help="Fail if any parameter is not "
                                "determined by the data."),
    as_json: bool = typer.Option(False, "--json", help="Print the result as JSON on stdout."),
    units: str = typer.Option("lab", "--units", help="Shown units: lab (Thiele-Small as a "
                              "data sheet: Le mH, Mms g, Cms mm/N, Vas L) or si; files are "
                              "always SI."),
    force: bool = typer.Option(False, "--force", help="Overwrite the output file."),
    plant: str = typer.Option("actuator", "--plant", help="Plant model: actuator, "
                              "second-order or transfer (see above)."),
) -> None:
    from hid.cli import plant_fit
    from hid.cli.common import progress_bar
    from hid.identification.domain_view import check_units
    from hid.identification.fit import fit
    from hid.identification.second_order_fit import check_plant
    from hid.units import parse_quantity

    check_output(output, force, example="-o params.toml", inputs=[*data, params_in])
    check_units(units)
    kn = {k: _known_value(k, v) for k, v in parse_assignments(known, "--known").items()}
    masses = {Path(k).name: _mass(k, v) for k, v in parse_assignments(added_mass,
                                                                       "--added-mass").items()}
    rng = parse_range(band, "--band", positive=True) if band else None
    if check_plant(plant) != "actuator":
        _refuse_actuator_options(plant, {
            "--added-mass": bool(added_mass), "--params": params_in is not None,
            "--actuator": actuator is not None, "--extended-coil": extended_coil,
            "--coil": coil != "auto", "--creep/--no-creep": creep is not None,
            "--fit-delays/--no-fit-delays": fit_delays is not None, "--sd": sd is not None,
            "--strict": strict, "--units": units != "lab"})
        return plant_fit.run(plant, data, output, rng, readopts.mapping(mapping, fs), kn,
                            as_json, force)
    if actuator and actuator not in ("electromagnetic", "hydraulic"):
        err(f"error: --actuator {actuator}: use electromagnetic or hydraulic")
        raise typer.Exit(2)
    area = parse_quantity(sd, "area", "--sd") if sd else None
    with progress_bar("hid fit") as update:   # the fit's steps beside a rich bar, lines piped
        result = fit([str(p) for p in data], known=kn, band=rng, added_mass=masses,
                     mapping=readopts.mapping(mapping, fs),
                     params_in=str(params_in) if params_in else None, actuator=actuator,
                     extended_coil=extended_coil, strict=strict, coil=coil, creep=creep,
                     fit_delays=fit_delays, sd=area,
                     progress=update)
    result.write(output, force)
    _show(result, output, as_json, units)


def _show(result, output: Path, as_json: bool, units: str) -> None:
    """The fit's problems, then its JSON, T/S table or parameter table."""
    from hid.cli.ts_table import print_loudspeaker
    from hid.identification.domain_view import domain_summary, is_loudspeaker

    for p in result.problems:
        warn(p)
    if as_json:
        print_json(domain_summary(result, units))
    elif is_loudspeaker(result):
        print_loudspeaker(result, units)
        _models(result)
    else:
        _table(result)
        err(f"wrote {output}")


def _mass(name: str, value: str) -> float:
    from hid.errors import SchemaError
    from hid.units import parse_quantity

    kg = parse_quantity(value, "mass", f"--added-mass {name}")
    if not 0 <= kg < float("inf"):
        raise SchemaError(f"--added-mass {name}={value}: an added mass must be finite and "
                          ">= 0 (for example '8.017 g')")
    return kg


def _refuse_actuator_options(plant: str, used: dict[str, bool]) -> None:
    """Exit 2 with one line when options of the actuator model are given to another plant
    (never ignore them silently)."""
    given = [flag for flag, on in used.items() if on]
    if given:
        err(f"error: {', '.join(given)}: apply to the actuator model only, not to "
            f"--plant {plant}; leave {'it' if len(given) == 1 else 'them'} out")
        raise typer.Exit(2)


def _known_value(name: str, value: str) -> float:
    """SI number; a mass or a delay may carry a unit ('8.017 g', '2 ms'); finite, and > 0
    (>= 0 for dampings, stiffness and delays) as the parameter table says."""
    from hid.errors import SchemaError
    from hid.models.params import EM_PARAMETERS, HYD_PARAMETERS
    from hid.units import parse_quantity

    if name == "m":
        v = parse_quantity(value, "mass", f"--known {name}")
    elif name.startswith("tau_"):
        v = parse_quantity(value, "time", f"--known {name}")
    else:
        v = _number(name, value)
    spec = EM_PARAMETERS.get(name) or HYD_PARAMETERS.get(name)
    positive = bool(spec and spec[2])
    if not abs(v) < float("inf") or v < 0 or (positive and v == 0):
        raise SchemaError(f"--known {name}={value}: must be a finite number "
                          f"{'> 0' if positive else '>= 0'} (SI units, e.g. R=3.58)")
    return v


def _number(name: str, value: str) -> float:
    from hid.errors import SchemaError

    try:
        return float(value)
    except ValueError:
        raise SchemaError(f"--known {name}={value}: not a number (SI units, e.g. "
                          "R=3.58)") from None


def _table(result) -> None:
    typer.echo(f"{'parameter':<12}{'value':>14}{'std':>12}  {'unit':<10}status")
    for n, p in result.params.parameters.items():
        std = f"{p.std:.3g}" if p.std is not None else "-"
        # an unidentifiable parameter's value is a placeholder: never show it as a result
        value = "-" if p.status == "unidentifiable" else f"{p.value:.6g}"
        typer.echo(f"{n:<12}{value:>14}{std:>12}  {p.unit:<10}{p.status}")
    for line in result.identifiability.explanations:
        typer.echo(f"identifiability: {words(line)}")
    _decay_lines(result)
    _mode_lines(result)
    _models(result)
    _amplifier(result)
    if result.thiele_small is not None:
        _thiele_small(result.thiele_small)


def _amplifier(result) -> None:
    """The current-amplifier model the fit found (or held), when it is in question."""
    from hid.identification.amp_words import amplifier_line

    line = amplifier_line(result.params)
    if line:
        typer.echo(line)


def _decay_lines(result) -> None:
    """What the decays determine on their own (no mass needed), with standard errors."""
    from hid.identification.decay_result import determined_rows

    for mass in sorted({d.added_mass for d in result.decays.decays if d.reliable}):
        det = result.decays.determined(mass)
        n = next(iter(det.values()))["n"] if det else 0
        extra = f" with {mass * 1e3:g} g added" if mass else ""
        typer.echo(f"decays ({n}{extra}) determine:")
        for label, value, std, unit in determined_rows(det):
            typer.echo(f"  {label:<10}{value:>14.6g}{std:>12.3g}  {unit}")


def _mode_lines(result) -> None:
    """Every mode a multi-mode record rang in, with 95 % intervals."""
    modes = result.decays.modes()
    if len(modes) < 2:
        return
    typer.echo(f"modes ({modes[0]['method']}, [95 % intervals]; mode 0 gives what the "
               "decays determine):")
    for m in modes:
        (f_lo, f_hi), (z_lo, z_hi) = m["f_n_hz_95"], m["zeta_95"]
        flag = "" if m["reliable"] else "  NOT RELIABLE (see warnings)"
        typer.echo(f"  mode {m['mode']}: f_n {m['f_n_hz']:.6g} Hz [{f_lo:.6g}, {f_hi:.6g}]"
                   f"  zeta {m['zeta']:.4g} [{z_lo:.4g}, {z_hi:.4g}]  amplitude "
                   f"{m['amplitude_m']:.3g} m{flag}")


def _models(result) -> None:
    if len(result.models) < 2:
        return
    for m in result.models:
        mark = "selected" if m.selected else ("rejected: " + m.rejected[:60]
                                              if m.rejected is not None else "")
        bic = f"BIC {m.bic:.1f}" if m.bic is not None else ""
        typer.echo(f"model: {m.model:<55}{bic:>14}  {mark}")


def _thiele_small(ts) -> None:
    classic = ts.classic or {}
    typer.echo(f"{'Thiele-Small':<12}{'value':>14}{'std':>12}  {'unit':<8}{'classical':>12}")
    for n, q in ts.items():
        std = f"{q.std:.3g}" if q.std is not None else "-"
        c = classic.get(n)
        ref = f"{c:.6g}" if isinstance(c, int | float) else "-"
        typer.echo(f"{n:<12}{q.value:>14.6g}{std:>12}  {q.unit:<8}{ref:>12}")
    if ts.model:
        typer.echo(f"thiele-small: from the {ts.model} model; classical = IEC 60268-5 / "
                   "Small reading of the same curve")
    for note in ts.notes:
        typer.echo(f"thiele-small: {words(note)}")
