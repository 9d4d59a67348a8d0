"""Argument checks shared by the env and its configs.

Every rejection is a :class:`ValueError` (a value out of range, NaN, inf) or a
:class:`TypeError` (the wrong kind of object) whose message names the argument (and the field
inside a config), the value given and what is allowed, so a bad ``gym.make`` call fails there,
by name, instead of deep inside ``reset`` or ``step``.

Configs are frozen dataclasses; :func:`check_fields` checks each field against its type
annotation (numbers real and finite, tuples of the annotated length, bools, literals), so a
field added to a config is checked without a line here. Ranges and cross-field rules stay in
each config's ``__post_init__``.
"""

from __future__ import annotations

import dataclasses
import functools
import math
import numbers
import types
import typing
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from typing import Any, Literal, TypeVar, Union

import numpy as np

T = TypeVar("T")


class ArgumentTypeError(TypeError, ValueError):
    """An argument of the wrong type.

    A ``TypeError`` as Python's conventions want, and a ``ValueError`` too, so the callers
    (suite loaders, the CLI) that already catch ``ValueError`` for bad input still catch it.
    """


def describe(value: Any) -> str:
    """``repr`` of a value, shortened, with its type: what the messages show the user."""
    text = repr(value)
    if len(text) > 80:
        text = text[:77] + "..."
    return f"{text} ({type(value).__name__})"


def is_real(value: Any) -> bool:
    """A real number: int, float, numpy scalar, Fraction; not bool, complex, str or array."""
    return isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_)


def is_integer(value: Any) -> bool:
    return isinstance(value, numbers.Integral) and not isinstance(value, bool | np.bool_)


def _interval(low: float, high: float, low_open: bool, high_open: bool) -> str:
    return f"{'(' if low_open else '['}{low:g}, {high:g}{')' if high_open else ']'}"


def real(
    name: str,
    value: Any,
    low: float = -math.inf,
    high: float = math.inf,
    *,
    low_open: bool = False,
    high_open: bool = False,
    unit: str = "",
) -> float:
    """``value`` as a float, if it is a finite real number inside the interval."""
    allowed = f"a finite real number in {_interval(low, high, low_open, high_open)}"
    allowed += f" {unit}" if unit else ""
    if not is_real(value):
        raise ArgumentTypeError(f"{name} must be {allowed}, got {describe(value)}")
    try:
        v = float(value)
    except OverflowError:  # a huge int or Fraction
        v = math.inf
    inside = (low < v if low_open else low <= v) and (v < high if high_open else v <= high)
    if not (math.isfinite(v) and inside):
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return v


def integer(name: str, value: Any, low: int, high: int, *, unit: str = "") -> int:
    """``value`` as an int, if it is an integer (not a bool) in ``[low, high]``."""
    allowed = f"an integer in [{low}, {high}]" + (f" {unit}" if unit else "")
    if not is_integer(value):
        raise ArgumentTypeError(f"{name} must be {allowed}, got {describe(value)}")
    if not low <= int(value) <= high:
        raise ValueError(f"{name} must be {allowed}, got {value!r}")
    return int(value)


def choice(name: str, value: Any, allowed: Sequence[str]) -> str:
    """``value`` if it is one of the strings ``allowed``."""
    if not isinstance(value, str):
        raise ArgumentTypeError(f"{name} must be one of {tuple(allowed)}, got {describe(value)}")
    if value not in allowed:
        raise ValueError(f"{name} must be one of {tuple(allowed)}, got {value!r}")
    return value


def vector(name: str, value: Any, length: int, *, what: str = "") -> tuple[float, ...]:
    """``value`` as a tuple of ``length`` finite floats (a tuple, list or 1-D array)."""
    allowed = what or f"{length} finite real numbers"
    if isinstance(value, np.ndarray):
        if value.ndim != 1:
            raise ArgumentTypeError(
                f"{name} must be {allowed}, got an array of shape {value.shape}"
            )
        value = value.tolist()
    if not isinstance(value, tuple | list):
        raise ArgumentTypeError(f"{name} must be {allowed}, got {describe(value)}")
    if len(value) != length:
        raise ValueError(f"{name} must be {allowed}, got {len(value)} values: {value!r}")
    return tuple(real(f"{name}[{i}]", v) for i, v in enumerate(value))


