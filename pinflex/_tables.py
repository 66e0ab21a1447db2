"""One table machinery for the robot-file kinds: a key's default, unit, meaning and range.

A robot file's table is a frozen dataclass whose fields are its keys. Each field is
declared with :func:`entry`: its default and, in the field's metadata, its
:class:`Key` (unit, one-line meaning, plausible range). What is generated from a
table (:func:`keys_of`, :func:`ranges_of`) -- the commented robot file of
``pinflex config``, the documentation's key reference, the plausible ranges the
validation quotes -- therefore cannot drift from the defaults. A kind whose table
has the keys of another kind's with other defaults (or other meanings) is made
from it by :func:`variant`, so that no table is written twice.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from typing import Any, NamedTuple, TypeVar

T = TypeVar("T")

ROBOT_KINDS = ("linear_delta", "rotary_delta")
"""The built-in robot kinds of ``[robot] kind`` (a ``[robot] urdf`` file is the third way).
Here, free of imports, so that ``pinflex config --help`` lists them without NumPy."""

METADATA = "pinflex.key"
"""The field-metadata entry that holds a key's :class:`Key`."""


class Key(NamedTuple):
    """What the robot file says about one key."""

    unit: str
    """SI unit in brackets' notation (``m``, ``kg m^2``), ``-`` for a pure number or word."""
    meaning: str
    """What the value is, in one line."""
    range: tuple[float, float, str] | None = None
    """Plausible ``(low, high, unit)`` of a numeric key (quoted by the validation), if any."""


def entry(default: Any, unit: str, meaning: str,
        range: tuple[float, float, str] | None = None) -> Any:  # noqa: A002
    """A table field: its default, with its :class:`Key` in the field's metadata."""
    return dataclasses.field(default=default, metadata={METADATA: Key(unit, meaning, range)})


def keys_of(tables: Mapping[str, type]) -> dict[str, Key]:
    """Every key (``section.name``) of a kind's tables with its :class:`Key`, in file order."""
    return {f"{section}.{f.name}": f.metadata[METADATA]
            for section, cls in tables.items() for f in dataclasses.fields(cls)}


def ranges_of(tables: Mapping[str, type]) -> dict[str, tuple[float, float, str]]:
    """The plausible range ``(low, high, unit)`` of every numeric key of a kind's tables."""
    return {name: k.range for name, k in keys_of(tables).items() if k.range is not None}


def variant(base: type[T], name: str, module: str, doc: str, defaults: Mapping[str, Any],
            keys: Mapping[str, Key] | None = None) -> type[T]:
    """A table with ``base``'s keys (a subclass) and some other defaults or meanings.

    Args:
        base: the table (a frozen dataclass of :func:`entry` fields).
        name: the new class's name.
        module: the module it is defined in (``__name__``: pickling finds it there).
        doc: its docstring.
        defaults: key -> its default in the new table (each a key of ``base``).
        keys: key -> its :class:`Key` in the new table, where it differs.

    Raises:
        TypeError: a name that is not a key of ``base``.
    """
    keys = dict(keys or {})
    names = {f.name for f in dataclasses.fields(base)}  # type: ignore[arg-type]
    unknown = (set(defaults) | set(keys)) - names
    if unknown:
        raise TypeError(f"{name}: {sorted(unknown)} are not keys of {base.__name__}")
    new = [(f.name, f.type, entry(defaults.get(f.name, f.default), *keys.get(
        f.name, f.metadata[METADATA]))) for f in dataclasses.fields(base)  # type: ignore[arg-type]
        if f.name in defaults or f.name in keys]
    cls = dataclasses.make_dataclass(name, new, bases=(base,), frozen=True,
                                     namespace={"__doc__": doc})
    cls.__module__ = module
    return cls


__all__ = ["METADATA", "ROBOT_KINDS", "Key", "entry", "keys_of", "ranges_of", "variant"]
