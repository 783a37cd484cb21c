"""Report sections and figures of in-memory results (fit, design, simulation).

The same section builders as the file reports, applied to the objects the library
returns, so ``result.plot()`` shows exactly the figures ``hid report`` would, and
``report([fit, des, run], "r.html")`` needs no files on disk.
"""

from __future__ import annotations

from typing import Any

from hid.errors import HidError
from hid.reports.document import FigureBlock, Section

#: section titles per result type
TITLES = {"FitResult": "Identification", "DesignResult": "Controller design",
          "SimulationResult": "Hybrid simulation", "TransferResult": "Hybrid simulation",
          "TrackingResult": "Tracking simulation",
          "BoundsTable": "Hybrid-loop Kp bounds, computed and simulated (Table 7-1)",
          "DesignMonteCarlo": "Controller design over the fit's uncertainty"}


def is_result(obj: Any) -> bool:
    """Whether ``obj`` is a fit, design or simulation result."""
    return type(obj).__name__ in TITLES


def result_section(result: Any, recordings: list | None = None,
                   title: str | None = None) -> Section:
    """The report section of one result (what ``hid report`` shows for its file)."""
    kind = type(result).__name__
    sec = Section(title or TITLES.get(kind, kind))
    if kind == "FitResult":
        from hid.reports.fit_section import add_fit_result

        add_fit_result(sec, result, recordings)
    elif kind == "DesignResult":
        from hid.reports.design_section import add_design

        add_design(sec, result)
    elif kind == "TrackingResult":
        from hid.reports.tracking_section import add_tracking, from_tracking_result

        add_tracking(sec, from_tracking_result(result))
    elif kind == "DesignMonteCarlo":
        from hid.reports.design_section import add_design
        from hid.reports.mc_section import add_monte_carlo

        add_monte_carlo(sec, result)
        add_design(sec, result.design)
    elif kind in ("SimulationResult", "TransferResult"):
        from hid.reports.sim_section import add_run, from_result

        add_run(sec, from_result(result))
    elif kind == "BoundsTable":
        from hid.reports.bounds_section import add_bounds

        add_bounds(sec, result)
    else:
        raise HidError(f"result: a {kind} has no report section; pass a FitResult, "
                       "DesignResult or SimulationResult")
    return sec


def figures(result: Any) -> dict[str, Any]:
    """The result's figures by name, in report order (matplotlib Figures).

    Parameters
    ----------
    result : FitResult, DesignResult or SimulationResult
        The result to draw (as returned by :func:`hid.fit`, :func:`hid.design`,
        :func:`hid.simulate`).

    Returns
    -------
    dict of str to matplotlib.figure.Figure
        The figures the report shows for this result, by name; empty if none.
    """
    blocks = [b for b in result_section(result).blocks if isinstance(b, FigureBlock)]
    return {b.name or f"figure {i + 1}": b.figure for i, b in enumerate(blocks)}


def plot(result: Any, which: str | None = None) -> Any:
    """One figure of the result: ``which`` names it (see :func:`figures`), None the first.

    Parameters
    ----------
    result : FitResult, DesignResult or SimulationResult
        The result to draw.
    which : str, optional
        The figure's name, a key of :func:`figures`; None for the first.

    Returns
    -------
    matplotlib.figure.Figure
        The figure.
    """
    figs = figures(result)
    if not figs:
        raise HidError(f"result: this {type(result).__name__} has nothing to plot")
    if which is None:
        return next(iter(figs.values()))
    if which not in figs:
        several = [n for n in figs if n.startswith(f"{which}-")]
        if several:   # one path, several curves (impedances with added masses)
            raise HidError(f"which: {which!r} is {len(several)} figures, one per curve; "
                           "choose one of " + ", ".join(repr(n) for n in several))
        raise HidError(f"which: {which!r} is not a figure of this result; choose one of "
                       + ", ".join(repr(n) for n in figs))
    return figs[which]