def instance(name: str, value: Any, cls: type[T], *, optional: bool = False) -> T | None:
    """``value`` if it is a ``cls`` (or None when ``optional``), else a TypeError."""
    if value is None and optional:
        return None
    if not isinstance(value, cls):
        allowed = f"a {cls.__name__}" + (" or None" if optional else "")
        raise ArgumentTypeError(f"{name} must be {allowed}, got {describe(value)}")
    return value


def config(name: str, value: Any, cls: type[T]) -> T:
    """A config argument: None gives ``cls()``; otherwise it must be a ``cls`` whose fields
    pass :func:`check_fields` and the class's own checks (re-run: a frozen dataclass can
    still be edited with ``object.__setattr__``). Messages start with ``name``."""
    if value is None:
        return cls()
    value = instance(name, value, cls)
    with argument(name):
        check_fields(value)
        init = {f.name: getattr(value, f.name) for f in dataclasses.fields(value) if f.init}  # type: ignore[arg-type]
        cls(**init)
    return value


@contextmanager
def argument(name: str) -> Iterator[None]:
    """Re-raise a ValueError/TypeError from inside as one whose message starts ``name:``."""
    try:
        yield
    except (ValueError, TypeError) as exc:
        message = str(exc)
        if not message.startswith(f"{name}"):
            message = f"{name}: {message}"
        if isinstance(exc, TypeError):
            raise ArgumentTypeError(message) from exc
        raise ValueError(message) from exc


# ------------------------------------------------------------------ dataclass fields
@functools.cache
def _hints(cls: type) -> dict[str, Any]:
    return typing.get_type_hints(cls)


def check_fields(obj: Any) -> None:
    """Check every field of the dataclass ``obj`` against its annotation.

    ``float``: a finite real number; ``int``: an integer; ``bool``: a bool; ``str``: a string;
    ``tuple[X, Y]`` / ``tuple[X, ...]``: a tuple, list or 1-D array of that length whose items
    pass; ``X | None``: None or an X; ``Literal[...]``: one of the values. Other annotations
    (paths, mappings, classes) are left to the class. The message names
    ``ClassName.field`` (and the index inside a tuple), the value and what is allowed.
    """
    hints = _hints(type(obj))
    owner = type(obj).__name__
    for f in dataclasses.fields(obj):
        hint = hints.get(f.name)
        if hint is not None:
            _check(f"{owner}.{f.name}", getattr(obj, f.name), hint)


def _check(label: str, value: Any, hint: Any) -> None:
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is float:
        real(label, value)
    elif hint is int:
        if not is_integer(value):
            raise ArgumentTypeError(f"{label} must be an integer, got {describe(value)}")
    elif hint is bool:
        if not isinstance(value, bool | np.bool_):
            raise ArgumentTypeError(f"{label} must be True or False, got {describe(value)}")
    elif hint is str:
        if not isinstance(value, str):
            raise ArgumentTypeError(f"{label} must be a string, got {describe(value)}")
    elif hint is type(None):
        if value is not None:
            raise ArgumentTypeError(f"{label} must be None, got {describe(value)}")
    elif origin is Union or origin is types.UnionType:
        if value is None and type(None) in args:
            return
        options = [a for a in args if a is not type(None)]
        errors = []
        for option in options:
            try:
                _check(label, value, option)
                return
            except (TypeError, ValueError) as exc:
                errors.append(exc)
        if len(errors) == 1:  # X | None: the X's message, saying None is allowed too
            err = errors[0]
            raise type(err)(f"{err} (or None)") from None
        raise ArgumentTypeError(f"{label} must be a {hint}, got {describe(value)}")
    elif origin is Literal:
        if not any(value == a and type(value) is type(a) for a in args):
            raise ValueError(f"{label} must be one of {args}, got {value!r}")
    elif origin is tuple:
        items = _items(label, value, hint)
        if len(args) == 2 and args[1] is Ellipsis:
            for i, item in enumerate(items):
                _check(f"{label}[{i}]", item, args[0])
        elif args:
            if len(items) != len(args):
                raise ValueError(f"{label} must have {len(args)} items ({hint}), got {value!r}")
            for i, (item, arg) in enumerate(zip(items, args, strict=True)):
                _check(f"{label}[{i}]", item, arg)


def _items(label: str, value: Any, hint: Any) -> list[Any]:
    if isinstance(value, np.ndarray) and value.ndim == 1:
        return value.tolist()
    if not isinstance(value, tuple | list):
        raise ArgumentTypeError(f"{label} must be a tuple ({hint}), got {describe(value)}")
    return list(value)
