"""A result's report section is found by its type (hid.reports.results.VIEWS), not its name.

The registry matches the type object against the result's MRO, so a subclass gets its
base's section and a class that merely shares a result's name gets none; the result
classes reach the report through the plug hid/__init__.py sets (hid.result.plug_views),
never by an import (the layers contract in pyproject.toml, tests/test_layers.py).
"""

import subprocess
import sys

import pytest

from hid.errors import HidError
from hid.identification.fit import FitResult
from hid.reports.results import VIEWS, is_result, result_section, view_of
from hid.result import Result
from hid.simulation.common import SimulationResult
from hid.simulation.tracking_result import TrackingResult


def _bare(cls):
    """An instance without running the dataclass's __init__ (only its type matters)."""
    return object.__new__(cls)


def _all_result_types() -> set[type]:
    import hid.design.design  # noqa: F401 - load every module that defines a result
    import hid.design.monte_carlo  # noqa: F401
    import hid.simulation.monte_carlo  # noqa: F401
    import hid.simulation.sampled_bounds  # noqa: F401
    import hid.simulation.simulate_transfer  # noqa: F401

    out, todo = set(), [Result]
    while todo:
        for sub in todo.pop().__subclasses__():
            if sub.__module__.startswith("hid."):
                out.add(sub)
                todo.append(sub)
    return out


def test_every_registered_view_names_a_result_type():
    for view in VIEWS:
        cls = view.type(load=True)
        assert isinstance(cls, type) and issubclass(cls, Result), view


def test_every_result_type_has_a_view():
    missing = {c.__name__ for c in _all_result_types() if view_of(_bare(c)) is None}
    assert missing == set()
    assert "SimulationMonteCarlo" in {c.__name__ for c in _all_result_types()}


def test_a_subclass_gets_its_own_view_else_its_bases():
    assert view_of(_bare(TrackingResult)).title == "Tracking simulation"
    assert view_of(_bare(SimulationResult)).title == "Hybrid simulation"

    class LabFit(FitResult):
        pass

    assert view_of(_bare(LabFit)) is view_of(_bare(FitResult))
    assert view_of(_bare(LabFit)).title == "Identification"


def test_a_class_that_only_shares_the_name_has_no_view():
    impostor = type("FitResult", (Result,), {"summary": lambda self: {}})
    obj = _bare(impostor)
    assert view_of(obj) is None and not is_result(obj)
    with pytest.raises(HidError, match="a FitResult has no report section"):
        result_section(obj)
    with pytest.raises(HidError, match="a FitResult has no report section"):
        obj.plot()   # through the plug: hid.result -> hid.reports.results
    assert not is_result("FitResult") and not is_result(42)


def test_the_plug_is_set_and_import_hid_result_stays_light():
    code = ("import sys, hid.result as r; print(len(r._views)); "
            "print(any(m.startswith(('hid.reports', 'matplotlib')) for m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, timeout=120).stdout.split()
    assert out == ["1", "False"]


def test_a_second_order_fit_reports_its_own_numbers(tmp_path):
    """The plant section shows the fitted fn, zeta and gain (from an FRF written here)."""
    import numpy as np
    from scipy import signal

    from hid.data.recording import FRF
    from hid.identification.second_order_fit import fit_second_order
    from hid.reports.report import report

    fn, zeta, gain = 12.0, 0.05, 2e-3
    wn = 2 * np.pi * fn
    f = np.linspace(1, 40, 400)
    _, h = signal.freqs([gain * wn**2], [1, 2 * zeta * wn, wn**2], 2 * np.pi * f)
    r = fit_second_order([FRF(f, h * (1 + 1e-3 * np.cos(7 * f)), "stimulus",
                              "displacement", "voltage", name="plant")])
    out = report([r], tmp_path / "plant.html")
    html = out.read_text() if hasattr(out, "read_text") else (tmp_path / "plant.html").read_text()
    assert "second-order plant" in html
    assert f"{r.value('fn'):.6g}" in html and abs(r.value("fn") - fn) < 1e-3 * fn
