"""Label errors; ``problems`` are ``(field, message)`` pairs, like whgen's ConfigError."""

from __future__ import annotations

import functools
import math
import numbers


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
    if isinstance(value, bool) or not isinstance(value, numbers.Real):  # numpy scalars too
        return False
    try:
        return math.isfinite(value)
    except OverflowError:
        return False


class Validated:
    """Base of the frozen label configs: ``__post_init__`` raises :class:`LabelConfigError`
    with every ``(field, message)`` that ``_problems()`` yields, then lets ``_normalise()``
    store canonical values (tuples of floats) through ``object.__setattr__``."""

    def __post_init__(self):
        problems = list(self._problems())
        if problems:
            raise LabelConfigError(problems)
        self._normalise()

    def _problems(self):
        return iter(())

    def _normalise(self):
        pass


def refusing_renamed(cls):
    """Class decorator (above ``@dataclass``): keys of ``cls.RENAMED`` (``{"old_key": "hint"}``,
    settings of earlier versions) given to the constructor raise :class:`LabelConfigError` with
    their hint, not the bare ``TypeError`` of an unknown keyword."""
    init = cls.__init__

    @functools.wraps(init)
    def __init__(self, *args, **kwargs):
        old = [k for k in kwargs if k in cls.RENAMED]
        if old:
            raise LabelConfigError([(k, cls.RENAMED[k]) for k in old])
        init(self, *args, **kwargs)

    cls.__init__ = __init__
    return cls


def position_problem(value, n: int, what: str, exact: bool = True):
    """``("position_m", message)`` if ``value`` is not ``n`` finite numbers (with ``exact``
    false, at least ``n``, the rest ignored), else None."""
    try:
        pos = tuple(value)
    except TypeError:
        pos = ()
    if (len(pos) != n if exact else len(pos) < n) or not all(is_finite_number(v) for v in pos[:n]):
        return "position_m", f"must be {what}, got {value!r}"
    return None
