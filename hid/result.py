"""What every result of a stage (fit, design, simulation) offers besides its own fields.

A module at the bottom of the house: it imports nothing above :mod:`hid.errors` and
:mod:`hid.arguments`. The figures are drawn by :mod:`hid.reports.results` (the report's
own section builders, registered there per result type), which sits above every stage;
so it is not imported here but plugged in from above: the package's container
(``hid/__init__.py``, which Python runs before any ``hid.…`` module) hands
:func:`plug_views` the way to it. Its ``__post_init__``
checks every field of a result built by hand against the field's annotation
(:func:`check_fields`), so ``FitResult(inputs=42, ...)`` is one HidError naming ``inputs``.
"""

from __future__ import annotations

import dataclasses
import sys
from collections.abc import Callable
from types import ModuleType
from typing import Any

from hid.display import Display
from hid.errors import HidError

#: an annotation -> the test a value must pass ("| None" is stripped first)
_SIMPLE = {"float": "real", "int": "real", "bool": "bool", "str": "str",
           "np.ndarray": "array"}

#: gives the module that draws results (``figures(result)``, ``plot(result, which)``);
#: set by :func:`plug_views`
_views: list[Callable[[], ModuleType]] = []


def plug_views(views: Callable[[], ModuleType]) -> None:
    """Draw results with the module ``views()`` returns (its ``figures`` and ``plot``).

    Called once by ``hid/__init__.py`` with a function that imports
    :mod:`hid.reports.results` on first use, so ``import hid`` stays light and this
    module never imports the reports above it.
    """
    _views[:] = [views]


def _drawer() -> ModuleType:
    if not _views:  # pragma: no cover - hid/__init__.py always plugs it
        raise HidError("result: no figure drawer is plugged in (hid.result.plug_views)")
    return _views[0]()


class Result(Display):
    """``figures()`` and ``plot()`` besides :class:`Display`'s ``to_dict()``, ``repr``,
    ``_repr_html_`` and ``report()``, for a result that has ``summary()``; its fields
    are checked against their annotations when built."""

    def __post_init__(self) -> None:
        check_fields(self)

    def figures(self) -> dict[str, Any]:
        """The result's figures by name, as ``hid report`` draws them."""
        return _drawer().figures(self)

    def plot(self, which: str | None = None) -> Any:
        """One matplotlib Figure of the result (``which``: a name from :meth:`figures`)."""
        return _drawer().plot(self, which)


def check_fields(obj: Any) -> None:
    """Each field of the dataclass ``obj`` has the kind its annotation says (a number, a
    bool, a str, an array of numbers, a list, a dict, an instance of a named class; None
    where the annotation allows it); else a :class:`~hid.errors.HidError` naming the
    class, the field and the value."""
    from hid.arguments import is_real, shown

    scope = vars(sys.modules[type(obj).__module__])
    for f in dataclasses.fields(obj):
        value, ann = getattr(obj, f.name), str(f.type).replace(" ", "")
        options = ann.split("|")
        if value is None and "None" in options:
            continue
        if not any(_fits(value, o, scope, is_real) for o in options if o != "None"):
            raise HidError(f"{type(obj).__name__}: {f.name} = {shown(value)}: a "
                           f"{type(value).__name__} is not {f.type}")


def _fits(value: Any, ann: str, scope: dict, is_real) -> bool:
    import numpy as np

    kind = _SIMPLE.get(ann)
    if kind == "real":
        return is_real(value)
    if kind == "bool":
        return isinstance(value, bool | np.bool_)
    if kind == "str":
        return isinstance(value, str)
    if kind == "array":
        return isinstance(value, np.ndarray | list | tuple) and \
            np.asarray(value).dtype.kind in "biufc"
    base = ann.split("[")[0]
    if base in ("list", "tuple"):
        return isinstance(value, list | tuple)
    if base == "dict":
        return isinstance(value, dict)
    if base in ("Any", "object"):
        return True
    cls = scope.get(base)
    try:
        return not isinstance(cls, type) or isinstance(value, cls)   # unknown names pass
    except TypeError:   # a typing construct that isinstance cannot take (Any on 3.11)
        return True
