"""Argument checks shared by the whole package: one wording, one argument order.

Every check takes ``(name, value, ...)``, returns the value converted (``float``
or ``int``) and raises :class:`~pinflex.exceptions.ConfigError` carrying ``name``
as its key, with a message of the form ``"<name> = <value>: must be <rule>"``.
Numbers are recognised by the :mod:`numbers` ABCs (NumPy registers its scalars
there), so the scalar checks do not import NumPy (``pinflex tune --help`` checks its
defaults with them without loading it); the vector checks import it when called.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

from pinflex.exceptions import ConfigError

if TYPE_CHECKING:
    import numpy as np


def fail(name: str, value: Any, rule: str) -> None:
    """Raise the ConfigError ``"<name> = <value>: <rule>"``."""
    raise ConfigError(f"{name} = {value!r}: {rule}", key=name)


def finite(name: str, value: Any) -> float:
    """``value`` as a float; it must be a finite real number (not a bool)."""
    if isinstance(value, bool) or not isinstance(value, numbers.Real):
        fail(name, value, "must be a finite number")
    number = float(value)
    if not math.isfinite(number):
        fail(name, value, "must be a finite number")
    return number


def positive(name: str, value: Any) -> float:
    """``value`` as a float; it must be finite and > 0."""
    if not finite(name, value) > 0.0:
        fail(name, value, "must be positive")
    return float(value)


def non_negative(name: str, value: Any) -> float:
    """``value`` as a float; it must be finite and >= 0."""
    if not finite(name, value) >= 0.0:
        fail(name, value, "must not be negative")
    return float(value)


def at_least(name: str, value: Any, minimum: float = 0.0, strict: bool = False) -> float:
    """``value`` as a float; it must be finite and >= ``minimum`` (> with ``strict``)."""
    number = finite(name, value)
    if number < minimum or (strict and number == minimum):
        fail(name, value, f"must be a finite number {'>' if strict else '>='} {minimum:g}")
    return number


def in_range(name: str, value: Any, low: float, high: float, *, open_low: bool = False,
             open_high: bool = False, unit: str = "") -> float:
    """``value`` as a float; it must lie in [low, high] (or the open ends asked for)."""
    number = finite(name, value)
    below = number <= low if open_low else number < low
    above = number >= high if open_high else number > high
    if below or above:
        left, right = "(" if open_low else "[", ")" if open_high else "]"
        fail(name, value, f"must lie in {left}{low:g}, {high:g}{right}{' ' + unit if unit else ''}")
    return number


def whole_number(name: str, value: Any, minimum: int = 0, maximum: int | None = None) -> int:
    """``value`` as an int; it must be a whole number (not a bool) in [minimum, maximum]."""
    if isinstance(value, bool) or not isinstance(value, numbers.Integral):
        fail(name, value, f"must be a whole number >= {minimum}")
    number = int(value)
    if number < minimum:
        fail(name, value, f"must be a whole number >= {minimum}")
    if maximum is not None and number > maximum:
        fail(name, value, f"must be a whole number <= {maximum}")
    return number


def real_vector(name: str, value: Any, size: int, unit: str) -> np.ndarray:
    """``value`` as a float vector of ``size`` entries (any array of exactly that many).

    Non-finite entries are left for the caller to judge.

    Raises:
        ConfigError: ``value`` is a string, ``None``, complex, not numeric, or has
            another number of entries.
    """
    import numpy as np

    if value is None or isinstance(value, (str, bytes)):
        raise ConfigError(f"{name} = {value!r}: expected {size} numbers [{unit}]", key=name)
    try:
        arr = np.asarray(value)
    except (TypeError, ValueError):
        raise ConfigError(f"{name} = {value!r}: expected {size} numbers [{unit}]",
                          key=name) from None
    if arr.dtype.kind not in "iuf":
        raise ConfigError(f"{name} = {value!r}: expected {size} real numbers [{unit}], got "
                          f"{'complex' if arr.dtype.kind == 'c' else arr.dtype} values", key=name)
    if arr.size != size:
        raise ConfigError(f"{name} has shape {arr.shape}: expected {size} numbers [{unit}]",
                          key=name)
    return arr.astype(float).reshape(size)


def finite_vector(name: str, value: Any, size: int, unit: str) -> np.ndarray:
    """Like :func:`real_vector`, and every entry finite.

    Raises:
        ConfigError: as :func:`real_vector`, or an entry is NaN or infinite.
    """
    import numpy as np

    arr = real_vector(name, value, size, unit)
    if not np.all(np.isfinite(arr)):
        raise ConfigError(f"{name} = {arr.tolist()!r}: every entry must be finite [{unit}]",
                          key=name)
    return arr


def one_of(name: str, value: Any, choices: Sequence[str]) -> str:
    """``value``; it must be one of ``choices``."""
    if value not in choices:
        fail(name, value, f"must be one of {', '.join(choices)}")
    return value


def index_of(names: Sequence[str], name: str, what: str) -> int:
    """The position of ``name`` in ``names``; an unknown name lists the valid ones."""
    try:
        return list(names).index(name)
    except ValueError:
        raise ConfigError(
            f"unknown {what} '{name}'; the {what}s are {', '.join(names)}", key=what
        ) from None


__all__ = [
    "at_least",
    "fail",
    "finite",
    "finite_vector",
    "in_range",
    "index_of",
    "non_negative",
    "one_of",
    "positive",
    "real_vector",
    "whole_number",
]
