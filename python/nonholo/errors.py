"""Error classes: bad input is an :class:`InvalidInputError` (a ``ValueError``); a valid
problem without an answer is an :class:`InfeasibleError`."""

from nonholo._core import InfeasibleError, InvalidInputError

__all__ = ["InfeasibleError", "InvalidInputError"]
