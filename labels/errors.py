"""Label errors; ``problems`` are ``(field, message)`` pairs, like whgen's ConfigError."""

from __future__ import annotations

import math


class LabelConfigError(ValueError):
    """Invalid label settings; ``problems`` lists ``(field, message)``."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("; ".join(f"{k}: {m}" for k, m in self.problems))


class LabelInputError(ValueError):
    """The scene cannot be labelled as asked (a transmitter inside an obstacle, say)."""


def is_finite_number(value) -> bool:
    """A real number (not a bool) that a float holds finitely: ``10**400`` is an int Python
    holds exactly, but ``math.isfinite`` cannot convert it (OverflowError), and no setting
    means it; NaN and inf are refused too."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False
