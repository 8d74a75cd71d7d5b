"""The one exception type for input a user can correct."""

from __future__ import annotations

from typing import Any


class PlanError(ValueError):
    """Bad input: names the field, the value that was given and the rule it broke.

    Parameters
    ----------
    field : str
        Where the value lives, e.g. ``"scenarios[2].altitude_m"`` or ``"altitude_m"``.
    value : Any
        The offending value, as given.
    rule : str
        The rule in words, e.g. ``"must be above terrain_m (0 m)"``.
    """

    def __init__(self, field: str, value: Any, rule: str) -> None:
        self.field = field
        self.value = value
        self.rule = rule
        super().__init__(self.message)

    @property
    def message(self) -> str:
        """One line for a person: ``field = value: rule``."""
        if self.field:
            return f"{self.field} = {_show(self.value)}: {self.rule}"
        return self.rule

    def within(self, prefix: str) -> "PlanError":
        """The same error with its field placed under ``prefix`` (``scenarios[2].``)."""
        field = f"{prefix}.{self.field}" if self.field else prefix
        return PlanError(field, self.value, self.rule)


def _show(value: Any) -> str:
    if isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        return str(int(value))  # -500, not -500.0
    text = repr(value)
    return text if len(text) <= 60 else text[:57] + "..."
