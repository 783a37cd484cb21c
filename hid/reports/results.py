"""Report sections and figures of in-memory results (fit, design, simulation).

The same section builders as the file reports, applied to the objects the library
returns, so ``result.plot()`` shows exactly the figures ``hid report`` would, and
``report([fit, des, run], "r.html")`` needs no files on disk.

Each result type's section is found in the registry :data:`VIEWS` (:func:`register`), by
the type itself and its MRO, never by the class's name; the result classes do not know
it. ``result.plot()`` reaches this module through the plug ``hid/__init__.py`` sets
(:func:`hid.result.plug_views`), since :mod:`hid.result` sits below every stage.
"""

from __future__ import annotations

import importlib
import sys
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

from hid.errors import HidError
from hid.reports.document import FigureBlock, Section
from hid.result import Result

#: builds a result's section: ``build(section, result, recordings)``
Build = Callable[[Section, Any, list | None], None]


@dataclass(frozen=True)
class View:
    """How a report shows one result type: the type (where it is imported from), the
    section's title and the function that fills the section."""

    module: str
    name: str
    title: str
    build: Build

    def type(self, load: bool = False) -> type | None:
        """The result type; None while its module is not imported (unless ``load``)."""
        mod = importlib.import_module(self.module) if load else sys.modules.get(self.module)
        return getattr(mod, self.name, None)


#: the result types a report can show, each with its section (see :func:`register`)
VIEWS: list[View] = []


def register(module: str, name: str, title: str, build: Build) -> None:
    """Show results of the type ``module.name`` in a report section ``title`` filled by
    ``build(section, result, recordings)``.

    The registry names each type by where it is imported from, and matches it as the
    type object, against the result's whole MRO (a subclass gets its own view, else its
    base's). It does not import the types to fill the registry: a result's module is
    loaded whenever a result exists, and importing every stage for a report of files
    would cost seconds. The result classes know nothing of this registry.
    """
    VIEWS.append(View(module, name, title, build))


def view_of(result: Any) -> View | None:
    """The view of ``result``'s type (or its nearest registered base); None if none."""
    if not isinstance(result, Result):
        return None
    for load in (False, True):   # the loaded modules first; all, if a type has moved
        by_type = {v.type(load): v for v in VIEWS}
        for cls in type(result).__mro__:
            if cls in by_type:
                return by_type[cls]
    return None


def is_result(obj: Any) -> bool:
    """Whether ``obj`` is a result a report can show (a fit, design or simulation)."""
    return view_of(obj) is not None


def result_section(result: Any, recordings: list | None = None,
                   title: str | None = None) -> Section:
    """The report section of one result (what ``hid report`` shows for its file)."""
    view = view_of(result)
    if view is None:
        raise HidError(f"result: a {type(result).__name__} has no report section; pass a "
                       "FitResult, DesignResult or SimulationResult")
    sec = Section(title or view.title)
    view.build(sec, result, recordings)
    return sec


def _fit(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.fit_section import add_fit_result

    add_fit_result(sec, result, recordings)


def _design(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.design_section import add_design

    add_design(sec, result)


def _tracking(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.tracking_section import add_tracking, from_tracking_result

    add_tracking(sec, from_tracking_result(result))


def _design_monte_carlo(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.design_section import add_design
    from hid.reports.mc_section import add_monte_carlo

    add_monte_carlo(sec, result)
    add_design(sec, result.design)


def _simulation_monte_carlo(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.sim_mc_section import add_simulation_monte_carlo

    add_simulation_monte_carlo(sec, result)
    _run(sec, result.nominal, recordings)


def _run(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.sim_section import add_run, from_result

    add_run(sec, from_result(result))


def _second_order(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.plant_section import add_second_order

    add_second_order(sec, result)


def _bounds(sec: Section, result: Any, recordings: list | None) -> None:
    from hid.reports.bounds_section import add_bounds

    add_bounds(sec, result)


register("hid.identification.fit_result", "FitResult", "Identification", _fit)
register("hid.identification.second_order_fit", "SecondOrderFit",
         "Identification: second-order plant", _second_order)
register("hid.design.design_result", "DesignResult", "Controller design", _design)
register("hid.design.monte_carlo", "DesignMonteCarlo",
         "Controller design over the fit's uncertainty", _design_monte_carlo)
register("hid.simulation.common", "SimulationResult", "Hybrid simulation", _run)
register("hid.simulation.simulate_transfer", "TransferResult", "Hybrid simulation", _run)
register("hid.simulation.monte_carlo", "SimulationMonteCarlo",
         "Hybrid simulation over the fit's uncertainty", _simulation_monte_carlo)
register("hid.simulation.tracking_result", "TrackingResult", "Tracking simulation",
         _tracking)
register("hid.simulation.sampled_bounds", "BoundsTable",
         "Hybrid-loop Kp bounds, computed and simulated (Table 7-1)", _bounds)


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
