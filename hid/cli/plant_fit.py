"""`hid fit --plant second-order`: a generic mass–spring–damper with an input gain."""

from __future__ import annotations

import math
from pathlib import Path

import typer

from hid.cli.common import err, print_json, warn


def run(plant: str, data: list[Path], output: Path, band, mapping, known: dict,
        as_json: bool, force: bool) -> None:
    """The ``--plant`` models other than the actuator: one library call each."""
    from hid.errors import SchemaError

    allowed = ("me", "ce", "ke") if plant == "transfer" else ()
    extra = [k for k in known if k not in allowed]
    if extra:
        raise SchemaError(f"--known {extra[0]}: --plant {plant} has no parameter to fix "
                          + ("(it takes --known me, ce, ke: the specimen)" if allowed else
                             "(fn, zeta and the gain all come from the data)"))
    if plant == "transfer":
        return _transfer(data, output, band, mapping, known, as_json, force)
    from hid.identification.second_order_fit import fit_second_order

    result = fit_second_order([str(p) for p in data], band=band, mapping=mapping)
    result.write(output, force)
    for note in result.notes:
        warn(note, "note")
    s = result.summary()
    if as_json:
        print_json(s)
        return
    typer.echo(f"second-order plant from {s['data']} ({s['output']} output)")
    typer.echo(f"{'parameter':<12}{'value':>14}{'std':>12}  {'95 % interval':<28}{'unit'}")
    for name, p in s["parameters"].items():
        if p["status"] != "estimated":
            continue
        lo, hi = p["ci95"]
        typer.echo(f"{name:<12}{p['value']:>14.6g}{p['std']:>12.3g}  "
                   f"{f'{lo:.6g} … {hi:.6g}':<28}{p['unit']}")
    missing = [n for n, p in s["parameters"].items() if p["status"] != "estimated"]
    if missing:
        typer.echo("not measured: " + ", ".join(missing) + " (a free decay has no input)")
    err(f"wrote {output}")


def _transfer(data, output, band, mapping, known, as_json, force) -> None:
    """xm/u of a transfer system, written as ``hid.transfer/1``."""
    from hid.identification.transfer_from_data import fit_transfer

    model = fit_transfer([str(p) for p in data], known=known, band=band, mapping=mapping)
    model.write(output, force)
    s = model.summary()
    if as_json:
        print_json(s)
        return
    chosen = next(o for o in s["orders"] if o["chosen"])
    typer.echo(f"transfer system xm/u: {chosen['n_num']} zeros, {chosen['n_den']} poles "
               f"(the stable one of lowest BIC among {len(s['orders'])} orders tried), "
               f"relative rms residual {s['residual_rms']:.3g}")
    for p in model.fit.poles:
        wn = abs(p)
        typer.echo(f"  pole {p.real:>12.5g} {p.imag:+12.5g}j  ({wn / (2 * math.pi):.4g}"
                   f" Hz, zeta {-p.real / wn:.3g})")
    me, ce, ke = model.specimen
    typer.echo(f"specimen: me {me:g} kg, ce {ce:g} N s/m, ke {ke:g} N/m")
    err(f"wrote {output} (hid design --transfer-system {output})")
