"""Option groups beside flat keywords: the one mechanism behind
:mod:`hid.design.options` and :mod:`hid.identification.fit_options`.

A function such as ``design()`` or ``fit()`` takes its options either as flat keywords
(the notebook convenience) or as a few frozen option objects (one idea each), each also
accepted as a dict of its fields. :func:`resolve_groups` merges the two into the flat
values the function runs on, and records which argument each value came from
(``kp`` or ``gains.kp``) so that a range error names what the user wrote.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import fields
from typing import Any, TypeVar

from hid.errors import HidError

T = TypeVar("T")


def as_group(cls: type[T], value: Any, argument: str, error: type[HidError]) -> T:
    """``value`` as an option object of class ``cls``.

    Parameters
    ----------
    cls : type
        The option class (a frozen dataclass).
    value : cls, dict or None
        An instance, a dict of its fields, or None for the defaults.
    argument : str
        The Python argument, named in errors (``"gains"``).
    error : type of HidError
        The error raised for a value that is neither, or an unknown key.

    Returns
    -------
    cls
        The option object.
    """
    if isinstance(value, cls):
        return value
    if value is None:
        return cls()
    if not isinstance(value, Mapping):
        raise error(f"{argument}: a {type(value).__name__} is not a {cls.__name__} "
                    f"(or a dict of its fields: {_names(cls)})")
    unknown = [repr(k) for k in value if k not in {f.name for f in fields(cls)}]
    if unknown:
        raise error(f"{argument}: unknown key(s) {', '.join(unknown)}; the keys of "
                    f"{cls.__name__} are {_names(cls)}")
    return cls(**value)


def _names(cls) -> str:
    return ", ".join(f.name for f in fields(cls))


def resolve_groups(flat: dict[str, Any], groups: dict[str, Any],
                   classes: Mapping[str, type], where: Mapping[str, tuple[str, str]],
                   error: type[HidError]) -> tuple[dict[str, Any], dict[str, str]]:
    """The flat values a function runs on, and the argument each came from.

    Parameters
    ----------
    flat : dict
        The flat keywords as given (their defaults where not given).
    groups : dict
        Group argument -> an option object, a dict of its fields, or None.
    classes : mapping
        Group argument -> its option class.
    where : mapping
        Flat keyword -> (group argument, field name).
    error : type of HidError
        Raised when a group and one of its flat keywords are both given.

    Returns
    -------
    values : dict
        Flat keyword -> value (the group's field where the group was given).
    names : dict
        Flat keyword -> the argument to name in errors (``kp`` or ``gains.kp``).
    """
    values, names = dict(flat), {k: k for k in flat}
    for group, raw in groups.items():
        if raw is None:
            continue
        opt = as_group(classes[group], raw, group, error)
        default = classes[group]()
        for key, (g, f) in where.items():
            if g != group:
                continue
            if _differs(flat[key], getattr(default, f)):
                raise error(f"give {key} either flat or in {group} ({group}.{f}), not both")
            values[key], names[key] = getattr(opt, f), f"{group}.{f}"
    return values, names


def _differs(value: Any, default: Any) -> bool:
    if value is default:
        return False
    try:
        return bool(value != default)
    except (TypeError, ValueError):   # an array compared elementwise
        return True
