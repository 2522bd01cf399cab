"""Label errors; ``problems`` are ``(field, message)`` pairs, like whgen's ConfigError."""

from __future__ import annotations


class LabelConfigError(ValueError):
    """Invalid label settings; ``problems`` lists ``(field, message)``."""

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("; ".join(f"{k}: {m}" for k, m in self.problems))


class LabelInputError(ValueError):
    """The scene cannot be labelled as asked (a transmitter inside an obstacle, say)."""
