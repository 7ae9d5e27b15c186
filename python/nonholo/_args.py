"""Python arguments to the core's types: a number or a sequence of numbers, or an
:class:`InvalidInputError` that names the parameter (never a bare TypeError or IndexError)."""

from __future__ import annotations

import numbers as _numbers
from collections.abc import Iterable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from nonholo.errors import InvalidInputError


def short(value: Any) -> str:
    """The repr of `value`, cut to 60 characters for an error message."""
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."


def number(name: str, value: Any) -> float:
    """`value` as a float: a real number (numpy's included), not a bool or a string."""
    if isinstance(value, bool) or not isinstance(value, _numbers.Real):
        raise InvalidInputError(f"{name}={short(value)} must be a number")
    try:
        return float(value)
    except OverflowError:
        raise InvalidInputError(f"{name}={short(value)} must be a number within the floats' range") from None


def numbers(name: str, values: Any, size: int | None = None, layout: str = "") -> list[float]:
    """`values` as floats: a sequence of real numbers (of `size`, shown as `layout`)."""
    what = f"{size} numbers {layout}".strip() if size is not None else "a sequence of numbers"
    if isinstance(values, (str, bytes)) or not isinstance(values, Iterable):
        raise InvalidInputError(f"{name}={short(values)} must be {what}")
    out = [number(f"{name}[{i}]", v) for i, v in enumerate(values)]
    if size is not None and len(out) != size:
        raise InvalidInputError(f"{name}={short(values)} must be {what}")
    return out


def floats(name: str, values: Any, ndim: int) -> NDArray[np.float64]:
    """`values` as a contiguous float64 array of `ndim` dimensions."""
    try:
        array = np.ascontiguousarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name}={short(values)} must be an array of numbers") from None
    if array.ndim != ndim:
        raise InvalidInputError(f"{name} has shape {array.shape}, expected {ndim} dimensions")
    return array
